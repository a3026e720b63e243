#include "accelid/gravity/reduction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "accelid/gravity/eotvos.hpp"
#include "accelid/gravity/normal_gravity.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = std::numbers::pi / 180.0;

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  const double upper = *mid;
  return 0.5 * (upper + *std::max_element(v.begin(), mid));
}

/// Linear interpolation of y(x) at `q` on strictly increasing x; NaN outside [x.front(), x.back()].
class Interpolator {
 public:
  explicit Interpolator(std::span<const double> x) : x_(x) {}
  /// Locates q; false outside the range. Sequential queries in increasing order are O(1) each.
  bool locate(double q) noexcept {
    if (!(q >= x_.front() && q <= x_.back())) return false;
    if (q < x_[j_]) j_ = 0;
    while (j_ + 2 < x_.size() && x_[j_ + 1] <= q) ++j_;
    const double span = x_[j_ + 1] - x_[j_];
    w_ = span > 0.0 ? (q - x_[j_]) / span : 0.0;
    return true;
  }
  double at(std::span<const double> y) const noexcept { return y[j_] + w_ * (y[j_ + 1] - y[j_]); }

 private:
  std::span<const double> x_;
  std::size_t j_ = 0;
  double w_ = 0.0;
};

}  // namespace

void NavTrack::validate(const DifferentiatorOptions& diff) const {
  diff.validate();
  const std::size_t n = t.size();
  if (lat.size() != n || lon.size() != n || h.size() != n) {
    throw std::invalid_argument("navigation: t, lat, lon and h differ in length");
  }
  if (v_north.size() != v_east.size() || (!v_north.empty() && v_north.size() != n)) {
    throw std::invalid_argument(
        "navigation: v_north and v_east must both be given for every sample, or neither");
  }
  const std::size_t needed = 2 * static_cast<std::size_t>(diff.half_width) + 1;
  if (n < needed) {
    throw std::invalid_argument("navigation: " + std::to_string(n) + " samples, the differentiator needs " +
                                std::to_string(needed));
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto where = [&] { return "navigation sample " + std::to_string(i) + ": "; };
    if (!std::isfinite(t[i]) || !std::isfinite(lat[i]) || !std::isfinite(lon[i]) || !std::isfinite(h[i]) ||
        (!v_north.empty() && (!std::isfinite(v_north[i]) || !std::isfinite(v_east[i])))) {
      throw std::invalid_argument(where() + "a value is missing or not finite");
    }
    if (std::abs(lat[i]) > 90.0)
      throw std::invalid_argument(where() + "lat " + format_number(lat[i]) + " is not in [-90, 90]");
    if (i > 0 && !(t[i] > t[i - 1])) {
      throw std::invalid_argument(where() + "t " + format_number(t[i]) + " does not increase");
    }
  }
}

NavKinematics nav_kinematics(const NavTrack& nav, const DifferentiatorOptions& diff) {
  nav.validate(diff);
  const std::size_t n = nav.t.size();
  NavKinematics k;
  // The first and last half_width samples are differentiated by a one-sided fit (an extrapolation, whose noise
  // gain is many times the centred one): the track counts from the first centred fit to the last.
  k.first_centred = static_cast<std::size_t>(diff.half_width);
  k.last_centred = n - 1 - k.first_centred;
  k.lon_unwrapped.resize(n);
  k.lon_unwrapped[0] = nav.lon[0];
  for (std::size_t i = 1; i < n; ++i) {
    double step = nav.lon[i] - nav.lon[i - 1];
    step -= 360.0 * std::round(step / 360.0);
    k.lon_unwrapped[i] = k.lon_unwrapped[i - 1] + step;
  }
  k.vert_accel = differentiate(nav.t, nav.h, diff).second;
  if (!nav.v_north.empty()) {
    k.v_north = nav.v_north;
    k.v_east = nav.v_east;
    return k;
  }
  const std::vector<double> dlat = differentiate(nav.t, nav.lat, diff).first;
  const std::vector<double> dlon = differentiate(nav.t, k.lon_unwrapped, diff).first;
  k.v_north.resize(n);
  k.v_east.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const EllipsoidRadii r = ellipsoid_radii(nav.lat[i]);
    k.v_north[i] = (r.meridian + nav.h[i]) * dlat[i] * kDeg;
    k.v_east[i] = (r.prime_vertical + nav.h[i]) * std::cos(nav.lat[i] * kDeg) * dlon[i] * kDeg;
  }
  return k;
}

void GravityOptions::validate() const {
  filter.validate();
  differentiator.validate();
  if (!std::isfinite(nav_lag)) throw std::invalid_argument("nav_lag: must be finite");
  if (!std::isfinite(t0_unix)) throw std::invalid_argument("t0: must be finite");
}

double estimate_nav_lag(const NavTrack& nav, const NavKinematics& kin, std::span<const double> t,
                        std::span<const double> accel, std::span<const char> ok, double max_lag) {
  if (t.size() < 2 || accel.size() != t.size() || ok.size() != t.size()) {
    throw std::invalid_argument("estimate_nav_lag: t, accel and ok must have the same length (>= 2)");
  }
  if (!(max_lag >= 0.0) || !std::isfinite(max_lag))
    throw std::invalid_argument("nav lag range: must be >= 0");
  std::vector<double> steps;
  for (std::size_t i = 1; i < t.size(); ++i) steps.push_back(t[i] - t[i - 1]);
  const double dt = median(steps);
  const long half = std::lround(max_lag / dt);
  const double first_centred = nav.t[kin.first_centred], last_centred = nav.t[kin.last_centred];
  const auto correlation = [&](double lag) {
    Interpolator at(nav.t);
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    double n = 0.0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double q = t[i] + lag;
      if (!ok[i] || !std::isfinite(accel[i]) || !(q >= first_centred && q <= last_centred) || !at.locate(q))
        continue;
      const double a = accel[i], b = at.at(kin.vert_accel);
      sa += a, sb += b, saa += a * a, sbb += b * b, sab += a * b, n += 1.0;
    }
    if (n < 3.0) return kNaN;
    const double cov = sab - sa * sb / n, va = saa - sa * sa / n, vb = sbb - sb * sb / n;
    return va > 0.0 && vb > 0.0 ? cov / std::sqrt(va * vb) : kNaN;
  };
  std::vector<double> c(static_cast<std::size_t>(2 * half + 1));
  long best = -1;
  for (long k = -half; k <= half; ++k) {
    const double value = correlation(static_cast<double>(k) * dt);
    c[static_cast<std::size_t>(k + half)] = value;
    if (std::isfinite(value) && (best < 0 || value > c[static_cast<std::size_t>(best)])) best = k + half;
  }
  if (best < 0) {
    throw std::invalid_argument(
        "--nav-lag auto: the navigation and the estimate do not overlap (or do not vary) "
        "at any lag within +-" +
        format_number(max_lag) + " s");
  }
  double lag = static_cast<double>(best - half) * dt;
  if (best > 0 && best + 1 < static_cast<long>(c.size())) {
    const double y0 = c[static_cast<std::size_t>(best - 1)], y1 = c[static_cast<std::size_t>(best)],
                 y2 = c[static_cast<std::size_t>(best + 1)];
    const double curvature = y0 - 2.0 * y1 + y2;
    if (std::isfinite(y0) && std::isfinite(y2) && curvature < 0.0) lag += 0.5 * (y0 - y2) / curvature * dt;
  }
  return lag;
}

GravityResult reduce_gravity(std::span<const double> t, std::span<const double> accel,
                             std::span<const double> accel_std, std::span<const char> ok, const NavTrack& nav,
                             const GravityOptions& options) {
  options.validate();
  const std::size_t n = t.size();
  if (n < 2 || accel.size() != n || ok.size() != n || (!accel_std.empty() && accel_std.size() != n)) {
    throw std::invalid_argument(
        "reduce_gravity: t, accel, accel_std and ok must have the same length (>= 2)");
  }
  const NavKinematics kin = nav_kinematics(nav, options.differentiator);
  GravityResult r;
  const auto column = [n] { return std::vector<double>(n, kNaN); };
  r.lat = column(), r.lon = column(), r.h = column(), r.accel = column(), r.vert_accel = column(),
  r.eotvos = column(), r.normal_gravity = column(), r.free_air = column(), r.tide = column(),
  r.gravity = column(), r.anomaly = column(), r.anomaly_std = column();
  r.status.assign(n, GravityStatus::kOk);
  std::vector<double> steps, speeds, raw(n, kNaN), reduced(n, kNaN), variance(n, kNaN);
  for (std::size_t i = 1; i < n; ++i) {
    if (!(t[i] > t[i - 1])) {
      throw std::invalid_argument("estimate row " + std::to_string(i) + ": t " + format_number(t[i]) +
                                  " does not increase");
    }
    steps.push_back(t[i] - t[i - 1]);
  }
  r.dt = median(steps);
  Interpolator at(nav.t);
  const double first_centred = nav.t[kin.first_centred], last_centred = nav.t[kin.last_centred];
  for (std::size_t i = 0; i < n; ++i) {
    r.accel[i] = accel[i];
    const double q = t[i] + options.nav_lag;
    if (!(q >= first_centred && q <= last_centred) || !at.locate(q)) {
      r.status[i] = GravityStatus::kNoNav;
      continue;
    }
    const double lat = at.at(nav.lat), h = at.at(nav.h);
    double lon = at.at(kin.lon_unwrapped);
    lon -= 360.0 * std::floor((lon + 180.0) / 360.0);
    const double vn = at.at(kin.v_north), ve = at.at(kin.v_east);
    r.lat[i] = lat, r.lon[i] = lon, r.h[i] = h;
    r.vert_accel[i] = at.at(kin.vert_accel);
    r.eotvos[i] = eotvos(lat, h, vn, ve);
    r.normal_gravity[i] = normal_gravity(lat);
    r.free_air[i] = free_air_correction(lat, h);
    r.tide[i] = options.tide == TideModel::kLongman ? longman_tide(options.t0_unix + t[i], lat, lon, h) : 0.0;
    speeds.push_back(std::hypot(vn, ve));
    if (!ok[i]) {
      r.status[i] = GravityStatus::kEstimate;
      continue;
    }
    raw[i] = accel[i] - r.vert_accel[i] + r.eotvos[i] + r.tide[i];
    reduced[i] = raw[i] - r.normal_gravity[i] + r.free_air[i];
    if (!accel_std.empty()) variance[i] = accel_std[i] * accel_std[i];
  }
  const std::vector<double> taps = filter_taps(options.filter, r.dt);
  r.taps = taps.size();
  const FilteredSeries g = filter_zero_phase(taps, raw);
  const FilteredSeries anomaly = filter_zero_phase(taps, reduced);
  std::vector<double> squared(taps.size());
  for (std::size_t k = 0; k < taps.size(); ++k) squared[k] = taps[k] * taps[k];
  double sum_squared = 0.0;
  for (double w : squared) sum_squared += w;
  for (double& w : squared) w /= sum_squared;  // filter_zero_phase normalises: undo it below
  const FilteredSeries var = filter_zero_phase(squared, variance);
  for (std::size_t i = 0; i < n; ++i) {
    r.gravity[i] = g.value[i];
    r.anomaly[i] = anomaly.value[i];
    r.anomaly_std[i] = std::sqrt(var.value[i] * sum_squared);
    if (r.status[i] == GravityStatus::kOk && !anomaly.complete[i]) r.status[i] = GravityStatus::kEdge;
  }
  r.median_speed = median(speeds);
  r.filter_length =
      options.filter.kind == SurveyFilter::Kind::kNone ? 0.0 : static_cast<double>(taps.size() - 1) * r.dt;
  r.half_wavelength = r.filter_length * r.median_speed / 2.0;
  r.cutoff_hz = taps.size() > 1 ? filter_cutoff_hz(taps, r.dt, 0.5) : kNaN;
  return r;
}

}  // namespace accelid
