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

/// A ship at constant latitude and height sailing east at 5 m/s, over an anomaly that is a ramp in time,
/// c s (1 mGal per minute). The estimator's output at t is the specific force at t - D (D = 40 s late).
struct Ramp {
  NavTrack nav;
  std::vector<double> t, accel;
  std::vector<char> ok;
  double c = kMgal / 60.0, delay = 40.0;
};

Ramp make_ramp() {
  Ramp r;
  const double lat = 30.0, v = 5.0;
  const EllipsoidRadii radii = ellipsoid_radii(lat);
  const auto lon = [&](double t) {
    return 20.0 + v * t / (radii.prime_vertical * std::cos(lat * kPi / 180.0)) * 180.0 / kPi;
  };
  for (int i = 0; i <= 1800; ++i) {
    const double t = i;
    r.nav.t.push_back(t), r.nav.lat.push_back(lat), r.nav.lon.push_back(lon(t)), r.nav.h.push_back(0.0);
  }
  const double f0 = normal_gravity(lat) - eotvos(lat, 0.0, 0.0, v);
  for (int i = 0; i <= 3600; ++i) {
    const double t = 0.5 * i;
    r.t.push_back(t);
    r.accel.push_back(f0 + r.c * (t - r.delay));  // what the meter sensed D seconds ago
    r.ok.push_back(1);
  }
  return r;
}

TEST(GravityReduction, ADelayedRampIsReducedAtTheTimeTheEstimateRefersTo) {
  // A symmetric filter passes a ramp unchanged (sum w_k = 1, sum k w_k = 0), so the anomaly of an ok row is
  // exactly c x (its time): c (t - D) at row.time = t - D with the delay stated; with none, the row is read
  // at t and is c D (0.67 mGal) behind the truth there. Both within 1e-4 mGal: what is left of E and gamma,
  // constant along the line, after the interpolation of lon and the differentiated v_E.
  const Ramp r = make_ramp();
  for (double delay : {r.delay, 0.0}) {
    GravityOptions o;
    o.filter = parse_survey_filter("blackman:120");
    o.estimator_delay = delay;
    const GravityResult g = reduce_gravity(r.t, r.accel, {}, r.ok, r.nav, o);
    std::size_t ok = 0;
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      if (g.status[i] != GravityStatus::kOk) continue;
      ++ok;
      EXPECT_DOUBLE_EQ(g.time[i], r.t[i] - delay);
      const double error = g.anomaly[i] - r.c * g.time[i];
      EXPECT_NEAR(error, -r.c * (r.delay - delay), 1e-4 * kMgal) << "delay " << delay << ", row " << i;
    }
    EXPECT_GT(ok, 2000u);
  }
}

TEST(GravityFollower, RowForRowTheFilesReductionAndCausal) {
  Synthetic s = make_track(0.0, false);
  s.ok[7000] = 0;  // a gap inside the record
  GravityOptions o;
  o.filter = parse_survey_filter("blackman:60");
  o.estimator_delay = 2.5;
  const GravityResult file = reduce_gravity(s.t, s.accel, s.sigma, s.ok, s.nav, o);
  const double dt = s.t[1] - s.t[0];
  GravityFollower live(s.nav, o, dt);
  const std::size_t half = (live.taps() - 1) / 2;
  EXPECT_EQ(live.taps(), file.taps);
  EXPECT_NEAR(live.delay(), 30.0, 1e-9);  // (n - 1) / 2 steps = L / 2
  std::vector<GravityRow> rows;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const auto row = live.push(s.t[i], s.accel[i], s.sigma[i], s.ok[i] != 0);
    // Row i - (n-1)/2 comes out when row i goes in: the delay, exactly.
    ASSERT_EQ(row.has_value(), i >= half) << i;
    if (row) {
      EXPECT_EQ(row->index, i - half);
      rows.push_back(*row);
    }
  }
  for (const GravityRow& row : live.finish()) rows.push_back(row);
  ASSERT_EQ(rows.size(), s.t.size());
  const auto same = [](double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; };
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].index, i);
    EXPECT_EQ(rows[i].status, file.status[i]) << i;
    EXPECT_TRUE(same(rows[i].anomaly, file.anomaly[i]))
        << i << ": " << rows[i].anomaly << " " << file.anomaly[i];
    EXPECT_TRUE(same(rows[i].gravity, file.gravity[i])) << i;
    EXPECT_TRUE(same(rows[i].anomaly_std, file.anomaly_std[i])) << i;
    EXPECT_TRUE(same(rows[i].lat, file.lat[i]) && same(rows[i].eotvos, file.eotvos[i])) << i;
    EXPECT_DOUBLE_EQ(rows[i].time, file.time[i]);
  }
  // Causal: what was written by the time row J went in does not depend on the rows after J.
  const std::size_t cut = 20000;
  GravityFollower a(s.nav, o, dt), b(s.nav, o, dt);
  std::size_t written = 0;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const double other = i > cut ? s.accel[i] + 1000.0 * kMgal : s.accel[i];
    const auto ra = a.push(s.t[i], s.accel[i], s.sigma[i], true);
    const auto rb = b.push(s.t[i], other, s.sigma[i], true);
    if (i == cut + 2) {
      // The change reaches the output only now (the Blackman window's end taps are 0: row cut + 1 enters
      // with weight 0, row cut + 2 with the next tap).
      EXPECT_NE(ra->anomaly, rb->anomaly);
      break;
    }
    if (ra && i <= cut) {
      ++written;
      EXPECT_TRUE(same(ra->anomaly, rb->anomaly) && same(ra->anomaly_std, rb->anomaly_std)) << i;
    }
  }
  EXPECT_EQ(written, cut + 1 - half);
  EXPECT_THROW((void)a.push(0.0, 0.0, 0.0, true), std::invalid_argument);  // t does not increase
}

}  // namespace
}  // namespace accelid
