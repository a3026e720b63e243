#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/estimate/lsq/sliding_lsq_options_table.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "accelid/estimate/kernels/compensated_sum.hpp"
#include "accelid/estimate/kernels/quantiles.hpp"
#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/estimate/kernels/window_dots.hpp"

namespace accelid {

namespace {

const SlidingLsqOptions& validated(const OscillatorParameters& params, const SlidingLsqOptions& options) {
  params.validate();
  options.validate();
  return options;
}

// Re-anchor period for Options::reanchor_period = 0. Between re-anchors the recursion multiplies old rounding
// errors by ||M(-dt)|| = e^{g dt} per step, g = xi (stable) or xi + nu (unstable): keep e^{g N dt} <= 2, and
// never wait longer than one window (the exact recompute then costs O(1) amortised).
int automatic_reanchor_period(const OscillationBasis& basis, double dt, int window) noexcept {
  const double growth_rate = -basis.lambda + (basis.hyperbolic ? basis.rate : 0.0);
  const double doubling_steps =
      growth_rate > 0.0 ? std::log(2.0) / (growth_rate * dt) : static_cast<double>(window);
  if (doubling_steps >= static_cast<double>(window)) return window;
  return std::max(1, static_cast<int>(doubling_steps));
}

// The direct form's factorisation L = (L B) B^T (see the header): B = [1/sqrt(K), q_C, q_S] from a thin
// Householder QR of H (first column the constant, so Q's first column is +-1/sqrt(K)). Returns q_C, q_S in the
// layout the pass reads (one place on, behind a zero; SlidingLsq::direct_dots()), the 3 x 3 map from
// (sum y, q_C . y, q_S . y) to Z, and the newest sample's column of Z = L y. Zero when H is rank deficient
// (never used then).
struct DirectFactorisation {
  Eigen::VectorXd c, s;  // (0, q_C(0..K-2)), (0, q_S(0..K-2))
  Matrix3 map;
  Vector3 newest;  // map columns 1, 2 times (q_C, q_S)(K - 1)
};

DirectFactorisation direct_factorisation(const Eigen::MatrixXd& design, const LsqCoefficients& coefficients) {
  const Eigen::Index window = design.rows();
  DirectFactorisation out{Eigen::VectorXd::Zero(window), Eigen::VectorXd::Zero(window), Matrix3::Zero(),
                          Vector3::Zero()};
  if (!coefficients.separable()) return out;
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(design);
  const Eigen::MatrixXd q_thin = qr.householderQ() * Eigen::MatrixXd::Identity(window, 3);
  out.c.tail(window - 1) = q_thin.col(1).head(window - 1);
  out.s.tail(window - 1) = q_thin.col(2).head(window - 1);
  // Column 0 is L 1 / K = e_0 / K exactly (L H = I and H's column 0 is 1), so no rounding of L's row sums
  // multiplies sum y (large when alpha_P is).
  out.map.col(0) = Vector3(1.0 / static_cast<double>(window), 0.0, 0.0);
  out.map.rightCols<2>() = coefficients.rows * q_thin.rightCols<2>();
  out.newest = out.map.rightCols<2>() * q_thin.block<1, 2>(window - 1, 1).transpose();
  return out;
}

Estimate empty_estimate(Status status) noexcept {
  Estimate e;
  e.status = status;
  return e;
}

}  // namespace

SlidingLsq::SlidingLsq(const OscillatorParameters& params, const Options& options)
    : params_(params),
      options_(validated(params, options)),
      basis_(oscillation_basis(params)),
      window_(options.window),
      reanchor_period_(options.reanchor_period == 0
                           ? automatic_reanchor_period(basis_, params.dt, options.window)
                           : options.reanchor_period),
      wraps_per_sum_recompute_(std::max(1, kSumRecomputePeriod / options.window)),
      shorter_than_period_(lsq_window_shorter_than_period(params, options.window)),
      coefficients_(lsq_coefficients(basis_, params.dt, options.window, options.rank_tolerance)),
      full_window_std_(options.sigma * coefficients_.noise_gain()),
      design_(lsq_design_matrix(basis_, params.dt, options.window)),
      gram_inverse_(coefficients_.unit_covariance()),
      shift_back_(basis_shift(basis_, -params.dt)),
      basis_leaving_(basis_.at(-static_cast<double>(options.window) * params.dt)),
      values_(2 * options.window),
      gap_index_(static_cast<std::size_t>(options.window)),
      masked_design_(options.window, 3),
      rotated_values_(options.window),
      qr_(options.window, 3),
      rotated_times_(options.window) {
  // l_P . tau: the centroid of the window's times relative to the newest sample (header, t_ref).
  // A silent column (lsq_coefficients.hpp) is rounding noise in H: exactly 0 keeps it out of every form.
  if (coefficients_.silent_column > 0) design_.col(coefficients_.silent_column).setZero();
  for (int j = 0; j < window_; ++j) rotated_times_(j) = static_cast<double>(j - window_ + 1) * params_.dt;
  full_t_ref_offset_ = coefficients_.separable() ? coefficients_.rows.row(0).dot(rotated_times_) : kNaN;
  DirectFactorisation direct = direct_factorisation(design_, coefficients_);
  direct_c_ = std::move(direct.c);
  direct_s_ = std::move(direct.s);
  direct_map_ = direct.map;
  newest_map_ = direct.newest;
  qr_.setThreshold(options.rank_tolerance);
  next_basis_ = basis_.at(params.dt);
  next_h_ = Vector3(1.0, next_basis_(0), next_basis_(1));
  // The ramp-aware prediction (consistency_monitor.hpp, "Ramps"): for the least-squares rows d = H^T tau.
  if (coefficients_.separable()) {
    Vector3 d = Vector3::Zero();
    for (int j = 0; j < window_; ++j)
      d += static_cast<double>(j - (window_ - 1)) * design_.row(j).transpose();
    ramp_ = ramp_prediction(coefficients_.rows, next_h_, d);
  }
  prediction_factor_ = ramp_.variance_factor;
  moment_ = WindowMoment(window_);
  if (!std::isnan(options.sigma) && coefficients_.separable()) {
    inverse_prediction_variance_ = 1.0 / (options.sigma * options.sigma * prediction_factor_);
    if (options.alarm_rate > 0.0 && window_ > 3) {
      first_window_threshold_ = options.sigma * options.sigma *
          chi_squared_upper_quantile(static_cast<double>(window_ - 3), options.alarm_rate);
    }
    const int w =
        options.consistency_window > 0 ? options.consistency_window : default_consistency_window(params);
    monitor_ = ConsistencyMonitor({.alarm_rate = options.alarm_rate,
                                   .window = options.consistency_window,
                                   .noise_model = options.noise_model},
                                  w, whiteness_period(params));
    if (monitor_.noise().kind() != NoiseModelKind::kWhite) {
      window_noise_ = WindowNoiseVariance(coefficients_.rows.row(0).transpose(),
                                          prediction_weights(coefficients_.rows, next_h_, ramp_), design_,
                                          monitor_.noise().engine().lags());
    }
  }
  reset();
}

Estimate SlidingLsq::step(double alpha) noexcept {
  const double predicted = predicted_next_;
  if (std::isnan(inverse_prediction_variance_)) return step_unchecked(alpha);  // no sigma: no test
  const double leaving = values_[head_ + 1];  // the window's oldest sample, which this step replaces
  Estimate e = step_unchecked(alpha);
  moment_.slide(values_[head_ + window_], leaving, window_values().data());  // as stored (a gap as 0)
  // Only a complete clean window (kOk) predicts the next sample; the test uses its error on the next one.
  if (e.status != Status::kOk) {
    predicted_next_ = kNaN;
    return e;
  }
  // The first complete window (no prediction yet) seeds the noise model from its residuals
  // (window_noise_variance.hpp, "The first window").
  if (std::isnan(predicted) && window_noise_.enabled() && !monitor_.noise().active() &&
      window_noise_.seed(window_values().data(), Vector3(e.alpha_p, e.alpha_c, e.alpha_s), options_.sigma))
    monitor_.prime_noise(window_noise_.seed_model());
  // Untested by a prediction: the window's own residuals test it (header, "Consistency test").
  const bool untested_misfit = std::isnan(predicted) && !monitor_.noise().active() &&
      first_window_misfit(Vector3(e.alpha_p, e.alpha_c, e.alpha_s));
  const double error = alpha - predicted;  // NaN when there was no prediction: not a test
  e.nis = error * error * inverse_prediction_variance_;
  monitor_.push(e.nis, error);
  window_noise_.observe(e.nis, error);
  e.alpha_p_std *= noise_std_factor();
  predicted_next_ = ramp_.predict(next_h_, Vector3(e.alpha_p, e.alpha_c, e.alpha_s), moment_.moment());
  e.status = untested_misfit ? Status::kModelMismatch : monitor_.apply(e.status);
  return e;
}

bool SlidingLsq::first_window_misfit(const Vector3& z) const noexcept {
  if (!std::isfinite(first_window_threshold_)) return false;
  const double* const y = values_.data() + head_ + 1;
  double rss = 0.0;
  for (int j = 0; j < window_; ++j) {
    const double r = y[j] - (design_(j, 0) * z(0) + design_(j, 1) * z(1) + design_(j, 2) * z(2));
    rss += r * r;
  }
  return !(rss <= first_window_threshold_);  // a NaN residual is a misfit too
}

void SlidingLsqOptions::validate() const {
  validate_rows<SlidingLsqOptions>(*this, kSlidingLsqOptionRows);
  // 2K doubles must stay addressable by int indices.
  require_parameter(window <= (1 << 28), "window", window, "must be <= 2^28 samples");
}

void SlidingLsq::run(std::span<const double> alpha, std::span<Estimate> out) noexcept {
  assert(alpha.size() == out.size() && "SlidingLsq::run: output span must match the input span");
  for (std::size_t i = 0; i < alpha.size(); ++i) out[i] = step(alpha[i]);
}

void SlidingLsq::extra_outputs(double t, const Estimate& estimate, std::span<double> out) const noexcept {
  assert(out.size() == 3);
  const Vector2 abs = amplitudes_at_absolute_origin(basis_, t, Vector2(estimate.alpha_c, estimate.alpha_s));
  out[0] = abs[0];
  out[1] = abs[1];
  // A complete clean window (ok, model_mismatch) or the last window with gaps (gap, with an estimate).
  const bool complete = estimate.status == Status::kOk || estimate.status == Status::kModelMismatch;
  const bool with_gaps = estimate.status == Status::kGap && std::isfinite(estimate.alpha_p);
  out[2] = complete ? t + full_t_ref_offset_ : (with_gaps ? t + gap_t_ref_offset_ : kNaN);
}

void SlidingLsq::reset() noexcept {
  // Unfilled slots read as zeros: they leave the window without touching the sums.
  values_.setZero();
  std::fill(gap_index_.begin(), gap_index_.end(), kNoGap);
  head_ = window_ - 1;
  newest_ = -1;
  first_clean_index_ = coefficients_.separable() ? window_ - 1 : std::numeric_limits<long long>::max();
  sums_.setZero();
  since_reanchor_ = 0;
  window_sum_.clear();
  wraps_since_sum_recompute_ = 0;
  monitor_.reset();
  moment_.reset();
  predicted_next_ = kNaN;
  window_noise_.reset();
}

double SlidingLsq::noise_std_factor() noexcept {
  // While the noise model is in use: the sandwich variance of alpha_P under the AR(1) it identifies
  // (window_noise_variance.hpp); 1 (the white std) otherwise, so a white record keeps its outputs.
  return window_noise_.row_factor(monitor_, window_);
}

// advance(), record_gap(), store(), store_sample(), update_sums(), direct_dots(), direct_solution() and
// full_window_estimate() are the per-sample path of step() and of its two other paths below: always_inline folds
// them in (GCC keeps them apart otherwise), so a sample costs no calls.
[[gnu::always_inline]] inline bool SlidingLsq::advance() noexcept {
  const bool wrapped = head_ + 1 == window_;
  head_ = wrapped ? 0 : head_ + 1;
  ++newest_;
  return wrapped;
}

[[gnu::always_inline]] inline void SlidingLsq::record_gap() noexcept {
  gap_index_[static_cast<std::size_t>(head_)] = newest_;
  first_clean_index_ = std::max(first_clean_index_, newest_ + window_);
}

[[gnu::always_inline]] inline void SlidingLsq::store(double value) noexcept {
  values_[head_] = value;
  values_[head_ + window_] = value;
}

[[gnu::always_inline]] inline double SlidingLsq::store_sample(double alpha) noexcept {
  const bool present = std::isfinite(alpha);
  if (!present) [[unlikely]]
    record_gap();
  const double value = present ? alpha : 0.0;
  store(value);
  return value;
}

[[gnu::always_inline]] inline Vector2 SlidingLsq::direct_dots() const noexcept {
  // Reads values_[head_ .. head_ + K - 1]: the window's K - 1 older samples, preceded by the newest sample's slot,
  // whose first copy step() writes after this pass; whatever that slot holds (finite: the buffer holds no NaN),
  // the leading zero weight ignores it. The newest sample enters in direct_solution(), from its register. Read
  // back from memory just after its store, inside a vector load with its neighbours, it would stall that load
  // until the store retires (a store forwards only to a load of its own size), which costs most for short
  // windows (BM_LsqDirectShort). Once per K outputs (head_ = 0)
  // the pass does read the first copy written late by the step before (values_[K - 1]): one such wait per wrap.
  const double* y = values_.data() + head_;
  return two_dots(direct_c_.data(), direct_s_.data(), y, window_);
}

[[gnu::always_inline]] inline void SlidingLsq::update_sums(double y_new, double y_old) noexcept {
  if (++since_reanchor_ >= reanchor_period_) {
    reanchor();
    return;
  }
  // u_P slides by add/remove; u_CS is moved to the new time origin by M(-dt) (see the header).
  sums_(0) += y_new - y_old;
  const Vector2 shifted = shift_back_ * sums_.tail<2>();
  sums_.tail<2>() = shifted - y_old * basis_leaving_;
  sums_(2) += y_new;  // b(0) = (0, 1)
}

void SlidingLsq::reanchor() noexcept {
  // Exact recompute u = H^T y from the buffer: discards whatever rounding the recursion accumulated.
  const auto y = window_values();
  sums_ = sum_and_two_dots(design_.col(1).data(), design_.col(2).data(), y.data(),
                           y.size());  // H = [1, b_C, b_S]
  since_reanchor_ = 0;
}

[[gnu::always_inline]] inline Vector3 SlidingLsq::direct_solution(const Vector2& older_dots,
                                                                  double newest) const noexcept {
  // The map's first column is (1/K, 0, 0): only alpha_P takes the sum.
  Vector3 z = direct_map_.rightCols<2>() * older_dots + newest_map_ * newest;
  z(0) += direct_map_(0, 0) * window_sum_.value();
  return z;
}

[[gnu::always_inline]] inline Estimate SlidingLsq::full_window_estimate(const Vector3& z) const noexcept {
  return {.alpha_p = z(0),
          .alpha_c = z(1),
          .alpha_s = z(2),
          .alpha_p_std = full_window_std_,
          .status = Status::kOk};
}

Estimate SlidingLsq::incomplete_window_estimate() noexcept {
  if (newest_ < window_ - 1) return empty_estimate(Status::kWarmup);
  if (!coefficients_.separable()) return empty_estimate(Status::kRankDeficient);
  return estimate_with_gaps();
}

Estimate SlidingLsq::estimate_with_gaps() noexcept {
  if (options_.gaps == LsqGapPolicy::kFlag) return empty_estimate(Status::kGap);
  // H of the samples present: zero rows where samples are missing (they drop out of H^T H and H^T y).
  masked_design_ = design_;
  const long long oldest = oldest_index();
  for (const long long gap : gap_index_) {
    if (gap < oldest) continue;  // left the window (or kNoGap)
    assert(oldest >= 0 && gap <= newest_);  // a complete window: the row index is in [0, K)
    masked_design_.row(static_cast<Eigen::Index>(gap - oldest)).setZero();
  }
  // Equilibrate the columns so the rank threshold compares shapes, not magnitudes.
  const Vector3 column_scale = equilibrate_lsq_columns(masked_design_, options_.rank_tolerance);
  qr_.compute(masked_design_);
  const auto& permutation = qr_.colsPermutation().indices();
  // Rank 2 suffices when the missing direction is a silent oscillation column (lsq_coefficients.hpp): pivoted
  // last, with R's third column 0, R(2, 2) = 1 and a zero right-hand side give it 0 and leave the rest exact.
  const bool silent_last =
      qr_.rank() == 2 && permutation(2) > 0 && masked_design_.col(permutation(2)).isZero(0.0);
  if (qr_.rank() < 3 && !silent_last) return empty_estimate(Status::kRankDeficient);

  // Q^T y, reflector by reflector, in place (no temporaries).
  rotated_values_ = window_values();
  double workspace = 0.0;
  for (int k = 0; k < 3; ++k) {
    rotated_values_.tail(window_ - k)
        .applyHouseholderOnTheLeft(qr_.matrixQR().col(k).tail(window_ - k - 1), qr_.hCoeffs().coeff(k),
                                   &workspace);
  }
  Matrix3 r = qr_.matrixQR().topLeftCorner<3, 3>().triangularView<Eigen::Upper>();
  if (silent_last) r(2, 2) = 1.0;
  // R c = (Q^T y)_{0..2}.
  Vector3 c = rotated_values_.head<3>();
  if (silent_last) c(2) = 0.0;
  r.triangularView<Eigen::Upper>().solveInPlace(c);
  // Z = D^{-1} P c, with P applied by its indices ((P c)(indices(i)) = c(i)): a permutation times a vector
  // would build a dynamic-size temporary.
  Vector3 z;
  for (int i = 0; i < 3; ++i) z(permutation(i)) = c(i) / column_scale(permutation(i));

  // t_ref: the same solution for the window's times tau (0 where samples are missing), its alpha_P part.
  for (int j = 0; j < window_; ++j) rotated_times_(j) = static_cast<double>(j - window_ + 1) * params_.dt;
  for (const long long gap : gap_index_) {
    if (gap >= oldest) rotated_times_(static_cast<Eigen::Index>(gap - oldest)) = 0.0;
  }
  for (int k = 0; k < 3; ++k) {
    rotated_times_.tail(window_ - k)
        .applyHouseholderOnTheLeft(qr_.matrixQR().col(k).tail(window_ - k - 1), qr_.hCoeffs().coeff(k),
                                   &workspace);
  }
  Vector3 c_times = rotated_times_.head<3>();
  if (silent_last) c_times(2) = 0.0;
  r.triangularView<Eigen::Upper>().solveInPlace(c_times);
  for (int i = 0; i < 3; ++i) {
    if (permutation(i) == 0) gap_t_ref_offset_ = c_times(i) / column_scale(0);
  }

  Estimate e;
  e.alpha_p = z(0);
  e.alpha_c = z(1);
  e.alpha_s = z(2);
  if (!std::isnan(options_.sigma)) {
    // [(H^T H)^{-1}]_11 = ||R^{-T} P^T e_1||^2 / D_11^2, since H^T H = D P R^T R P^T D.
    // P^T e_1 = e_i with indices(i) = 0.
    Vector3 x;
    for (int i = 0; i < 3; ++i) x(i) = permutation(i) == 0 ? 1.0 : 0.0;
    r.transpose().triangularView<Eigen::Lower>().solveInPlace(x);
    e.alpha_p_std = options_.sigma * x.norm() / column_scale(0);
  }
  e.status = Status::kGap;
  return e;
}

int SlidingLsq::gaps_in_window() const noexcept {
  const long long oldest = oldest_index();
  const auto in_window = [oldest](long long gap) { return gap >= oldest; };
  return static_cast<int>(std::count_if(gap_index_.begin(), gap_index_.end(), in_window));
}

[[gnu::always_inline]] inline Estimate SlidingLsq::step_recursive(double alpha) noexcept {
  advance();
  const double y_old = values_[head_];
  const double value = store_sample(alpha);
  update_sums(value, y_old);
  if (newest_ < first_clean_index_) [[unlikely]]
    return incomplete_window_estimate();
  return full_window_estimate(gram_inverse_ * sums_);
}

Estimate SlidingLsq::step_unchecked(double alpha) noexcept {
  if (options_.form == LsqForm::kRecursive) return step_recursive(alpha);
  const bool wrapped = advance();
  const double y_old = values_[head_];  // the slot about to be overwritten holds the sample that leaves
  // The sum takes the sample as it comes: a NaN or Inf makes it non-finite, so its one finiteness test per sample
  // (needed for overflow anyway) also finds gaps. The compensated sum barely drifts (compensated_sum.hpp); the
  // periodic recompute bounds even that, and the one after an overflow brings the sum back as soon as the huge
  // samples have left the window. The period counts wraps of the ring rather than samples (no counter per sample).
  window_sum_.add_difference(alpha, y_old);
  const bool recompute_due = wrapped && ++wraps_since_sum_recompute_ >= wraps_per_sum_recompute_;
  // newest_ < first_clean_index_: the window is not complete, holds a gap or is rank deficient.
  if (recompute_due || !window_sum_.finite() || newest_ < first_clean_index_) [[unlikely]] {
    return step_direct_otherwise(alpha, recompute_due);
  }
  // A complete window, direct form. The second copy of the sample is stored first: the next outputs read it. The
  // first copy is stored after the pass, which reads its slot (direct_dots()).
  values_[head_ + window_] = alpha;
  const Vector2 dots = direct_dots();
  values_[head_] = alpha;
  return full_window_estimate(direct_solution(dots, alpha));
}

Estimate SlidingLsq::step_direct_otherwise(double alpha, bool recompute_due) noexcept {
  const double value = store_sample(alpha);
  if (recompute_due || !window_sum_.finite()) {
    window_sum_ = compensated_sum(window_values().data(), window_);
    if (recompute_due) wraps_since_sum_recompute_ = 0;
  }
  if (newest_ < first_clean_index_) return incomplete_window_estimate();
  return full_window_estimate(direct_solution(direct_dots(), value));  // direct_dots ignores the first copy
}

}  // namespace accelid
