// accelid/estimate/consistency_monitor.hpp: the windowed chi-square test that tells an estimator's rows
// whether the data still agree with its model (docs/consistency.md).
//
// The test. Each estimator hands the monitor one normalised squared innovation (or prediction error) per
// sample it uses, e_i = y_i^2 / var(y_i), which is chi^2(1) under the model with independent samples (the
// Kalman filter's innovations are white; the other estimators' one-step prediction errors nearly so, see their
// headers). The statistic is the sum of the last m <= W values,
//     T_n = sum_{i = n - m + 1}^{n} e_i  ~  chi^2(m)   under the model,
// and the row alarms when T_n > c_m = Q_{chi^2(m)}(1 - a), the upper a-quantile of chi^2(m) (Boost.Math), with
// a = alarm_rate. m grows from 1 to W after reset(), so the test is live from the first tested sample.
//
// Per-row false-alarm rate. For every row n the marginal law of T_n is chi^2(m_n), so P(row n flagged) = a
// exactly, whatever the overlap of the windows; by linearity the expected share of flagged clean rows is a.
// Overlap does not change that mean, only its spread: flagged rows come in runs (one large e_i alarms every row
// whose window holds it), the indicators of rows more than W apart are independent and Cov(I_i, I_j) <= a, so
// over N rows Var(share) <= a (2W - 1) / N, which is the bound the tests use (Chebyshev).
//
// Estimated noise scale. When the variance that normalises the innovations was itself estimated from the
// data (an estimator told no sigma), the values are e_i = y_i^2 / (s^2 / sigma^2 var(y_i)) with
// s^2 ~ sigma^2 chi^2(nu) / nu, so T_n / m ~ F(m, nu) rather than chi^2(m) / m (treating s^2 as independent of
// the window). set_scale_dof(nu) then makes c_m = m Q_{F(m, nu)}(1 - a), which keeps the false-alarm rate a
// on average over records (over the scatter of s^2); within one record s^2 is common to every row, so the
// rate of that record is P(chi^2(m) > (s^2 / sigma^2) c_m), above a when s came out low and below when high
// (docs/consistency.md). nu = infinity is the chi-square test above.
//
// Numerics. The sum slides by one addition and one subtraction per value; each value is clamped to c_W first
// (a value at or above c_W alarms every window that holds it either way, c_m <= c_W, so the decision is
// unchanged), which bounds the sliding sum's rounding, and the sum is recomputed from the buffer every W values
// so that it cannot accumulate. push() is O(1), noexcept and allocation-free; the buffer and the W thresholds
// are allocated at construction.
//
// Whiteness (whiteness_test.hpp). Constructed with the element's period in samples, the monitor also runs a
// Ljung-Box test on the signed normalised innovations u_i = sign(y_i) sqrt(e_i) (push(nis, error)): correlation
// that the estimator's std does not account for (coloured sensor noise, a disturbance) alarms too. The two
// tests then run at alarm_rate / 2 each, so that the union keeps an expected share of at most alarm_rate
// flagged clean rows (Bonferroni). push(nis) alone feeds the NIS test only.
//
// The noise model (noise_model.hpp). With the whiteness test, the raw u_i also feed the noise model
// (ConsistencyOptions::noise_model); while it is in use both tests run on its whitened values v_i (the NIS test
// on v_i^2), and std_factor() = sqrt(s^2 f) is the factor by which the estimator scales the std of the rows it
// tests. While it is not (white, or auto on white innovations) v_i = u_i and the NIS test gets nis itself, so
// the monitor is as without a model.
//
// Ramps (RampPrediction, WindowMoment below). A window estimator's alpha_P is a weighted mean over its window,
// so while alpha_P ramps (a slope c per sample) the estimate refers to the window's centroid and the next
// sample lies c (1 - l_P . tau) above it (tau_j = j - (K - 1), the sample times relative to the newest): a
// prediction bias that the NIS and whiteness tests see as a misfit although the estimator tracks alpha_P as
// its model says. The window estimators therefore predict the next sample with a ramp term,
//     y_hat = h^T z + kappa rho^T x,   rho = tau - L^T d,   d = (L L^T)^{-1} L tau,
//     kappa = (1 - h^T L tau) / (rho^T tau),
// where z = L x are the outputs (rows L, 3 x K), h = (1, b_C(dt), b_S(dt)) and rho is the component of the
// ramp orthogonal to the rows of L: rho^T x vanishes on every signal the rows reproduce (for the least-squares
// rows L = (H^T H)^{-1} H^T, d = H^T tau and rho is the ramp's residual off the columns of H), so the prediction
// is unchanged on the model, and it is exact on a ramp (h^T L tau + kappa rho^T tau = 1). That is the one-step
// prediction of the least-squares fit with a fourth column tau, the slope; alpha_P itself is not refitted. Its
// error variance is sigma^2 (1 + ||g||^2), g = L^T h + kappa rho, and rho^T x = m - d^T z with the window's
// first moment m = sum tau_j x_j, which slides in O(1) (WindowMoment). A curvature of alpha_P, a step, an
// oscillation the model lacks or coloured noise still leave their residual: only the straight line is absorbed.
//
// Reference: Y. Bar-Shalom, X. R. Li, T. Kirubarajan, "Estimation with Applications to Tracking and
// Navigation", Wiley 2001, sec. 5.4 (the time-average NIS test); theory in docs/consistency.md.
#pragma once

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdint>
#include <vector>

#include "accelid/estimate/noise_model.hpp"
#include "accelid/estimate/whiteness_test.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

/// Settings of the consistency test, a field of every estimator's options.
struct ConsistencyOptions {
  /// Expected share of rows of a record that fits the model flagged kModelMismatch; 0 = test off, else in
  /// (0, 0.5).
  double alarm_rate = 1e-4;
  /// W, the number of tested samples summed; 0 = automatic (default_consistency_window), else >= 1.
  int window = 0;
  /// The noise model (noise_model.hpp): white, ar1 (white plus AR(1), identified from the innovations) or auto
  /// (AR(1) while the innovations' correlation is significant). Needs the whiteness test (push(nis, error)).
  NoiseModelKind noise_model = NoiseModelKind::kWhite;

  /// Throws std::invalid_argument naming the field (alarm_rate, consistency_window) and its range.
  void validate() const;
  bool enabled() const noexcept { return alarm_rate > 0.0; }
};

/// The automatic window: one damped period in samples (stable) or 2 pi / nu (unstable), clamped to
/// [kMinDefaultWindow, kMaxDefaultWindow]. A frequency or damping error leaves a residual that repeats each
/// period, which a window of up to a period averages over. The upper clamp keeps the flagged share of each
/// clean record near the mean: false alarms come in runs of up to ~W rows, so the share's spread grows like
/// sqrt(W) (docs/consistency.md: W = 628 flagged 4 % of one clean record in ten, W = 100 at most 0.2 %), and a
/// mean NIS of about 1.6 (a 25 % larger innovation std) is still found within 100 samples.
int default_consistency_window(const OscillatorParameters& p) noexcept;
inline constexpr int kMinDefaultWindow = 20;
inline constexpr int kMaxDefaultWindow = 100;

/// One damped period in samples (stable) or 2 pi / nu (unstable), at least 1: the whiteness test's longest lag.
int whiteness_period(const OscillatorParameters& p) noexcept;

class ConsistencyMonitor {
 public:
  /// A monitor that is off (never alarms).
  ConsistencyMonitor() = default;
  /// `options` valid (validate(): an estimator's Options::validate has its rows); `window` is the resolved W
  /// (>= 1). Computes the W thresholds (Boost.Math).
  /// whiteness_period > 0 adds the whiteness test with lags up to that many samples (see "Whiteness").
  ConsistencyMonitor(const ConsistencyOptions& options, int window, int whiteness_period = 0);

  /// Feeds one normalised squared innovation (chi^2(1) under the model). A NaN value is not a test (skipped).
  /// Returns alarm().
  bool push(double nis) noexcept;
  /// The same, and `error` (the innovation or prediction error whose square over its variance is `nis`; only
  /// its sign is used) feeds the whiteness test with sign(error) sqrt(nis). Returns alarm().
  bool push(double nis, double error) noexcept;
  /// The NIS test alone alarms / the whiteness test alone alarms.
  bool variance_alarm() const noexcept { return variance_alarm_; }
  bool whiteness_alarm() const noexcept { return whiteness_.alarm(); }
  /// The whiteness test (off unless constructed with a period).
  const WhitenessTest& whiteness() const noexcept { return whiteness_; }
  /// The noise model (white unless constructed with a period and a noise_model other than white).
  const NoiseModel& noise() const noexcept { return noise_; }
  /// Puts an identification made elsewhere in use before the noise model's engine tests (NoiseModel::prime()).
  void prime_noise(const NoiseParameters& model) noexcept { noise_.prime(model); }
  /// The factor on alpha_p_std of the latest tested row: sqrt(s^2 f) while the AR(1) model is in use, else 1.
  double std_factor() const noexcept { return noise_.std_factor(); }
  /// True while the current window's statistic exceeds its threshold.
  bool alarm() const noexcept { return alarm_; }
  /// kOk becomes kModelMismatch while alarm(); every other status is kept.
  Status apply(Status status) const noexcept {
    return alarm_ && status == Status::kOk ? Status::kModelMismatch : status;
  }
  /// Empties the window (no alarm).
  void reset() noexcept;
  /// The normalising variance was estimated with `dof` degrees of freedom (infinity: known): thresholds from
  /// F(m, dof) (see "Estimated noise scale"). Not per sample: W quantiles, no allocation.
  void set_scale_dof(double dof) noexcept;

  bool enabled() const noexcept { return !thresholds_.empty(); }
  int window() const noexcept { return static_cast<int>(thresholds_.size()); }
  /// Values in the window now (0..W).
  int count() const noexcept { return count_; }
  /// T_n, the current window's sum of (clamped) values.
  double statistic() const noexcept { return sum_; }
  /// c_m for m = count() (NaN when the window is empty).
  double threshold() const noexcept {
    return count_ > 0 ? thresholds_[static_cast<std::size_t>(count_ - 1)] : kNaN;
  }
  /// c_m for any m in 1..W.
  double threshold(int m) const noexcept { return thresholds_[static_cast<std::size_t>(m - 1)]; }

 private:
  void compute_thresholds() noexcept;

  std::vector<double> thresholds_;  // c_1 .. c_W
  std::vector<double> values_;  // ring of the last W clamped values
  int head_ = 0;  // slot of the next value
  int count_ = 0;
  int since_recompute_ = 0;
  double sum_ = 0.0;
  double clamp_ = 0.0;  // c_W
  double alarm_rate_ = 0.0;
  double scale_dof_ = 0.0;  // 0: known scale (chi-square thresholds)
  bool alarm_ = false;
  bool variance_alarm_ = false;
  WhitenessTest whiteness_;
  NoiseModel noise_;
};

/// The ramp term of a window estimator's one-step prediction (see "Ramps" above): y_hat = h^T z +
/// kappa (m - d^T z), z the outputs, m the window's first moment (WindowMoment::moment()).
struct RampPrediction {
  Vector3 d = Vector3::Zero();  ///< (L L^T)^{-1} L tau
  double kappa = 0.0;  ///< (1 - h^T L tau) / (rho^T tau); 0: no ramp term (the ramp lies in the rows' span)
  double variance_factor = 1.0;  ///< var(y - y_hat) / sigma^2 = 1 + ||L^T h + kappa rho||^2

  /// The prediction from the outputs z = L x and the first moment m of the same window.
  double predict(const Vector3& h, const Vector3& z, double moment) const noexcept {
    return h.dot(z) + kappa * (moment - d.dot(z));
  }
};

/// d = (L L^T)^{-1} L tau for rows L (3 x K, column K - 1 the newest sample), by LDLT of the 3 x 3 L L^T (O(K),
/// no allocation); zero when L L^T is not positive definite (e.g. zero weights).
template <class Rows>
Vector3 ramp_projection(const Rows& rows) noexcept {
  const Eigen::Index k = rows.cols();
  Matrix3 gram = Matrix3::Zero();
  Vector3 lt = Vector3::Zero();
  for (Eigen::Index j = 0; j < k; ++j) {
    const Vector3 l = rows.col(j);
    gram.noalias() += l * l.transpose();
    lt += static_cast<double>(j - (k - 1)) * l;
  }
  const Eigen::LDLT<Matrix3> ldlt(gram);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !(ldlt.vectorD().minCoeff() > 0.0))
    return Vector3::Zero();
  const Vector3 d = ldlt.solve(lt);
  return d.allFinite() ? d : Vector3::Zero();
}

/// kappa and the variance factor for rows L, h and d (ramp_projection(), or H^T tau for least-squares rows).
/// O(K), no allocation. kappa = 0 (the prediction h^T z alone) when rho^T tau <= 1e-12 tau^T tau: a window so
/// short that the ramp is in the span of the rows.
template <class Rows>
RampPrediction ramp_prediction(const Rows& rows, const Vector3& h, const Vector3& d) noexcept {
  const Eigen::Index k = rows.cols();
  double lh2 = 0.0, lh_rho = 0.0, rho2 = 0.0, rho_tau = 0.0, tau2 = 0.0, h_lt = 0.0;
  for (Eigen::Index j = 0; j < k; ++j) {
    const Vector3 l = rows.col(j);
    const double tau = static_cast<double>(j - (k - 1));
    const double lh = h.dot(l);
    const double rho = tau - d.dot(l);
    lh2 += lh * lh;
    lh_rho += lh * rho;
    rho2 += rho * rho;
    rho_tau += rho * tau;
    tau2 += tau * tau;
    h_lt += lh * tau;
  }
  RampPrediction out;
  out.d = d;
  if (rho_tau > 1e-12 * tau2 && std::isfinite(rho_tau))
    out.kappa = (1.0 - h_lt) / rho_tau;
  else
    out.d = Vector3::Zero();
  out.variance_factor = 1.0 + lh2 + 2.0 * out.kappa * lh_rho + out.kappa * out.kappa * rho2;
  return out;
}

/// The first moment m = sum_j tau_j x_j (tau_j = j - (K - 1), j = 0 the oldest) and the sum of a sliding window
/// of K values, slid in O(1) per value and recomputed from the window every K values (so that rounding cannot
/// accumulate) or while it is not finite.
class WindowMoment {
 public:
  WindowMoment() = default;
  explicit WindowMoment(int window) : window_(window) {}
  void reset() noexcept {
    sum_ = 0.0;
    moment_ = 0.0;
    since_recompute_ = 0;
  }
  /// `entering` joined the window and `leaving` left it; `window` points at the K values after the slide,
  /// oldest first (read only for the recompute).
  void slide(double entering, double leaving, const double* window) noexcept {
    // Every older value's tau drops by one: m' = m - (sum - leaving) - tau_0 leaving, tau_0 = -(K - 1).
    moment_ += static_cast<double>(window_) * leaving - sum_;
    sum_ += entering - leaving;
    if (++since_recompute_ >= window_ || !std::isfinite(moment_) || !std::isfinite(sum_)) recompute(window);
  }
  void recompute(const double* window) noexcept {
    double s = 0.0, m = 0.0;
    for (int j = 0; j < window_; ++j) {
      s += window[j];
      m += static_cast<double>(j - (window_ - 1)) * window[j];
    }
    sum_ = s;
    moment_ = m;
    since_recompute_ = 0;
  }
  double moment() const noexcept { return moment_; }
  double sum() const noexcept { return sum_; }

 private:
  int window_ = 0;
  int since_recompute_ = 0;
  double sum_ = 0.0;
  double moment_ = 0.0;
};

}  // namespace accelid
