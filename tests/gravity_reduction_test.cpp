// The reduction along a survey line on a synthetic track whose gravity is known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "accelid/gravity/eotvos.hpp"
#include "accelid/gravity/normal_gravity.hpp"
#include "accelid/gravity/reduction.hpp"

namespace accelid {
namespace {

constexpr double kPi = std::numbers::pi;

/// A ship heading east then north-east at 5-7 m/s with 1.5 m of 8 s heave; the anomaly is 20 mGal x
/// sin(2 pi x / 20 km) of the distance x sailed. The meter reads f = gamma(phi, h) + anomaly + h'' - E.
struct Swell {
  double amplitude, period, phase;
};
constexpr Swell kSwell[] = {{1.0, 8.0, 0.0}, {0.6, 11.3, 1.0}, {0.4, 6.1, 2.0}};

struct Synthetic {
  NavTrack nav;
  std::vector<double> t, accel, anomaly_true, sigma, speed;
  std::vector<char> ok;
};

Synthetic make_track(double nav_lag, bool velocities) {
  Synthetic s;
  const double duration = 3600.0;
  const auto speed = [](double t) { return 5.0 + 2.0 * std::sin(2.0 * kPi * t / 3000.0); };
  const auto heading = [](double t) {
    return (90.0 - 45.0 / (1.0 + std::exp(-(t - 1800.0) / 60.0))) * kPi / 180.0;
  };
  // Integrate the track at 0.01 s (position, distance), sample the navigation at 1 Hz and the meter at 10 Hz.
  double lat = 45.0, lon = 179.9, dist = 0.0;
  const double step = 0.01;
  for (long i = 0; i <= static_cast<long>(duration / step); ++i) {
    const double t = static_cast<double>(i) * step;
    const double v = speed(t), a = heading(t);
    const double vn = v * std::cos(a), ve = v * std::sin(a);
    // Heave: three incommensurate swells (a single sinusoid would make the lag ambiguous by its period).
    double h = 10.0, hdd = 0.0;
    for (const auto& [amplitude, period, phase] : kSwell) {
      const double w = 2.0 * kPi / period;
      h += amplitude * std::sin(w * t + phase), hdd -= amplitude * w * w * std::sin(w * t + phase);
    }
    if (i % 100 == 0) {
      s.nav.t.push_back(t + nav_lag), s.nav.lat.push_back(lat),
          s.nav.lon.push_back(lon > 180.0 ? lon - 360.0 : lon);
      s.nav.h.push_back(h);
      if (velocities) s.nav.v_north.push_back(vn), s.nav.v_east.push_back(ve);
    }
    if (i % 10 == 0) {
      const double anomaly = 20.0 * kMgal * std::sin(2.0 * kPi * dist / 20000.0);
      s.t.push_back(t);
      s.anomaly_true.push_back(anomaly);
      s.accel.push_back(normal_gravity_at_height(lat, h) + anomaly + hdd - eotvos(lat, h, vn, ve));
      s.sigma.push_back(0.5 * kMgal);
      s.speed.push_back(v);
      s.ok.push_back(1);
    }
    const EllipsoidRadii r = ellipsoid_radii(lat);
    lat += vn / (r.meridian + h) * step * 180.0 / kPi;
    lon += ve / ((r.prime_vertical + h) * std::cos(lat * kPi / 180.0)) * step * 180.0 / kPi;
    dist += v * step;
  }
  return s;
}

TEST(GravityReduction, RecoversTheAnomalyOfASyntheticLineThroughTheFilter) {
  for (bool velocities : {true, false}) {
    const Synthetic s = make_track(0.0, velocities);
    GravityOptions o;
    o.filter = parse_survey_filter("blackman:240");
    const GravityResult r = reduce_gravity(s.t, s.accel, s.sigma, s.ok, s.nav, o);
    const FilteredSeries truth = filter_zero_phase(filter_taps(o.filter, r.dt), s.anomaly_true);
    double worst = 0.0;
    std::size_t ok_rows = 0;
    for (std::size_t i = 0; i < s.t.size(); ++i) {
      if (r.status[i] != GravityStatus::kOk) continue;
      ++ok_rows;
      worst = std::max(worst, std::abs(r.anomaly[i] - truth.value[i]));
    }
    // The rows within half_width samples (3 s) of the track's ends have no navigation, the next half filter
    // length (120 s) are `edge`, the rest ok.
    const double no_nav = 10.0 * o.differentiator.half_width;
    EXPECT_NEAR(static_cast<double>(ok_rows), static_cast<double>(s.t.size()) - 2.0 * (no_nav + 1200.0), 4.0);
    // Left after the filter: the part of the swell's vertical acceleration (~6e4 mGal) that the 1 Hz
    // differentiator's +-3 s fit and the linear interpolation to 10 Hz miss (10 % at a 6 s period), through the
    // Blackman stop band (|H| of a few 1e-6 there), and the differentiated velocities' error in E. 0.05 mGal
    // is 1/400 of the anomaly.
    EXPECT_LE(worst, 0.05 * kMgal) << (velocities ? "given velocities" : "differentiated velocities");
    std::vector<double> speeds = s.speed;
    std::nth_element(speeds.begin(), speeds.begin() + static_cast<long>(speeds.size() / 2), speeds.end());
    EXPECT_NEAR(r.median_speed, speeds[speeds.size() / 2], 0.01);
    EXPECT_NEAR(r.half_wavelength, 240.0 * r.median_speed / 2.0, 1e-9);
    EXPECT_NEAR(r.filter_length, 240.0, 1e-9);
    // anomaly_std: 0.5 mGal white through the filter, sqrt(sum w^2) of 2401 Blackman taps.
    const std::vector<double> w = filter_taps(o.filter, r.dt);
    double sum2 = 0.0;
    for (double v : w) sum2 += v * v;
    EXPECT_NEAR(r.anomaly_std[s.t.size() / 2], 0.5 * kMgal * std::sqrt(sum2), 1e-12);
  }
}

TEST(GravityReduction, FindsAConstantNavigationLagByCrossCorrelation) {
  for (double lag : {3.7, -12.25}) {
    const Synthetic s = make_track(lag, true);
    GravityOptions o;
    const NavKinematics kin = nav_kinematics(s.nav, o.differentiator);
    const double found = estimate_nav_lag(s.nav, kin, s.t, s.accel, s.ok, 30.0);
    // The parabola through the correlation's peak on the 0.1 s grid: within a tenth of a step of the truth.
    EXPECT_NEAR(found, lag, 0.02);
  }
}

TEST(GravityReduction, RowsOutsideTheTrackOrNotOkAreFlaggedNotDropped) {
  Synthetic s = make_track(0.0, true);
  s.ok[5000] = 0;
  GravityOptions o;
  o.filter = parse_survey_filter("gaussian:60");
  o.nav_lag = 100.0;  // read at t + 100 s: the last 100 s have no navigation
  const GravityResult r = reduce_gravity(s.t, s.accel, {}, s.ok, s.nav, o);
  ASSERT_EQ(r.status.size(), s.t.size());
  EXPECT_EQ(r.status.back(), GravityStatus::kNoNav);
  EXPECT_TRUE(std::isnan(r.lat.back()));
  EXPECT_EQ(r.status[70], GravityStatus::kEdge);
  EXPECT_EQ(r.status[5000], GravityStatus::kEstimate);
  EXPECT_EQ(r.status[5001], GravityStatus::kEdge);  // its window holds the gap
  EXPECT_EQ(r.status[20000], GravityStatus::kOk);
  EXPECT_TRUE(std::isnan(r.anomaly_std[20000]));  // no accel_std given
}

TEST(GravityReduction, BadNavigationIsRejectedNamingTheSample) {
  Synthetic s = make_track(0.0, false);
  s.nav.t[7] = s.nav.t[6];
  try {
    (void)nav_kinematics(s.nav);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 7"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace accelid
