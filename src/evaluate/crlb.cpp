#include "accelid/evaluate/crlb.hpp"

#include <Eigen/QR>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "accelid/evaluate/methods.hpp"

namespace accelid {
namespace {

/// Relative rank threshold of the equilibrated Jacobian. Why 1e-10: the bound is computed from R^{-1}, whose
/// relative error is about eps / rcond; below 1e-10 fewer than 6 digits would be right, and a parameter that
/// ill-determined has no useful bound anyway (it is reported as NaN, "not identifiable").
constexpr double kJacobianRankTolerance = 1e-10;

/// The estimators' window rule (window_from_periods), with 5 unknowns to determine.
int reference_window(const OscillatorParameters& truth, double periods) {
  return window_from_periods(truth, periods, 5);
}

}  // namespace

Eigen::MatrixXd damped_sinusoid_jacobian(const OscillationBasis& basis, double dt, int window, double alpha_c,
                                         double alpha_s) {
  Eigen::MatrixXd j(window, 5);
  for (int k = 0; k < window; ++k) {
    const double t = static_cast<double>(k) * dt;
    const Vector2 b = basis.at(t);
    const double envelope = std::exp(basis.lambda * t);
    // d b_C / d mu = t e^{lambda t} cos(mu t) [cosh], d b_S / d mu = -t e^{lambda t} sin(mu t) [+ sinh].
    const double phase = basis.rate * t;
    const double d_rate = basis.hyperbolic
        ? t * envelope * (alpha_c * std::cosh(phase) + alpha_s * std::sinh(phase))
        : t * envelope * (alpha_c * std::cos(phase) - alpha_s * std::sin(phase));
    j(k, 0) = 1.0;
    j(k, 1) = b(0);
    j(k, 2) = b(1);
    j(k, 3) = d_rate;
    j(k, 4) = t * (alpha_c * b(0) + alpha_s * b(1));  // d/d lambda of e^{lambda t}(...)
  }
  return j;
}

double crlb_first_parameter(const Eigen::MatrixXd& jacobian, double sigma) {
  const Eigen::Index n = jacobian.cols();
  if (jacobian.rows() < n || n == 0) return kNaN;
  Eigen::MatrixXd scaled = jacobian;
  Eigen::VectorXd norms(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    norms(k) = scaled.col(k).norm();
    if (!(norms(k) > 0.0) || !std::isfinite(norms(k))) return kNaN;  // a zero column: not identifiable
    scaled.col(k) /= norms(k);
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(scaled.rows(), n);
  qr.setThreshold(kJacobianRankTolerance);
  qr.compute(scaled);
  if (qr.rank() < n) return kNaN;
  // Position of parameter 0 in the pivoted order: (J P)_k = J_{indices(k)}.
  Eigen::Index position = 0;
  while (qr.colsPermutation().indices()(position) != 0) ++position;
  Eigen::VectorXd unit = Eigen::VectorXd::Zero(n);
  unit(position) = 1.0;
  // [(R^T R)^{-1}]_pp = ||R^{-T} e_p||^2: one lower-triangular solve.
  const Eigen::MatrixXd r = qr.matrixR().topLeftCorner(n, n).triangularView<Eigen::Upper>();
  const Eigen::VectorXd y = r.transpose().triangularView<Eigen::Lower>().solve(unit);
  return sigma * y.norm() / norms(0);
}

CramerRaoBounds cramer_rao_bounds(const Scenario& scenario, double window_periods) {
  scenario.validate();
  const OscillatorParameters truth = scenario.true_parameters();
  CramerRaoBounds out;
  out.window = reference_window(truth, window_periods);
  out.periods =
      truth.equilibrium == Equilibrium::kStable ? lsq_window_periods(truth, out.window) : window_periods;
  out.sigma = arcsec_to_units(scenario.sigma, scenario.units);
  const LsqCoefficients coefficients = lsq_coefficients(truth, out.window);
  out.known = coefficients.full_rank() ? lsq_crlb(coefficients, out.sigma) : kNaN;
  // Release amplitudes (scenario.hpp): a(0) = A sin(phase), a'(0) = A w0 cos(phase), in signal units.
  const OscillationBasis basis = oscillation_basis(truth);
  const double amplitude = arcsec_to_units(scenario.amplitude_deg * 3600.0, scenario.units);
  const Vector2 amplitudes = basis.amplitudes(amplitude * std::sin(scenario.phase),
                                              amplitude * truth.omega0 * std::cos(scenario.phase));
  if (amplitude != 0.0) {
    out.unknown = crlb_first_parameter(
        damped_sinusoid_jacobian(basis, truth.dt, out.window, amplitudes(0), amplitudes(1)), out.sigma);
  }
  return out;
}

}  // namespace accelid
