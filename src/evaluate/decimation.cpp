#include "accelid/evaluate/decimation.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "accelid/types.hpp"

namespace accelid {
namespace {

/// Bucket of x in [x_begin, x_end] split into n buckets (clamped).
std::size_t bucket_of(double x, double x_begin, double scale, std::size_t n) {
  const double b = std::floor((x - x_begin) * scale);
  if (!(b > 0.0)) return 0;
  if (b >= static_cast<double>(n)) return n - 1;
  return static_cast<std::size_t>(b);
}

double bucket_scale(double x_begin, double x_end, std::size_t buckets) {
  return x_end > x_begin ? static_cast<double>(buckets) / (x_end - x_begin) : 0.0;
}

}  // namespace

DecimatedSeries decimate_min_max(std::span<const double> x, std::span<const double> y, double x_begin,
                                 double x_end, std::size_t buckets) {
  DecimatedSeries out;
  const std::size_t n = std::min(x.size(), y.size());
  if (buckets == 0 || n <= 2 * buckets) {
    out.x.assign(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
    out.y.assign(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n));
    return out;
  }
  out.x.reserve(2 * buckets);
  out.y.reserve(2 * buckets);
  const double scale = bucket_scale(x_begin, x_end, buckets);
  std::size_t i = 0;
  while (i < n) {
    const std::size_t b = bucket_of(x[i], x_begin, scale, buckets);
    std::size_t lo = n, hi = n;  // rows of the bucket's smallest and largest finite value
    const std::size_t first = i;
    for (; i < n && bucket_of(x[i], x_begin, scale, buckets) == b; ++i) {
      if (!std::isfinite(y[i])) continue;
      if (lo == n || y[i] < y[lo]) lo = i;
      if (hi == n || y[i] > y[hi]) hi = i;
    }
    if (lo == n) {
      out.x.push_back(x[first]);
      out.y.push_back(kNaN);
      continue;
    }
    const std::size_t a = std::min(lo, hi), c = std::max(lo, hi);
    out.x.push_back(x[a]);
    out.y.push_back(y[a]);
    if (c != a) {
      out.x.push_back(x[c]);
      out.y.push_back(y[c]);
    }
  }
  return out;
}

DecimatedBand decimate_band(std::span<const double> x, std::span<const double> lo, std::span<const double> hi,
                            double x_begin, double x_end, std::size_t buckets) {
  DecimatedBand out;
  const std::size_t n = std::min({x.size(), lo.size(), hi.size()});
  if (buckets == 0 || n <= 2 * buckets) {
    for (std::size_t i = 0; i < n; ++i) {
      const bool ok = std::isfinite(lo[i]) && std::isfinite(hi[i]);
      out.x.push_back(x[i]);
      out.lo.push_back(ok ? lo[i] : kNaN);
      out.hi.push_back(ok ? hi[i] : kNaN);
    }
    return out;
  }
  const double scale = bucket_scale(x_begin, x_end, buckets);
  std::size_t i = 0;
  while (i < n) {
    const std::size_t b = bucket_of(x[i], x_begin, scale, buckets);
    double l = INFINITY, h = -INFINITY, sum_x = 0.0;
    std::size_t count = 0;
    const std::size_t first = i;
    for (; i < n && bucket_of(x[i], x_begin, scale, buckets) == b; ++i) {
      if (!std::isfinite(lo[i]) || !std::isfinite(hi[i])) continue;
      l = std::min(l, lo[i]);
      h = std::max(h, hi[i]);
      sum_x += x[i];
      ++count;
    }
    out.x.push_back(count > 0 ? sum_x / static_cast<double>(count) : x[first]);
    out.lo.push_back(count > 0 ? l : kNaN);
    out.hi.push_back(count > 0 ? h : kNaN);
  }
  return out;
}

std::vector<StatusInterval> status_intervals(std::span<const double> t, std::span<const double> codes,
                                             double merge_gap) {
  std::array<std::vector<StatusInterval>, kStatusCodeCount> lanes;
  const std::size_t n = std::min(t.size(), codes.size());
  for (std::size_t i = 0; i < n; ++i) {
    const double c = codes[i];
    if (!(c >= 0.0 && c < kStatusCodeCount)) continue;  // the readers refuse such codes
    auto& lane = lanes[static_cast<std::size_t>(c)];
    if (!lane.empty() && t[i] - lane.back().end <= merge_gap) {
      lane.back().end = t[i];
    } else {
      lane.push_back({t[i], t[i], static_cast<int>(c)});
    }
  }
  std::vector<StatusInterval> out;
  for (const auto& lane : lanes) out.insert(out.end(), lane.begin(), lane.end());
  return out;
}

}  // namespace accelid
