#include "accelid/estimate/consistency_monitor.hpp"
#include "accelid/estimate/option_table.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <numbers>

#include "accelid/estimate/kernels/quantiles.hpp"

namespace accelid {

namespace {
// The rows every estimator's table has (option_table.hpp): one check for the monitor and the estimators.
constexpr std::array<OptionRow<ConsistencyOptions>, 3> kConsistencyOptionRows{{
    alarm_rate_row<ConsistencyOptions>(),
    consistency_window_row<ConsistencyOptions>(&ConsistencyOptions::window),
    noise_model_row<ConsistencyOptions>(),
}};
}  // namespace

void ConsistencyOptions::validate() const {
  validate_rows<ConsistencyOptions>(*this, kConsistencyOptionRows);
}

int default_consistency_window(const OscillatorParameters& p) noexcept {
  const double samples = 2.0 * std::numbers::pi / (p.damped_rate() * p.dt);
  if (!(samples >= kMinDefaultWindow)) return kMinDefaultWindow;  // NaN too
  return samples > kMaxDefaultWindow ? kMaxDefaultWindow : static_cast<int>(std::lround(samples));
}

int whiteness_period(const OscillatorParameters& p) noexcept {
  const double samples = 2.0 * std::numbers::pi / (p.damped_rate() * p.dt);
  if (!(samples >= 1.0)) return 1;  // NaN too
  return samples > WhitenessTest::kMaxLag ? WhitenessTest::kMaxLag : static_cast<int>(std::lround(samples));
}

ConsistencyMonitor::ConsistencyMonitor(const ConsistencyOptions& options, int window, int whiteness_period) {
  // The options were validated by their owner (an estimator's Options::validate has the same rows).
  assert(options.alarm_rate == 0.0 || (options.alarm_rate > 0.0 && options.alarm_rate < 0.5));
  require_parameter(window >= 1, "consistency_window", window, "must be >= 1 (tested samples summed)");
  if (!options.enabled()) return;
  alarm_rate_ = options.alarm_rate;
  if (whiteness_period > 0) {
    // Two tests at half the rate each: their union flags at most alarm_rate of clean rows.
    alarm_rate_ = 0.5 * options.alarm_rate;
    whiteness_ = WhitenessTest(alarm_rate_, whiteness_period);
    noise_ = NoiseModel(options.noise_model, alarm_rate_, whiteness_period);
  }
  thresholds_.resize(static_cast<std::size_t>(window));
  compute_thresholds();
  values_.assign(static_cast<std::size_t>(window), 0.0);
}

void ConsistencyMonitor::compute_thresholds() noexcept {
  const int window = static_cast<int>(thresholds_.size());
  for (int m = 1; m <= window; ++m) {
    double c = 0.0;
    if (scale_dof_ > 0.0 && std::isfinite(scale_dof_)) {
      c = m * fisher_f_upper_quantile(m, scale_dof_, alarm_rate_);
    } else {
      c = chi_squared_upper_quantile(m, alarm_rate_);
    }
    thresholds_[static_cast<std::size_t>(m - 1)] = c;
  }
  clamp_ = thresholds_.empty() ? 0.0 : thresholds_.back();
}

void ConsistencyMonitor::set_scale_dof(double dof) noexcept {
  const double d = dof > 0.0 ? dof : 0.0;
  if (d == scale_dof_ || thresholds_.empty()) return;
  scale_dof_ = d;
  // Valid arguments (m >= 1, dof > 0, 0 < a < 0.5): Boost.Math does not throw here.
  compute_thresholds();
  reset();
}

void ConsistencyMonitor::reset() noexcept {
  std::fill(values_.begin(), values_.end(), 0.0);
  head_ = 0;
  count_ = 0;
  since_recompute_ = 0;
  sum_ = 0.0;
  alarm_ = false;
  variance_alarm_ = false;
  whiteness_.reset();
  noise_.reset();
}

bool ConsistencyMonitor::push(double nis) noexcept {
  if (thresholds_.empty() || std::isnan(nis)) return alarm_;
  const double v = nis < clamp_ ? nis : clamp_;  // +Inf clamps too
  const int w = window();
  double& slot = values_[static_cast<std::size_t>(head_)];
  const double leaving = count_ == w ? slot : 0.0;
  slot = v;
  head_ = head_ + 1 == w ? 0 : head_ + 1;
  if (count_ < w) ++count_;
  if (++since_recompute_ >= w) {
    // Exact recompute: rounding of the sliding sum cannot build up.
    since_recompute_ = 0;
    double s = 0.0;
    for (int i = 0; i < count_; ++i) s += values_[static_cast<std::size_t>(i)];
    sum_ = s;
  } else {
    sum_ += v - leaving;
  }
  variance_alarm_ = sum_ > thresholds_[static_cast<std::size_t>(count_ - 1)];
  alarm_ = variance_alarm_ || whiteness_.alarm();
  return alarm_;
}

bool ConsistencyMonitor::push(double nis, double error) noexcept {
  if (thresholds_.empty() || std::isnan(nis)) return alarm_;
  if (!whiteness_.enabled()) return push(nis);
  const double v = noise_.push(WhitenessTest::signed_value(nis, error));
  whiteness_.push(v);
  return push(noise_.active() ? v * v : nis);
}

}  // namespace accelid
