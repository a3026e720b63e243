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
  explicit Interpolator(std::span<const double> x, std::size_t j = 0) : x_(x), j_(j) {}
  std::size_t place() const noexcept { return j_; }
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

struct RowValues {
  double raw = kNaN, reduced = kNaN, variance = kNaN, speed = kNaN;
};

/// One estimate row before the filter: the navigation at t - delay + lag, the corrections, and the
/// unfiltered gravity (raw) and anomaly (reduced) when the row is ok and inside the track.
RowValues reduce_row(const NavTrack& nav, const NavKinematics& kin, const GravityOptions& options,
                     Interpolator& at, double t, double accel, double accel_std, bool ok, GravityRow& row) {
  RowValues v;
  row.time = t - options.estimator_delay;
  row.lat = row.lon = row.h = row.vert_accel = row.eotvos = row.normal_gravity = row.free_air = row.tide =
      row.gravity = row.anomaly = row.anomaly_std = kNaN;
  row.accel = accel;
  row.status = GravityStatus::kOk;
  const double q = row.time + options.nav_lag;
  const double first_centred = nav.t[kin.first_centred], last_centred = nav.t[kin.last_centred];
  if (!(q >= first_centred && q <= last_centred) || !at.locate(q)) {
    row.status = GravityStatus::kNoNav;
    return v;
  }
  const double lat = at.at(nav.lat), h = at.at(nav.h);
  double lon = at.at(kin.lon_unwrapped);
  lon -= 360.0 * std::floor((lon + 180.0) / 360.0);
  const double vn = at.at(kin.v_north), ve = at.at(kin.v_east);
  row.lat = lat, row.lon = lon, row.h = h;
  row.vert_accel = at.at(kin.vert_accel);
  row.eotvos = eotvos(lat, h, vn, ve);
  row.normal_gravity = normal_gravity(lat);
  row.free_air = free_air_correction(lat, h);
  row.tide =
      options.tide == TideModel::kLongman ? longman_tide(options.t0_unix + row.time, lat, lon, h) : 0.0;
  v.speed = std::hypot(vn, ve);
  if (!ok) {
    row.status = GravityStatus::kEstimate;
    return v;
  }
  v.raw = accel - row.vert_accel + row.eotvos + row.tide;
  v.reduced = v.raw - row.normal_gravity + row.free_air;
  if (std::isfinite(accel_std)) v.variance = accel_std * accel_std;
  return v;
}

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
  if (!std::isfinite(estimator_delay)) throw std::invalid_argument("estimator_delay: must be finite");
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
  r.time = column();
  Interpolator at(nav.t);
  GravityRow row;
  for (std::size_t i = 0; i < n; ++i) {
    const RowValues v = reduce_row(nav, kin, options, at, t[i], accel[i],
                                   accel_std.empty() ? kNaN : accel_std[i], ok[i] != 0, row);
    r.time[i] = row.time, r.accel[i] = row.accel, r.status[i] = row.status;
    r.lat[i] = row.lat, r.lon[i] = row.lon, r.h[i] = row.h, r.vert_accel[i] = row.vert_accel;
    r.eotvos[i] = row.eotvos, r.normal_gravity[i] = row.normal_gravity, r.free_air[i] = row.free_air;
    r.tide[i] = row.tide;
    if (std::isfinite(v.speed)) speeds.push_back(v.speed);
    raw[i] = v.raw, reduced[i] = v.reduced, variance[i] = v.variance;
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

double track_median_speed(const NavKinematics& kin) {
  std::vector<double> speeds;
  for (std::size_t i = kin.first_centred; i <= kin.last_centred && i < kin.v_north.size(); ++i)
    speeds.push_back(std::hypot(kin.v_north[i], kin.v_east[i]));
  return median(std::move(speeds));
}

SurveyFilter filter_for_resolution(double resolution_m, double speed) {
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m)) {
    throw std::invalid_argument("resolution: must be a finite number of metres > 0 (got " +
                                format_number(resolution_m) + ")");
  }
  if (!(speed > 0.0) || !std::isfinite(speed)) {
    throw std::invalid_argument("resolution: the track's median speed is " + format_number(speed) +
                                " m/s; a resolution in metres needs a moving platform (give --filter)");
  }
  // To the millisecond: the taps depend on round(L / (2 dt)) only, and the name stays readable.
  return {.kind = SurveyFilter::Kind::kBlackman, .length_s = std::round(2e3 * resolution_m / speed) / 1e3};
}

GravityFollower::GravityFollower(const NavTrack& nav, const GravityOptions& options, double dt)
    : nav_(nav), options_(options), dt_(dt) {
  options_.validate();
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw std::invalid_argument("gravity follow: the step dt must be > 0");
  kin_ = nav_kinematics(nav_, options_.differentiator);
  taps_ = filter_taps(options_.filter, dt_);
  squared_.resize(taps_.size());
  for (std::size_t k = 0; k < taps_.size(); ++k)
    squared_[k] = taps_[k] * taps_[k], sum_squared_ += squared_[k];
  for (double& w : squared_) w /= sum_squared_;
  half_ = (taps_.size() - 1) / 2;
  ring_.resize(taps_.size());
  cutoff_hz_ = taps_.size() > 1 ? filter_cutoff_hz(taps_, dt_, 0.5) : kNaN;
  median_speed_ = track_median_speed(kin_);
}

GravityRow GravityFollower::emit(std::size_t e) const {
  // The zero-phase window of row e over the rows pushed so far (filter_zero_phase's sums, in its order).
  const std::size_t n = ring_.size();
  GravityRow row = ring_[e % n].row;
  double g = 0.0, a = 0.0, weight = 0.0, var = 0.0, var_weight = 0.0;
  bool complete = true;
  for (std::size_t k = 0; k < n; ++k) {
    const long j = static_cast<long>(e) + static_cast<long>(k) - static_cast<long>(half_);
    if (j < 0 || j >= static_cast<long>(count_)) {
      if (taps_[k] > 0.0) complete = false;
      continue;
    }
    const Pending& p = ring_[static_cast<std::size_t>(j) % n];
    if (std::isnan(p.reduced)) {
      if (taps_[k] > 0.0) complete = false;
    } else {
      g += taps_[k] * p.raw, a += taps_[k] * p.reduced, weight += taps_[k];
    }
    if (!std::isnan(p.variance)) var += squared_[k] * p.variance, var_weight += squared_[k];
  }
  if (weight >= 0.5) row.gravity = g / weight, row.anomaly = a / weight;
  if (var_weight >= 0.5) row.anomaly_std = std::sqrt(var / var_weight * sum_squared_);
  if (row.status == GravityStatus::kOk && !complete) row.status = GravityStatus::kEdge;
  return row;
}

std::optional<GravityRow> GravityFollower::push(double t, double accel, double accel_std, bool ok) {
  if (!std::isfinite(t) || (count_ > 0 && !(t > last_t_))) {
    throw std::invalid_argument("estimate row " + std::to_string(count_) + ": t " + format_number(t) +
                                " does not increase");
  }
  last_t_ = t;
  Pending& p = ring_[count_ % ring_.size()];
  Interpolator at(nav_.t, nav_j_);
  const RowValues v = reduce_row(nav_, kin_, options_, at, t, accel, accel_std, ok, p.row);
  nav_j_ = at.place();
  p.row.index = count_;
  p.raw = v.raw, p.reduced = v.reduced, p.variance = v.variance;
  ++count_;
  if (count_ <= half_) return std::nullopt;
  return emit(count_ - 1 - half_);
}

std::vector<GravityRow> GravityFollower::finish() {
  std::vector<GravityRow> rows;
  const std::size_t first = count_ > half_ ? count_ - half_ : 0;
  for (std::size_t e = first; e < count_; ++e) rows.push_back(emit(e));
  return rows;
}

}  // namespace accelid
