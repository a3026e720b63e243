#include "accelid/estimate/lsq/lsq_coefficients.hpp"

#include <Eigen/QR>
#include <cmath>
#include <stdexcept>
#include <string>

#include "accelid/model/parameters.hpp"

namespace accelid {

Eigen::MatrixXd lsq_design_matrix(const OscillationBasis& basis, double dt, int window) {
  Eigen::MatrixXd h(window, 3);
  for (int j = 0; j < window; ++j) {
    const double tau = static_cast<double>(j - window + 1) * dt;
    h(j, 0) = 1.0;
    h.block<1, 2>(j, 1) = basis.at(tau).transpose();
  }
  return h;
}

Vector3 equilibrate_lsq_columns(Eigen::Ref<Eigen::MatrixXd> h, double rank_tolerance) noexcept {
  Vector3 norms;
  for (int k = 0; k < 3; ++k) norms(k) = h.col(k).norm();
  // The natural size of an oscillation column is that of the pair: b_C^2 + b_S^2 = e^{2 lambda tau}
  // (trigonometric) or cosh(2 nu tau) e^{2 lambda tau} (hyperbolic), never zero.
  const double oscillation_scale = norms.tail<2>().norm();
  Vector3 scale;
  for (int k = 0; k < 3; ++k) {
    const bool negligible = norms(k) == 0.0 || (k > 0 && norms(k) <= rank_tolerance * oscillation_scale);
    if (negligible) {
      h.col(k).setZero();
      scale(k) = 1.0;
    } else {
      h.col(k) /= norms(k);
      scale(k) = norms(k);
    }
  }
  return scale;
}

LsqCoefficients lsq_coefficients(const OscillationBasis& basis, double dt, int window,
                                 double rank_tolerance) {
  if (window < 3) {
    throw std::invalid_argument("window = " + std::to_string(window) +
                                " is out of range: must be >= 3 samples (3 unknowns)");
  }
  require_parameter(dt > 0.0, "dt", dt, "must be > 0 s");
  require_parameter(rank_tolerance > 0.0 && rank_tolerance < 1.0, "rank_tolerance", rank_tolerance,
                    "must be in (0, 1)");
  Eigen::MatrixXd h = lsq_design_matrix(basis, dt, window);
  // e^{(nu - lambda) K dt} overflows for very long windows near the unstable equilibrium: a configuration error.
  if (!h.allFinite()) {
    throw std::invalid_argument("window = " + std::to_string(window) +
                                " is out of range: the oscillation basis overflows over the window");
  }
  // Equilibrate: unit-norm columns, so the rank threshold compares shapes, not magnitudes.
  const Vector3 column_scale = equilibrate_lsq_columns(h, rank_tolerance);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(h.rows(), h.cols());
  qr.setThreshold(rank_tolerance);
  qr.compute(h);
  LsqCoefficients out;
  out.rank = static_cast<int>(qr.rank());
  const auto& r = qr.matrixR();
  out.condition = std::abs(r(0, 0) / r(2, 2));
  out.rows = CoefficientMatrix::Zero(3, window);
  // The equilibration set a column that vanishes at every sample to exactly 0; pivoting puts it last.
  const int last = qr.colsPermutation().indices()(2);
  if (out.rank == 2 && last > 0 && h.col(last).isZero(0.0)) out.silent_column = last;
  if (!out.separable()) return out;
  // Thin Q^T (rank x K), then R^{-1} Q^T by a triangular solve, then undo the permutation and the scaling; a
  // silent column's row stays 0.
  const int solved = out.rank;
  const Eigen::MatrixXd q_thin = qr.householderQ() * Eigen::MatrixXd::Identity(window, solved);
  Eigen::MatrixXd r_inv_qt = Eigen::MatrixXd::Zero(3, window);
  r_inv_qt.topRows(solved) =
      r.topLeftCorner(solved, solved).triangularView<Eigen::Upper>().solve(q_thin.transpose());
  out.rows = column_scale.cwiseInverse().asDiagonal() * (qr.colsPermutation() * r_inv_qt);
  return out;
}

}  // namespace accelid
