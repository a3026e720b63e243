// accelid/evaluate/decimation.hpp: large records drawn per pixel column (`accelid plot`, estimate_plot.hpp).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace accelid {

/// A line as drawn: points in time order (NaN y breaks the line).
struct DecimatedSeries {
  std::vector<double> x, y;
};
/// A band as drawn: per point, the lower and upper edge.
struct DecimatedBand {
  std::vector<double> x, lo, hi;
};

/// Min/max decimation of (x, y) over [x_begin, x_end] split into `buckets` equal time buckets: each bucket
/// with finite values keeps its smallest and its largest (both, in time order; one when they are the same
/// point), a bucket whose values are all NaN keeps one NaN point. Points outside [x_begin, x_end] fall into the
/// end buckets. With at most 2 * buckets points the series is returned unchanged. x must not decrease.
DecimatedSeries decimate_min_max(std::span<const double> x, std::span<const double> y, double x_begin,
                                 double x_end, std::size_t buckets);
/// The same for a band: per bucket the smallest lower edge and the largest upper edge at the bucket's mean x
/// (rows where either edge is NaN are skipped; a bucket without a finite pair keeps one NaN point).
DecimatedBand decimate_band(std::span<const double> x, std::span<const double> lo, std::span<const double> hi,
                            double x_begin, double x_end, std::size_t buckets);

/// Rows of one status from `begin` to `end` (the times of the first and the last row).
struct StatusInterval {
  double begin = 0.0, end = 0.0;
  int code = 0;
};
/// The intervals of each status code (0..6), sorted by code then time; rows of one code less than
/// `merge_gap` apart (one pixel column) join one interval. `codes` are the status codes of rows at times `t`.
std::vector<StatusInterval> status_intervals(std::span<const double> t, std::span<const double> codes,
                                             double merge_gap);

}  // namespace accelid
