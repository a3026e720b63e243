#include "accelid/estimate/whiteness_test.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "accelid/estimate/kernels/quantiles.hpp"

namespace accelid {

WhitenessTest::WhitenessTest(double alarm_rate, int period_samples) {
  assert(alarm_rate > 0.0 && alarm_rate < 0.5 && period_samples >= 1);
  const int longest = std::clamp(period_samples, 1, kMaxLag);
  for (int k = 1; k <= longest; k *= 2) lags_.push_back(k);
  if (lags_.back() != longest) lags_.push_back(longest);
  window_ = std::clamp(2 * longest, kMinWindow, kMaxWindow);
  int ring = 1;
  while (ring < window_) ring *= 2;
  ring_.assign(static_cast<std::size_t>(ring), 0.0);
  mask_ = ring - 1;
  sums_.assign(lags_.size(), 0.0);
  thresholds_.resize(lags_.size());
  for (std::size_t h = 1; h <= lags_.size(); ++h) {
    thresholds_[h - 1] = chi_squared_upper_quantile(static_cast<double>(h), alarm_rate);
  }
}

void WhitenessTest::reset() noexcept {
  std::fill(ring_.begin(), ring_.end(), 0.0);
  std::fill(sums_.begin(), sums_.end(), 0.0);
  head_ = 0;
  count_ = 0;
  since_recompute_ = 0;
  c0_ = 0.0;
  statistic_ = 0.0;
  peak_ratio_ = 0.0;
  peak_lag1_ = 0.0;
  variance_ratio_ = 1.0;
  alarm_ = false;
}

int WhitenessTest::lags_in_use() const noexcept {
  return count_ < kMinCount ? 0 : lags_within(lags_, count_);
}

double WhitenessTest::autocorrelation(int j) const noexcept {
  return c0_ > 0.0 ? sums_[static_cast<std::size_t>(j)] / c0_ : std::nan("");
}

bool WhitenessTest::push(double u) noexcept {
  if (lags_.empty() || std::isnan(u)) return alarm_;
  const double v = std::clamp(u, -kClamp, kClamp);  // +-Inf too
  // Raw pointers: the stores to the sums cannot alias the lags or the ring, so nothing is reloaded per lag.
  const int* const lags = lags_.data();
  double* const sums = sums_.data();
  const double* const ring = ring_.data();
  const int n_lags = static_cast<int>(lags_.size());
  const int mask = mask_;
  const int newest = head_ - 1;  // slot of u_{n-1}
  if (count_ == window_) {
    // Steady state: the oldest value u_{n-N} leaves with every pair it is the earlier element of, and the new
    // value enters paired with u_{n-k}; every lag is below N, so both pairs exist.
    const double old = ring[(newest - (count_ - 1)) & mask];
    c0_ += v * v - old * old;
    for (int j = 0; j < n_lags; ++j) {
      const int k = lags[j];
      sums[j] += v * ring[(newest - (k - 1)) & mask] - ring[(newest - (count_ - 1 - k)) & mask] * old;
    }
  } else {
    c0_ += v * v;
    for (int j = 0; j < n_lags; ++j) {
      const int k = lags[j];
      if (k <= count_) sums[j] += v * ring[(newest - (k - 1)) & mask];
    }
    ++count_;
  }
  ring_[static_cast<std::size_t>(head_)] = v;
  head_ = (head_ + 1) & mask_;
  // The exact recompute costs N |K|; every 16 N values it is ~|K| / 16 per value, and 16 N sliding updates of
  // clamped values leave a rounding error of ~sqrt(16 N) eps kClamp^2, far below any threshold.
  if (++since_recompute_ >= 16 * window_) {
    since_recompute_ = 0;
    recompute();
  }
  evaluate();
  return alarm_;
}

void WhitenessTest::recompute() noexcept {
  double c0 = 0.0;
  for (int b = 0; b < count_; ++b) c0 += at(b) * at(b);
  c0_ = c0;
  for (std::size_t j = 0; j < lags_.size(); ++j) {
    const int k = lags_[j];
    double s = 0.0;
    for (int b = 0; b + k < count_; ++b) s += at(b) * at(b + k);
    sums_[j] = s;
  }
}

double WhitenessTest::integrated_ratio(int h) const noexcept {
  // 1 + 2 sum r_k: r_1, then the trapezoid between consecutive lags, up to the first r_k <= 0.
  const int* const lags = lags_.data();
  const double* const sums = sums_.data();
  double previous = sums[0] / c0_;
  double sum = previous > 0.0 ? previous : 0.0;
  for (int j = 1; j < h && previous > 0.0; ++j) {
    const double r = sums[j] / c0_;
    if (!(r > 0.0)) break;
    sum += 0.5 * (previous + r) * (lags[j] - lags[j - 1]);
    previous = r;
  }
  return 1.0 + 2.0 * sum;
}

double WhitenessTest::long_run_ratio() const noexcept {
  const int h = lags_in_use();
  return h > 0 && c0_ > 0.0 ? integrated_ratio(h) : 1.0;
}

void WhitenessTest::evaluate() noexcept {
  statistic_ = 0.0;
  alarm_ = false;
  if (count_ < kMinCount || !(c0_ > 0.0)) return;
  const double n = count_;
  const int* const lags = lags_.data();
  const double* const sums = sums_.data();
  const int n_lags = static_cast<int>(lags_.size());
  double q = 0.0;
  int h = 0;
  for (; h < n_lags && 4 * lags[h] <= count_; ++h) q += sums[h] * sums[h] / (n - lags[h]);  // lags ascend
  statistic_ = n * (n + 2.0) * q / (c0_ * c0_);
  const double ratio = statistic_ / thresholds_[static_cast<std::size_t>(h - 1)];
  if (ratio > 1.0) {
    variance_ratio_ = integrated_ratio(h);
    // Correlation the std accounts for is no mismatch: the long-run variance of the values, mean u^2 times f,
    // is what a std that counts them as white must cover (noise-free data: rounding errors, correlated but
    // far below the model's noise).
    alarm_ = c0_ / n * variance_ratio_ > 1.0;
  }
  if (ratio > peak_ratio_) {
    peak_ratio_ = ratio;
    peak_lag1_ = sums[0] / c0_;
  }
}

}  // namespace accelid
