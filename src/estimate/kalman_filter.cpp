#include "accelid/estimate/kalman_filter.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace accelid {
namespace {

// MODEL.md 4.2 defaults, in arcseconds: sensor noise 1", release amplitude 0.5 deg = 1800".
constexpr double kDefaultSigmaArcsec = 1.0;
constexpr double kDefaultAmaxArcsec = 1800.0;

double arcsec_in_units(double arcsec, AngleUnit units) noexcept {
  return arcsec * radians_per_unit(AngleUnit::kArcsec) / radians_per_unit(units);
}

// Q of the filter: see "Process noise" in the header for why these directions.
Matrix3 process_noise_matrix(StateModel model, const OscillatorParameters& p, double q_r, double q_osc) {
  Matrix3 q = Matrix3::Zero();
  if (model == StateModel::kOde) {
    // R and alpha move together (a = alpha - R unchanged): g = (1, 0, 1).
    const Vector3 g(1.0, 0.0, 1.0);
    q += q_r * g * g.transpose();
    // A kick of a'/w0 of variance q_osc is a kick of alpha' of variance q_osc w0^2.
    q(1, 1) += q_osc * p.omega0 * p.omega0;
  } else {
    q(1, 1) += q_r;
    q(2, 2) += q_osc;
  }
  return q;
}

// T of the internal coordinates x_int = T x: the identity for kOde, alpha = alpha_ZM + R first for
// kPrecession (header, "Numerics"). Its inverse is the same matrix with -1.
Matrix3 to_internal_coordinates(StateModel model, double sign) {
  Matrix3 t = Matrix3::Identity();
  if (model == StateModel::kPrecession) t(0, r_index(model)) = sign;
  return t;
}

// The (16)-(17) prior of MODEL.md 2.4 in the model's coordinates; the measured coordinate is set later
// from the first sample. Returns the standard deviations of the diagonal P0.
Vector3 prior_std(StateModel model, const OscillatorParameters& p, const KalmanFilterOptions& o) {
  if (o.diffuse) {
    const double d = std::sqrt(KalmanFilterOptions::kDiffuseVarianceRatio) * o.sigma;
    return model == StateModel::kOde ? Vector3(d, p.omega0 * d, d) : Vector3(d, d, d);
  }
  return model == StateModel::kOde ? Vector3(o.a_max, p.omega0 * o.a_max, o.sigma_r0)
                                   : Vector3(o.a_max, o.sigma_r0, o.a_max);
}

// P = (P + P^T) / 2 on the three off-diagonal pairs (rounding makes the products slightly asymmetric).
void symmetrise(Matrix3& p) noexcept {
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      const double mean = 0.5 * (p(i, j) + p(j, i));
      p(i, j) = mean;
      p(j, i) = mean;
    }
  }
}

}  // namespace

KalmanFilterOptions KalmanFilterOptions::resolved(const OscillatorParameters& p) const {
  KalmanFilterOptions out = *this;
  if (std::isnan(out.sigma)) out.sigma = arcsec_in_units(kDefaultSigmaArcsec, p.units);
  if (std::isnan(out.a_max)) out.a_max = arcsec_in_units(kDefaultAmaxArcsec, p.units);
  if (std::isnan(out.sigma_r0)) out.sigma_r0 = out.a_max;
  require_parameter(std::isfinite(out.sigma) && out.sigma > 0.0, "sigma", out.sigma,
                    "must be > 0 (measurement std, signal units), or NaN for 1 arcsec");
  require_parameter(std::isfinite(out.q_r) && out.q_r >= 0.0, "q_r", out.q_r,
                    "must be >= 0 (random-walk variance of R per step, signal units^2)");
  require_parameter(std::isfinite(out.q_osc) && out.q_osc >= 0.0, "q_osc", out.q_osc,
                    "must be >= 0 (random-walk variance of a'/w0 per step, signal units^2)");
  require_parameter(std::isfinite(out.gate_chi2) && out.gate_chi2 >= 0.0, "gate_chi2", out.gate_chi2,
                    "must be 0 (gate off) or > 0 (NIS threshold)");
  require_parameter(std::isfinite(out.r0), "r0", out.r0, "must be finite (prior mean of R, signal units)");
  require_parameter(std::isfinite(out.a_max) && out.a_max > 0.0, "a_max", out.a_max,
                    "must be > 0 (largest release amplitude, signal units), or NaN for 0.5 deg");
  require_parameter(std::isfinite(out.sigma_r0) && out.sigma_r0 > 0.0, "sigma_r0", out.sigma_r0,
                    "must be > 0 (prior std of R, signal units), or NaN for a_max");
  out.phi.validate();
  return out;
}

KalmanFilter::KalmanFilter(const OscillatorParameters& p, const Options& options) : params_(p) {
  params_.validate();
  options_ = options.resolved(params_);
  const StateModel model = options_.model;
  phi_model_ = transition_matrix(model, params_, options_.phi);
  q_model_ = process_noise_matrix(model, params_, options_.q_r, options_.q_osc);
  c_model_ = measurement_row(model);
  const Matrix3 to_internal = to_internal_coordinates(model, 1.0);
  to_model_ = to_internal_coordinates(model, -1.0);
  phi_ = to_internal * phi_model_ * to_model_;
  q_ = to_internal * q_model_ * to_internal.transpose();
  c_ = c_model_ * to_model_;
  block_ = oscillation_block(model, params_);
  basis_ = oscillation_basis(model, params_);
  l_ = options_.sigma * options_.sigma;
  r_index_ = r_index(model);
  // Until a finite sample arrives the output is the prior: R = r0, no oscillation (alpha = r0 for kOde).
  Vector3 x0 = Vector3::Zero();
  x0(r_index_) = options_.r0;
  if (model == StateModel::kOde) x0(0) = options_.r0;
  const Matrix3 p0 = prior_std(model, params_, options_).array().square().matrix().asDiagonal();
  x_prior_ = to_internal * x0;
  p_prior_ = to_internal * p0 * to_internal.transpose();
  reset();
}

void KalmanFilter::reset() noexcept {
  x_ = x_prior_;
  p_ = p_prior_;
  initialised_ = false;
  sample_count_ = 0;
}

void KalmanFilter::initialise(double alpha) noexcept {
  // (16): the first sample fixes the measured coordinate, alpha (kOde) or alpha_ZM = alpha - r0
  // (kPrecession); in the internal coordinates both are "the first state is the sample".
  x_(0) = alpha;
  initialised_ = true;
}

void KalmanFilter::predict() noexcept {
  // (9): x- = Phi x+.
  const Vector3 x_old = x_;
  x_.noalias() = phi_ * x_old;
  // (10) plus the optional random walks: P- = Phi P+ Phi^T + Q, kept exactly symmetric. One product per
  // statement, into fixed-size temporaries: no aliasing, and cheap even in unoptimised builds.
  Matrix3 phi_p;
  phi_p.noalias() = phi_ * p_;
  p_ = q_;
  p_.noalias() += phi_p * phi_.transpose();
  symmetrise(p_);
}

Estimate KalmanFilter::update(double alpha) noexcept {
  // In the internal coordinates C = [1 0 0] (header, "Numerics"): C x = x(0) and P C^T = P.col(0).
  assert(c_ == RowVector3(1.0, 0.0, 0.0));
  // (11): scalar innovation and its variance.
  const double y = alpha - x_(0);
  const Vector3 pc = p_.col(0);
  const double s = pc(0) + l_;
  if (!(s > 0.0) || !std::isfinite(s)) return make_estimate(Status::kNumericalFailure, kNaN);
  const double nis = y * y / s;
  if (!std::isfinite(nis)) return make_estimate(Status::kNumericalFailure, nis);
  if (options_.gate_chi2 > 0.0 && nis > options_.gate_chi2) return make_estimate(Status::kOutlier, nis);
  // (12): gain, a division by the scalar S.
  const Vector3 k = pc / s;
  const Vector3 x_new = x_ + k * y;
  // Joseph form, symmetric and positive semi-definite by construction even with a rounded gain:
  // P+ = (I - K C) P- (I - K C)^T + K L K^T, where I - K C differs from I in its first column only.
  Matrix3 i_kc = Matrix3::Identity();
  i_kc.col(0) -= k;
  Matrix3 i_kc_p;
  i_kc_p.noalias() = i_kc * p_;
  Matrix3 p_new;
  p_new.noalias() = (l_ * k) * k.transpose();
  p_new.noalias() += i_kc_p * i_kc.transpose();
  symmetrise(p_new);
  if (!x_new.allFinite() || !p_new.allFinite()) return make_estimate(Status::kNumericalFailure, nis);
  x_ = x_new;
  p_ = p_new;
  return make_estimate(Status::kOk, nis);
}

Estimate KalmanFilter::step(double alpha) noexcept {
  const bool finite = std::isfinite(alpha);
  ++sample_count_;
  if (!initialised_) {
    if (!finite) return make_estimate(Status::kGap, kNaN);
    initialise(alpha);
  } else {
    predict();
    // Only the unstable models can overflow here (their motion grows without bound).
    if (!x_.allFinite() || !p_.allFinite()) return make_estimate(Status::kNumericalFailure, kNaN);
    if (!finite) return make_estimate(Status::kGap, kNaN);
  }
  return update(alpha);
}

void KalmanFilter::run(std::span<const double> alpha, std::span<Estimate> out) noexcept {
  assert(alpha.size() == out.size() && "KalmanFilter::run: output span must match the input span");
  for (std::size_t i = 0; i < alpha.size(); ++i) out[i] = step(alpha[i]);
}

Estimate KalmanFilter::make_estimate(Status status, double nis) const noexcept {
  Estimate e;
  e.alpha_p = x_(r_index_);
  const Vector2 oscillation = oscillation_state(options_.model, block_, to_model_ * x_);
  const Vector2 amplitudes = basis_.amplitudes(oscillation(0), oscillation(1));
  e.alpha_c = amplitudes(0);
  e.alpha_s = amplitudes(1);
  e.alpha_p_std = std::sqrt(std::max(p_(r_index_, r_index_), 0.0));
  e.nis = nis;
  e.status = status;
  return e;
}

}  // namespace accelid
