// accelid/evaluate/metrics.hpp: error statistics and settling times of one estimator's output.
//
// ErrorStats accumulates errors e = estimate - truth: count, sum e, sum e^2, max |e|, from which
//     bias = sum e / n,   RMSE = sqrt(sum e^2 / n),   max |e|.
// Samples whose estimate is NaN (warm-up, rank deficiency, a field the method does not produce) are not
// errors: they are skipped and counted separately. merge() pools two accumulators; merging in a fixed order
// gives bit-identical sums whatever thread computed each part (the Monte Carlo driver relies on this).
//
// Settling time. Given an error curve |e|(t_i) (for a Monte Carlo: the RMS over runs at each sample) and a
// threshold, the settling time over [from, to] is the first sample time t_s in [from, to] after which
// |e| <= threshold for every sample up to `to`, minus `from`: 0 when the curve never exceeds the threshold,
// NaN when it exceeds it at the last sample of the interval ("never settles"). A NaN curve value (no
// estimate yet) counts as above the threshold.
#pragma once

#include <cstdint>
#include <span>

#include "accelid/types.hpp"

namespace accelid {

struct ErrorStats {
  std::int64_t count = 0;  ///< errors accumulated
  std::int64_t missing = 0;  ///< samples skipped because the estimate was NaN
  double sum = 0.0;  ///< sum of the errors
  double sum_squares = 0.0;  ///< sum of the squared errors
  double max_abs = 0.0;  ///< largest |error| (0 while count == 0)

  /// Adds `estimate - truth`; a NaN estimate counts as missing. The truth must be finite (asserted).
  void add(double estimate, double truth) noexcept;
  /// Adds one error (finite; NaN counts as missing).
  void add_error(double error) noexcept;
  /// Pools `other` into this accumulator.
  void merge(const ErrorStats& other) noexcept;

  /// Mean error (NaN when empty).
  double bias() const noexcept;
  /// Root mean square error (NaN when empty).
  double rmse() const noexcept;
  /// Largest |error| (NaN when empty).
  double max() const noexcept;
};

/// Statistics of estimate[i] - truth[i] over i in [begin, end) (sizes asserted equal).
ErrorStats error_stats(std::span<const double> estimate, std::span<const double> truth, std::size_t begin,
                       std::size_t end) noexcept;
inline ErrorStats error_stats(std::span<const double> estimate, std::span<const double> truth) noexcept {
  return error_stats(estimate, truth, 0, estimate.size());
}

/// Settling time (see the header comment) of `error_curve` sampled at `t` (increasing; sizes asserted equal),
/// in s after `from`; NaN if it never settles or [from, to] holds no sample.
double settling_time(std::span<const double> t, std::span<const double> error_curve, double threshold,
                     double from, double to) noexcept;

}  // namespace accelid
