#include "accelid/evaluate/metrics.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace accelid {

void ErrorStats::add_error(double error) noexcept {
  if (std::isnan(error)) {
    ++missing;
    return;
  }
  ++count;
  sum += error;
  sum_squares += error * error;
  max_abs = std::max(max_abs, std::abs(error));
}

void ErrorStats::add(double estimate, double truth) noexcept {
  assert(std::isfinite(truth));
  add_error(estimate - truth);
}

void ErrorStats::merge(const ErrorStats& other) noexcept {
  count += other.count;
  missing += other.missing;
  sum += other.sum;
  sum_squares += other.sum_squares;
  max_abs = std::max(max_abs, other.max_abs);
}

double ErrorStats::bias() const noexcept { return count > 0 ? sum / static_cast<double>(count) : kNaN; }

double ErrorStats::rmse() const noexcept {
  return count > 0 ? std::sqrt(sum_squares / static_cast<double>(count)) : kNaN;
}

double ErrorStats::max() const noexcept { return count > 0 ? max_abs : kNaN; }

ErrorStats error_stats(std::span<const double> estimate, std::span<const double> truth, std::size_t begin,
                       std::size_t end) noexcept {
  assert(estimate.size() == truth.size());
  assert(begin <= end && end <= estimate.size());
  ErrorStats stats;
  for (std::size_t i = begin; i < end; ++i) stats.add(estimate[i], truth[i]);
  return stats;
}

double settling_time(std::span<const double> t, std::span<const double> error_curve, double threshold,
                     double from, double to) noexcept {
  assert(t.size() == error_curve.size());
  // Walk back from the last sample in [from, to]; the settling sample is the earliest of the final run of
  // samples within the threshold.
  const auto first = std::lower_bound(t.begin(), t.end(), from);
  const auto last = std::upper_bound(t.begin(), t.end(), to);
  if (first >= last) return kNaN;
  auto begin_index = static_cast<std::size_t>(first - t.begin());
  auto index = static_cast<std::size_t>(last - t.begin());
  // `!(e <= threshold)` is also true for NaN: no estimate is not a settled estimate.
  if (!(std::abs(error_curve[index - 1]) <= threshold)) return kNaN;
  while (index > begin_index && std::abs(error_curve[index - 1]) <= threshold) --index;
  return index == begin_index ? 0.0 : t[index] - from;
}

}  // namespace accelid
