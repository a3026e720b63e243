#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/kalman/kalman_options_table.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace accelid {
namespace {

// docs/theory.md 4.2 defaults, in arcseconds: sensor noise 1", release amplitude 0.5 deg = 1800".
constexpr double kDefaultSigmaArcsec = 1.0;
constexpr double kDefaultAmaxArcsec = 1800.0;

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

// T of the internal coordinates x_int = T x (header, "Numerics"): the measured angle first, the other
// oscillation coordinate second, R last. The identity for kOde; for kPrecession [alpha_ZM, R, beta~] ->
// [alpha_ZM + R, beta~, R].
Matrix3 to_internal_coordinates(StateModel model) {
  if (model == StateModel::kOde) return Matrix3::Identity();
  Matrix3 t;
  t << 1.0, 1.0, 0.0,  //
      0.0, 0.0, 1.0,  //
      0.0, 1.0, 0.0;
  return t;
}

// T^{-1}: [alpha, beta~, R] -> [alpha - R, R, beta~] for kPrecession.
Matrix3 to_model_coordinates(StateModel model) {
  if (model == StateModel::kOde) return Matrix3::Identity();
  Matrix3 t;
  t << 1.0, 0.0, -1.0,  //
      0.0, 0.0, 1.0,  //
      0.0, 1.0, 0.0;
  return t;
}

// Finite check of a state and covariance in one test: the sum of finite numbers is finite unless it overflows
// (at ~1e308, where the filter has failed anyway), and one Inf or NaN term makes it Inf or NaN.
bool all_finite(const Vector3& x, const Matrix3& p) noexcept {
  return std::isfinite(x.sum() + p(0, 0) + p(0, 1) + p(0, 2) + p(1, 1) + p(1, 2) + p(2, 2));
}

// The (16)-(17) prior of docs/theory.md 2.4 in the model's coordinates; the measured coordinate is set later
// from the first sample. Returns the standard deviations of the diagonal P0.
Vector3 prior_std(StateModel model, const OscillatorParameters& p, const KalmanFilterOptions& o) {
  if (o.diffuse) {
    const double d = std::sqrt(KalmanFilterOptions::kDiffuseVarianceRatio) * o.sigma;
    return model == StateModel::kOde ? Vector3(d, p.omega0 * d, d) : Vector3(d, d, d);
  }
  return model == StateModel::kOde ? Vector3(o.a_max, p.omega0 * o.a_max, o.sigma_r0)
                                   : Vector3(o.a_max, o.sigma_r0, o.a_max);
}

// The prior of a gate recovery: (16)-(17) with the std of R at least a_max, since a confident prior on R may be
// what made the filter reject every sample.
Vector3 recovery_prior_std(StateModel model, const OscillatorParameters& p, KalmanFilterOptions o) {
  o.sigma_r0 = std::max(o.sigma_r0, o.a_max);
  return prior_std(model, p, o);
}

// The per-step constants from the internal Phi and Q (the constructor, and step(alpha, dt) for each timed step).
[[gnu::always_inline]] inline detail::KalmanStepConstants make_step_constants(const Matrix3& phi,
                                                                              const Matrix3& q,
                                                                              double l) noexcept {
  return {.f_col0 = phi.block<2, 1>(0, 0),
          .f_col1 = phi.block<2, 1>(0, 1),
          .f_col2 = phi.block<2, 1>(0, 2),
          .f00 = Vector2::Constant(phi(0, 0)),
          .f01 = Vector2::Constant(phi(0, 1)),
          .f02 = Vector2::Constant(phi(0, 2)),
          .f10 = Vector2::Constant(phi(1, 0)),
          .f11 = Vector2::Constant(phi(1, 1)),
          .f12 = Vector2::Constant(phi(1, 2)),
          .q_col0 = q.block<2, 1>(0, 0),
          .q_col1 = q.block<2, 1>(0, 1),
          .q_col2 = q.block<2, 1>(0, 2),
          .q22 = q(2, 2),
          .l = Vector2::Constant(l)};
}

// predict() and update() are free functions of the filter's arrays, local to this file and called from step()
// only; always_inline folds them into it (GCC otherwise keeps them out of line for the stack size of their
// 2-vector temporaries), so the per-sample path has no calls and its values stay in registers. Both work on
// 2-vectors (rows 0 and 1, the oscillation rows, one SSE2 register) plus the R row as a scalar, and on the upper
// triangle of P and P(1, 0) (KalmanFilter::p_ keeps only those).
[[gnu::always_inline]] inline void predict(const detail::KalmanStepConstants& t, Vector3& x,
                                           Matrix3& p) noexcept {
  // The R row of Phi is [0 0 1] (constructor), so only the oscillation rows change; f_j = Phi(0:1, j):
  // (9)  x- = Phi x+:            x-(0:1) = f_0 x0 + f_1 x1 + f_2 x2,   x-(2) = x2;
  // (10) P- = Phi P+ Phi^T + Q:  B = Phi(0:1, :) P+ (2 x 3), P-(0:1, j) = sum_k B(:, k) Phi(j, k) for j = 0, 1,
  //      P-(0:1, 2) = B(:, 2),   P-(2, 2) = P22;   plus Q.
  // The dense products' terms without those that multiply by the 0s and the 1 of the R row (so the filter runs
  // on exactly the Phi it reports, which the diffuse-prior = batch-LS test needs to ~1e-11: re-associating the
  // products to use Phi's structure, 1 - m00 as a difference, cost it 2 digits).
  // B(0:1, 0:1) is formed by rows, which P's symmetry makes sums of P's stored columns (B(i, 0:1) =
  // sum_k Phi(i, k) P(0:1, k)), then turned into columns. Only P's upper triangle and P(1, 0) (= P(0, 1), so
  // that P(0:1, 0) is a column) are read and written.
  const Vector2 pc0 = p.block<2, 1>(0, 0), pc1 = p.block<2, 1>(0, 1), pc2 = p.block<2, 1>(0, 2);
  const double p02 = p(0, 2), p12 = p(1, 2), p22 = p(2, 2);
  const Vector2 x_top = t.f_col0 * x(0) + t.f_col1 * x(1) + t.f_col2 * x(2);
  const Vector2 b_row0 = pc0.cwiseProduct(t.f00) + pc1.cwiseProduct(t.f01) + pc2.cwiseProduct(t.f02);
  const Vector2 b_row1 = pc0.cwiseProduct(t.f10) + pc1.cwiseProduct(t.f11) + pc2.cwiseProduct(t.f12);
  const Vector2 b0(b_row0(0), b_row1(0)), b1(b_row0(1), b_row1(1));
  const Vector2 b2 = t.f_col0 * p02 + t.f_col1 * p12 + t.f_col2 * p22;
  // Q is added before the last sum (a shorter dependency chain from P+ to P-).
  const Vector2 column0 =
      (b0.cwiseProduct(t.f00) + b1.cwiseProduct(t.f01)) + (b2.cwiseProduct(t.f02) + t.q_col0);
  const Vector2 column1 =
      (b0.cwiseProduct(t.f10) + b1.cwiseProduct(t.f11)) + (b2.cwiseProduct(t.f12) + t.q_col1);
  x.head<2>() = x_top;
  // P(1, 0) := P(0, 1) exactly (column0's second lane is the same number rounded differently; Q is symmetric).
  p.block<2, 1>(0, 0) = Vector2(column0(0), column1(0));
  p.block<2, 1>(0, 1) = column1;
  p.block<2, 1>(0, 2) = b2 + t.q_col2;
  p(2, 2) = p22 + t.q22;
}

[[gnu::always_inline]] inline Status update(const detail::KalmanStepConstants& t, double gate, double alpha,
                                            Vector3& x, Matrix3& p, double& nis) noexcept {
  // In the internal coordinates C = [1 0 0] (header, "Numerics"): C x = x(0) and pc = P C^T = P(:, 0) =
  // (p00, p01, p02); (p00, p10) is kept as a column for the packed load.
  // (11): scalar innovation and its variance. A non-finite P- or x- (overflow in predict) fails a test below:
  // NaN fails S > 0, and every element of x- and P- enters the final finite test.
  // Scalars that multiply whole 2-vectors are formed once as pairs (p00, S, p02 and k2 below).
  const double p00 = p(0, 0), p01 = p(0, 1), p02 = p(0, 2);
  const Vector2 p00_pair = Vector2::Constant(p00);
  const Vector2 s_pair = p00_pair + t.l;  // (S, S), S = C P- C^T + L = p00 + L
  const double s = s_pair(0);
  if (!(s > 0.0)) return Status::kNumericalFailure;
  const double y = alpha - x(0);
  nis = y * y / s;
  // One comparison on the usual path: NaN, +Inf (y^2 overflowed) and anything above the gate (the largest double
  // when the gate is off) branch off.
  if (!(nis <= gate)) {
    return std::isfinite(nis) && all_finite(x, p) ? Status::kOutlier : Status::kNumericalFailure;
  }
  // (12): gain K = pc / S, a division by the scalar S; as (k0, k1) and k2.
  const Vector2 pc_top = p.block<2, 1>(0, 0);
  const Vector2 p02_pair = Vector2::Constant(p02);
  const Vector2 k_top = pc_top.cwiseQuotient(s_pair);
  const Vector2 k2_pair = p02_pair.cwiseQuotient(s_pair);
  const double k2 = k2_pair(0);
  const Vector2 x_top = x.head<2>() + k_top * y;
  const double x2 = x(2) + k2 * y;
  // Joseph form: P+ = A P- A^T + K L K^T is positive semi-definite in exact arithmetic for any gain, and is
  // insensitive to first order to the gain's rounding. As evaluated here (P- - k pc^T + w k^T) it is exactly
  // symmetric (one triangle, mirrored) but not PSD by construction: rounding can leave a smallest eigenvalue a
  // few ulps of the largest below 0 (with Q = 0 and a decayed oscillation, where P becomes singular). That is
  // harmless, since S = P00 + L >= L > 0 whatever P's smallest eigenvalue. With
  // P+ = A P- A^T + K L K^T with A = I - K C = I - k e0^T. A differs from I in its first column only, so
  // A P- = P- - k pc^T =: M and M A^T = M - M(:, 0) k^T; with the K L K^T term,
  //     P+(i, j) = (P-(i, j) - k_i pc_j) + w_i k_j,   w = L k - M(:, 0) = L k - (pc - k pc_0),
  // the dense products' arithmetic without the multiplications by 0 and 1 (w is the part that vanishes for the
  // exact gain pc / S; computed, it carries the gain's rounding, which is what the Joseph form is for).
  // The upper triangle by columns: (0:1, 0) (with P(1, 0)); (0:1, 1); (0:1, 2) and (2, 2).
  const Vector2 m0_top = pc_top - k_top.cwiseProduct(p00_pair);  // M(0:1, 0)
  const Vector2 w_top = t.l.cwiseProduct(k_top) - m0_top;
  const double w2 = t.l(0) * k2 - (p02 - k2 * p00);
  const double k0 = k_top(0), k1 = k_top(1);
  const Vector2 new_column0 = m0_top + w_top * k0;
  const Vector2 new_column1 = (p.block<2, 1>(0, 1) - k_top * p01) + w_top * k1;
  const Vector2 new_column2 =
      (p.block<2, 1>(0, 2) - k_top.cwiseProduct(p02_pair)) + w_top.cwiseProduct(k2_pair);
  const double new22 = (p(2, 2) - k2 * p02) + w2 * k2;
  // One finite test of everything (see all_finite).
  if (!std::isfinite((x_top + new_column0 + new_column1 + new_column2).sum() + x2 + new22)) {
    return Status::kNumericalFailure;
  }
  x.head<2>() = x_top;
  x(2) = x2;
  p.block<2, 1>(0, 0) = Vector2(new_column0(0), new_column1(0));  // P(1, 0) := P(0, 1), as in predict()
  p.block<2, 1>(0, 1) = new_column1;
  p.block<2, 1>(0, 2) = new_column2;
  p(2, 2) = new22;
  return Status::kOk;
}

}  // namespace

KalmanFilterOptions KalmanFilterOptions::resolved(const OscillatorParameters& p) const {
  KalmanFilterOptions out = *this;
  if (std::isnan(out.sigma)) out.sigma = arcsec_to_units(kDefaultSigmaArcsec, p.units);
  if (std::isnan(out.a_max)) out.a_max = arcsec_to_units(kDefaultAmaxArcsec, p.units);
  if (std::isnan(out.sigma_r0)) out.sigma_r0 = out.a_max;
  out.validate();
  return out;
}

void KalmanFilterOptions::validate() const {
  // NaN is the documented "not given" of sigma, a_max and sigma_r0 (resolved() replaces it).
  validate_rows<KalmanFilterOptions>(*this, kKalmanOptionRows);
}

KalmanFilter::KalmanFilter(const OscillatorParameters& p, const Options& options) : params_(p) {
  params_.validate();
  options_ = options.resolved(params_);
  const StateModel model = options_.model;
  phi_model_ = transition_matrix(model, params_, options_.phi);
  q_model_ = process_noise_matrix(model, params_, options_.q_r, options_.q_osc);
  c_model_ = measurement_row(model);
  const Matrix3 to_internal = to_internal_coordinates(model);
  to_internal_ = to_internal;
  to_model_ = to_model_coordinates(model);
  // R is a constant (plus its random walk, which is in Q) in both models, so the R row of the internal Phi is
  // exactly [0 0 1] (closed form and series alike: every power of A has a zero R row); predict() relies on it.
  const Matrix3 phi = to_internal * phi_model_ * to_model_;
  assert(phi.row(kR) == RowVector3(0.0, 0.0, 1.0));
  c_ = c_model_ * to_model_;
  assert(c_ == RowVector3(1.0, 0.0, 0.0));
  block_ = oscillation_block(model, params_);
  basis_ = oscillation_basis(model, params_);
  // The amplitudes are linear in the state: in the internal coordinates of both models a = x(0) - x(2) and
  // a' = d0 a + d1 x(1) ((0, 1) for kOde, the first row of the block M for kPrecession), so
  // alpha_S = a and alpha_C = (a' - lambda a) / rate = c_a a + c_o x(1).
  const auto rate_of_unit = [&](const Vector3& e) {
    return oscillation_state(model, block_, to_model_ * e)(1);
  };
  const Vector2 from_a = basis_.amplitudes(1.0, rate_of_unit(Vector3(1.0, 0.0, 0.0)));
  const Vector2 from_o = basis_.amplitudes(0.0, rate_of_unit(Vector3(0.0, 1.0, 0.0)));
  alpha_c_per_a_ = from_a(0);
  alpha_c_per_o_ = from_o(0);
  const double l = options_.sigma * options_.sigma;
  const Matrix3 q = to_internal * q_model_ * to_internal.transpose();
  constants_ = make_step_constants(phi, q, l);
  q_internal_ = q;
  gate_ = options_.gate_chi2 > 0.0 ? options_.gate_chi2 : std::numeric_limits<double>::max();
  // Until a finite sample arrives the output is the prior: R = r0, no oscillation (alpha = r0 for kOde).
  Vector3 x0 = Vector3::Zero();
  x0(r_index(model)) = options_.r0;
  if (model == StateModel::kOde) x0(0) = options_.r0;
  const Matrix3 p0 = prior_std(model, params_, options_).array().square().matrix().asDiagonal();
  x_prior_ = to_internal * x0;
  p_prior_ = to_internal * p0 * to_internal.transpose();
  const Matrix3 p_recovery =
      recovery_prior_std(model, params_, options_).array().square().matrix().asDiagonal();
  p_recovery_ = to_internal * p_recovery * to_internal.transpose();
  const int window =
      options_.consistency_window > 0 ? options_.consistency_window : default_consistency_window(params_);
  monitor_ = ConsistencyMonitor({.alarm_rate = options_.alarm_rate,
                                 .window = options_.consistency_window,
                                 .noise_model = options_.noise_model},
                                window, whiteness_period(params_));
  reset();
}

void KalmanFilter::reset() noexcept {
  x_ = x_prior_;
  p_ = p_prior_;
  initialised_ = false;
  sample_count_ = 0;
  monitor_.reset();
  consecutive_rejections_ = 0;
}

// One step on the given constants (always_inline: step(alpha) keeps the one-pass code it had).
[[gnu::always_inline]] inline Estimate KalmanFilter::step_with(const detail::KalmanStepConstants& constants,
                                                               double alpha) noexcept {
  ++sample_count_;
  if (!initialised_) [[unlikely]]
    return first_step(alpha);
  const bool finite = std::isfinite(alpha);
  predict(constants, x_, p_);
  // Only the unstable models can overflow in predict() (their motion grows without bound). With a sample,
  // update() reports it (every element of x- and P- enters its finite checks); with a gap, this test.
  if (!finite) return make_estimate(all_finite(x_, p_) ? Status::kGap : Status::kNumericalFailure, kNaN);
  double nis = kNaN;
  const Status status = update(constants, gate_, alpha, x_, p_, nis);
  return make_estimate(checked(status, nis, alpha), nis);
}

Estimate KalmanFilter::step(double alpha) noexcept { return step_with(constants_, alpha); }

Estimate KalmanFilter::step(double alpha, double dt) noexcept {
  if (!(dt > 0.0 && std::isfinite(dt))) [[unlikely]] {
    // A time stamp that does not follow the previous one ("Time steps"): the sample is not used and nothing
    // is predicted; the row is a gap (the prior's estimate before the first sample).
    ++sample_count_;
    return make_estimate(Status::kGap, kNaN);
  }
  if (dt == params_.dt) return step_with(constants_, alpha);
  // Before the first sample nothing is predicted, so the step's constants are not needed.
  if (!initialised_) return step_with(constants_, alpha);
  const Estimate e = step_with(timed_constants(dt), alpha);
  if (all_finite(x_, p_)) [[likely]]
    return e;
  // A step the model cannot bridge (near the unstable equilibrium e^{nu dt} overflows): the filter starts
  // again at this sample from the prior, as at the first sample; the row says the step failed.
  x_ = x_prior_;
  p_ = p_prior_;
  initialised_ = false;
  monitor_.reset();
  consecutive_rejections_ = 0;
  --sample_count_;  // step_with counts this sample again
  Estimate restarted = step_with(constants_, alpha);
  restarted.status = Status::kNumericalFailure;
  return restarted;
}

detail::KalmanStepConstants KalmanFilter::timed_constants(double dt) const noexcept {
  // Phi(dt) = e^{A dt} by the chosen method; the random walks' variance grows with time, Q(dt) = Q dt / dt_nominal.
  OscillatorParameters p = params_;
  p.dt = dt;
  const Matrix3 phi_model = options_.phi.method == PhiMethod::kSeries
      ? transition_series(options_.model, p, options_.phi.series_terms)
      : transition_closed_form(options_.model, p);
  const Matrix3 phi = to_internal_ * phi_model * to_model_;
  return make_step_constants(phi, q_internal_ * (dt / params_.dt), constants_.l(0));
}

Status KalmanFilter::checked(Status status, double nis, double alpha) noexcept {
  if (status == Status::kOk) [[likely]] {
    consecutive_rejections_ = 0;
    // The posterior residual alpha - x+(0) = y L / S has the innovation's sign (whiteness test).
    monitor_.push(nis, alpha - x_(0));
    return monitor_.apply(status);
  }
  if (status == Status::kOutlier && ++consecutive_rejections_ >= options_.gate_recovery) [[unlikely]] {
    // Gate recovery (header): start again from this sample with the prior.
    x_ = x_prior_;
    p_ = p_recovery_;
    x_(0) = alpha;
    monitor_.reset();
    consecutive_rejections_ = 0;
    double first_nis = kNaN;
    // The prior's S is far above any gate for a sample inside a_max; a rejection here keeps kOutlier.
    const Status again = update(constants_, gate_, alpha, x_, p_, first_nis);
    return again == Status::kOk ? Status::kOutlier : again;
  }
  return status;
}

// Out of line, with its own copy of update(): in step() the update then follows predict() alone, and P- reaches
// it in registers rather than through a store and a reload on the chain from one sample's P to the next.
[[gnu::noinline]] Estimate KalmanFilter::first_step(double alpha) noexcept {
  if (!std::isfinite(alpha)) return make_estimate(Status::kGap, kNaN);
  // (16): the first sample fixes the measured coordinate, alpha (kOde) or alpha_ZM = alpha - r0
  // (kPrecession); in the internal coordinates both are "the first state is the sample".
  x_(0) = alpha;
  initialised_ = true;
  double nis = kNaN;
  const Status status = update(constants_, gate_, alpha, x_, p_, nis);
  return make_estimate(checked(status, nis, alpha), nis);
}

void KalmanFilter::run(std::span<const double> alpha, std::span<Estimate> out) noexcept {
  assert(alpha.size() == out.size() && "KalmanFilter::run: output span must match the input span");
  for (std::size_t i = 0; i < alpha.size(); ++i) out[i] = step(alpha[i]);
}

}  // namespace accelid
