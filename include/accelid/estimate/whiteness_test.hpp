// accelid/estimate/whiteness_test.hpp: the portmanteau (Ljung-Box) test of the consistency monitor: are an
// estimator's normalised innovations white, as its alpha_p_std assumes (docs/consistency.md)?
//
// Why. The windowed chi-square test of the NIS (consistency_monitor.hpp) checks the innovations' variance. It
// cannot see correlation: AR(1) sensor noise of a few seconds' correlation time leaves the innovations' variance
// about right while every method's alpha_p_std, which counts each sample as independent, is several times too
// small. Correlation the std does not account for must not pass as `ok`.
//
// The test. The estimator's signed normalised innovations u_i = y_i / sqrt(var(y_i)) (N(0, 1), white under the
// model) enter a sliding window of the last n <= N values. For each lag k of a fixed set K (1, 2, 4, ... up to
// one period of the element in samples, and the period itself) the window keeps the lagged sum
// C_k = sum u_i u_{i-k} over the pairs inside it, and C_0 = sum u_i^2. With r_k = C_k / C_0 the Ljung-Box
// statistic
//     Q = n (n + 2) sum_{k in K, 4 k <= n} r_k^2 / (n - k)   ~  chi^2(h),  h = the number of lags summed,
// under the null of white innovations (G. M. Ljung, G. E. P. Box, "On a measure of lack of fit in time series
// models", Biometrika 65 (1978); the chi-square law is asymptotic in n), and the row alarms when Q exceeds the
// upper alarm_rate quantile of chi^2(h) and the correlation is one the std does not cover: the values'
// long-run variance (C_0 / n) f, f = 1 + 2 sum r_k (variance_ratio()), exceeds the 1 a white N(0, 1) sequence
// has (so correlated innovations far smaller than the model's noise, e.g. rounding on noise-free data, do not
// alarm). A lag enters once the window holds 4 k values, so the test is live
// after kMinCount values with the short lags and gains the long ones as the window fills. Normalising by C_0
// makes the test blind to the innovations' scale (that is the NIS test's job), and a fixed lag set of powers
// of two keeps the cost bounded: an AR(1) or any low-frequency colouring shows at lag 1 already, a residual
// that repeats once a period at the period.
//
// Per-row false-alarm rate. As for the NIS test, every row's Q has (asymptotically) the law chi^2(h), so the
// expected share of flagged clean rows is alarm_rate whatever the overlap; alarms come in runs of up to N rows,
// so over M rows Var(share) <= a (2 N - 1) / M.
//
// Cost. push() is O(|K|) (about 12 lags: two multiply-adds each, one entering and one leaving pair), noexcept
// and allocation-free; the ring (a power of two >= N), the lags and the thresholds are allocated at
// construction. Every 16 N values the sums are recomputed from the ring (O(N |K|), |K| / 16 amortised), so
// rounding cannot accumulate; each value is clamped to |u| <= kClamp first, which bounds what one wild value can do
// to the sums.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace accelid {

class WhitenessTest {
 public:
  /// Values clamped to this magnitude (a 10-sigma innovation already alarms the NIS test).
  static constexpr double kClamp = 10.0;
  /// Values in the window before the first lag is tested.
  static constexpr int kMinCount = 64;
  /// Longest lag tested, samples (the period is clamped to it).
  static constexpr int kMaxLag = 1024;
  /// The window N is 2 * the longest lag, clamped to [kMinWindow, kMaxWindow].
  static constexpr int kMinWindow = 256;
  static constexpr int kMaxWindow = 2048;

  /// A test that is off (never alarms).
  WhitenessTest() = default;
  /// alarm_rate in (0, 0.5) (asserted; the owner validates it), period_samples >= 1: one period of the element
  /// in samples (the longest lag).
  WhitenessTest(double alarm_rate, int period_samples);

  /// Feeds one normalised innovation (N(0, 1), white under the model); NaN is not a test (skipped). Returns alarm().
  bool push(double u) noexcept;
  bool alarm() const noexcept { return alarm_; }
  void reset() noexcept;

  bool enabled() const noexcept { return !lags_.empty(); }
  /// N, the window in values.
  int window() const noexcept { return window_; }
  /// Values in the window now (0..N).
  int count() const noexcept { return count_; }
  const std::vector<int>& lags() const noexcept { return lags_; }
  /// Lags in the statistic now (those with 4 k <= count()).
  int lags_in_use() const noexcept;
  /// How many of the ascending `lags` have 4 k <= `values`: the lags whose r_k a window of that many values
  /// estimates well enough to test (the rule of lags_in_use()).
  static int lags_within(const std::vector<int>& lags, double values) noexcept {
    int h = 0;
    while (h < static_cast<int>(lags.size()) && 4.0 * lags[static_cast<std::size_t>(h)] <= values) ++h;
    return h;
  }
  /// The signed normalised innovation u = sign(error) sqrt(nis) that the tests take, clamped as push() clamps.
  static double signed_value(double nis, double error) noexcept {
    return std::clamp(std::copysign(std::sqrt(nis), error), -kClamp, kClamp);
  }
  /// Q of the current window (0 before kMinCount values).
  double statistic() const noexcept { return statistic_; }
  /// The threshold for `h` lags (1..lags().size()).
  double threshold(int h) const noexcept { return thresholds_[static_cast<std::size_t>(h - 1)]; }
  /// r_k of the current window for lags()[j] (NaN while C_0 is 0).
  double autocorrelation(int j) const noexcept;
  /// The largest |Q| / threshold seen since construction or reset() (>= 1: it alarmed), for the summary.
  double peak_ratio() const noexcept { return peak_ratio_; }
  /// r_1 of the window at the peak above (the lag-1 autocorrelation that alarmed most).
  double peak_lag1() const noexcept { return peak_lag1_; }
  /// While the test alarms: f = 1 + 2 sum_{k >= 1} r_k, the long-run variance of the values relative to their
  /// variance (a sum of m consecutive values has variance ~ f m var(u)), from the lags in use: the sum is
  /// integrated over the lag set by the trapezoid rule and truncated at the first r_k <= 0 (Geyer's initial
  /// positive sequence), floored at 1. 1 while the test does not alarm (the values are white as far as it can
  /// tell): a detector fed by it keeps its white-noise behaviour on white data.
  double variance_ratio() const noexcept { return alarm_ ? variance_ratio_ : 1.0; }
  /// f as above from the lags in use whether the test alarms or not (1 before kMinCount values).
  double long_run_ratio() const noexcept;
  /// r_1 of the current window (0 before kMinCount values).
  double lag1() const noexcept { return count_ >= kMinCount && c0_ > 0.0 ? sums_[0] / c0_ : 0.0; }
  /// C_0 / n, the mean square of the (clamped) values in the window (1 before kMinCount values).
  double mean_square() const noexcept { return count_ >= kMinCount && c0_ > 0.0 ? c0_ / count_ : 1.0; }

 private:
  double at(int back) const noexcept {  // u_{n - back}, back < count_
    return ring_[static_cast<std::size_t>((head_ - 1 - back) & mask_)];
  }
  void recompute() noexcept;
  void evaluate() noexcept;
  double integrated_ratio(int h) const noexcept;

  std::vector<int> lags_;
  std::vector<double> thresholds_;  // for h = 1 .. |K|
  std::vector<double> sums_;  // C_k per lag
  std::vector<double> ring_;
  int mask_ = 0;
  int window_ = 0;
  int head_ = 0;  // slot of the next value
  int count_ = 0;
  int since_recompute_ = 0;
  double c0_ = 0.0;
  double statistic_ = 0.0;
  double peak_ratio_ = 0.0;
  double peak_lag1_ = 0.0;
  double variance_ratio_ = 1.0;
  bool alarm_ = false;
};

}  // namespace accelid
