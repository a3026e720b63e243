// Calibration (calibrate/calibration.hpp) on simulated multi-position records: the fitted scale factor and
// bias against the truth over many seeds, the reported stds against the scatter, the goodness-of-fit flags,
// the calibration file (formats/calibration_json.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "accelid/formats/scenario_toml.hpp"
#include "accelid/calibrate/calibration.hpp"
#include "accelid/formats/calibration_json.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

constexpr double kG = 9.80665;
constexpr int kPositions = 8;
constexpr double kScale = 100.0;  // " per m/s2
constexpr double kBias = 50.0;  // "

std::string format_double(double x) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", x);
  return buffer;
}

/// An 8-position tumble in gravity, a_k = g cos(k 45 deg), 60 s each at the scenario's dt = 0.1 s; an element
/// with w0 = 1 rad/s (6.3 s period: ~9.5 periods a position) and a small swing (0.05 deg) so that the
/// linearised model of the kalman and lsq estimators is exact to far below the noise.
Scenario calibration_scenario() {
  Scenario s;
  s.omega0 = s.assumed_omega0 = 1.0;
  s.xi = s.assumed_xi = 0.05;
  s.amplitude_deg = 0.05;
  s.duration = kPositions * 60.0 - s.dt;
  s.accel_model = "linear";
  s.accel_units = "m/s2";
  s.accel_scale = kScale;
  s.accel_bias = kBias;
  std::string positions;
  for (int k = 0; k < kPositions; ++k) {
    positions += (k ? "," : "") + format_double(kG * std::cos(k * std::numbers::pi / 4.0));
  }
  set_scenario_key(s, "accel_positions", positions);
  s.position_duration = 60.0;
  return s;
}

std::vector<CalibrationSample> rows_of(const SimulatedRecord& r) {
  std::vector<CalibrationSample> rows(r.size());
  for (std::size_t i = 0; i < r.size(); ++i)
    rows[i] = {.t = r.t[i], .alpha = r.alpha[i], .known = r.accel_true[i]};
  return rows;
}

CalibrationOptions options_for(const Scenario& s, CalibrationMethod method = CalibrationMethod::kKalman) {
  CalibrationOptions o;
  o.method = method;
  o.omega0 = s.assumed_omega0;
  o.xi = s.assumed_xi;
  o.units = parse_accel_unit(s.accel_units);
  o.model = parse_accel_model(s.accel_model);
  return o;
}

struct MonteCarlo {
  int seeds = 0;
  int beyond_3_std = 0;  // K and bias errors beyond 3 of their reported std
  double sum_z2_scale = 0.0, sum_z2_bias = 0.0;
  int positions = 0;
  double sum_z2_alpha_p = 0.0;  // per-position alpha_P error / its reported std, squared
  int not_ok = 0;
};

MonteCarlo run_monte_carlo(CalibrationMethod method, int seeds, std::uint64_t first_seed) {
  const Scenario s = calibration_scenario();
  MonteCarlo mc;
  for (int i = 0; i < seeds; ++i) {
    const SimulatedRecord r = simulate(s, first_seed + static_cast<std::uint64_t>(i));
    const CalibrationResult c = calibrate(rows_of(r), options_for(s, method));
    EXPECT_EQ(c.positions.size(), static_cast<std::size_t>(kPositions));
    const double z_scale = (c.model.scale_factor - kScale) / std::sqrt(c.model.covariance(1, 1));
    const double z_bias = (c.model.bias - kBias) / std::sqrt(c.model.covariance(0, 0));
    mc.beyond_3_std += (std::abs(z_scale) > 3.0) + (std::abs(z_bias) > 3.0);
    mc.sum_z2_scale += z_scale * z_scale;
    mc.sum_z2_bias += z_bias * z_bias;
    for (const auto& p : c.positions) {
      const double truth = kBias + kScale * p.known;
      mc.sum_z2_alpha_p += std::pow((p.alpha_p - truth) / p.alpha_p_std, 2);
      ++mc.positions;
    }
    mc.not_ok += c.status != "ok";
    ++mc.seeds;
  }
  return mc;
}

/// Two-sided bounds on mean(z^2) of n standard normal z at false-alarm rate `alpha`: chi^2(n) / n quantiles.
std::pair<double, double> variance_ratio_bounds(int n, double alpha = 1e-3) {
  const double dn = n;
  return {chi_square_quantile(alpha / 2.0, dn) / dn, chi_square_quantile(1.0 - alpha / 2.0, dn) / dn};
}

void check_monte_carlo(const MonteCarlo& mc) {
  // Under a correct std each |z| > 3 has probability 0.0027; of 2 x 50 = 100 values, 3 or more beyond happen
  // with probability 0.0026 (Poisson, mean 0.27).
  EXPECT_LE(mc.beyond_3_std, 2);
  const auto [lo, hi] = variance_ratio_bounds(mc.seeds);
  const double ratio_scale = mc.sum_z2_scale / mc.seeds, ratio_bias = mc.sum_z2_bias / mc.seeds;
  std::printf("seeds %d: var ratio K %.3f, bias %.3f (bounds [%.3f, %.3f]); beyond 3 std: %d; not ok: %d\n",
              mc.seeds, ratio_scale, ratio_bias, lo, hi, mc.beyond_3_std, mc.not_ok);
  EXPECT_GE(ratio_scale, lo);
  EXPECT_LE(ratio_scale, hi);
  EXPECT_GE(ratio_bias, lo);
  EXPECT_LE(ratio_bias, hi);
  // The per-position std (the estimator's own, at the end of the position) against the scatter.
  const auto [plo, phi] = variance_ratio_bounds(mc.positions);
  const double ratio_p = mc.sum_z2_alpha_p / mc.positions;
  std::printf("positions %d: alpha_P var ratio %.3f (bounds [%.3f, %.3f])\n", mc.positions, ratio_p, plo,
              phi);
  EXPECT_GE(ratio_p, plo);
  EXPECT_LE(ratio_p, phi);
  // A correct calibration is "not ok" with probability <= 2 x false_alarm = 0.02 (flags and chi^2 test);
  // 6 or more of 50 has probability < 1e-3 (binomial; less for fewer seeds).
  EXPECT_LE(mc.not_ok, 5);
}

TEST(Calibration, KalmanMonteCarloFitsWithinTheReportedStd) {
  const std::uint64_t seed = test::test_seed(1000);
  ACCELID_SEED_TRACE(seed);
  check_monte_carlo(run_monte_carlo(CalibrationMethod::kKalman, 50, seed));
}

TEST(Calibration, LsqMonteCarloFitsWithinTheReportedStd) {
  const std::uint64_t seed = test::test_seed(2000);
  ACCELID_SEED_TRACE(seed);
  check_monte_carlo(run_monte_carlo(CalibrationMethod::kLsq, 50, seed));
}

TEST(Calibration, AdaptiveMonteCarloFitsWithinTheReportedStd) {
  const std::uint64_t seed = test::test_seed(3000);
  ACCELID_SEED_TRACE(seed);
  // 20 seeds: the adaptive EKF (start-up fit per position) costs ~10x the kalman per position.
  check_monte_carlo(run_monte_carlo(CalibrationMethod::kAdaptive, 20, seed));
}

TEST(Calibration, AMislabelledPositionIsFlagged) {
  const std::uint64_t seed = test::test_seed(7);
  ACCELID_SEED_TRACE(seed);
  const Scenario s = calibration_scenario();
  std::vector<CalibrationSample> rows = rows_of(simulate(s, seed));
  // Position 3 (rows 1200-1799) labelled 1 % of full scale (g) too high.
  for (std::size_t i = 1200; i < 1800; ++i) rows[i].known += 0.01 * kG;
  const CalibrationResult c = calibrate(rows, options_for(s));
  ASSERT_EQ(c.positions.size(), 8u);
  EXPECT_EQ(c.status, "positions_flagged");
  for (const auto& p : c.positions) EXPECT_EQ(p.flagged, p.index == 2) << "position " << p.index + 1;
  std::printf("mislabelled position: w = %.1f (threshold %.2f)\n", c.positions[2].normalised_residual,
              c.flag_threshold);
  // The fit without it is still right.
  EXPECT_LE(std::abs(c.model.scale_factor - kScale), 3.0 * std::sqrt(c.model.covariance(1, 1)));
  EXPECT_LE(std::abs(c.model.bias - kBias), 3.0 * std::sqrt(c.model.covariance(0, 0)));
  EXPECT_EQ(c.dof, 8 - 1 - 2);
}

TEST(Calibration, SecondOrderTermIsFittedAndItsAbsenceRejected) {
  const std::uint64_t seed = test::test_seed(11);
  ACCELID_SEED_TRACE(seed);
  Scenario s = calibration_scenario();
  s.accel_k2 = 0.05;  // " per (m/s2)^2: 4.8" at g, ~100 x the per-position std
  const std::vector<CalibrationSample> rows = rows_of(simulate(s, seed));
  CalibrationOptions o = options_for(s);
  const CalibrationResult first = calibrate(rows, o);
  EXPECT_NE(first.status, "ok");  // a straight line does not fit
  o.second_order = true;
  const CalibrationResult second = calibrate(rows, o);
  EXPECT_EQ(second.status, "ok");
  EXPECT_LE(std::abs(second.model.k2 - 0.05), 3.0 * std::sqrt(second.model.covariance(2, 2)));
  EXPECT_LE(std::abs(second.model.scale_factor - kScale), 3.0 * std::sqrt(second.model.covariance(1, 1)));
  // The inverse of the fitted quadratic recovers each known input within its std.
  for (const auto& p : second.positions) {
    const AccelEstimate a = second.model.convert(p.alpha_p, p.alpha_p_std);
    EXPECT_LE(std::abs(a.accel - p.known), 4.0 * a.accel_std) << "position " << p.index + 1;
  }
}

TEST(Calibration, PendulumScaleFactorIsTheRadianWithinItsStd) {
  const std::uint64_t seed = test::test_seed(5);
  ACCELID_SEED_TRACE(seed);
  Scenario s = calibration_scenario();
  s.accel_model = "pendulum";
  s.accel_units = "g";
  s.accel_scale = 1.0;
  std::string positions;
  for (int k = 0; k < kPositions; ++k)
    positions += (k ? "," : "") + format_double(0.8 * std::cos(k * std::numbers::pi / 4.0));
  set_scenario_key(s, "accel_positions", positions);
  const CalibrationResult c = calibrate(rows_of(simulate(s, seed)), options_for(s));
  EXPECT_EQ(c.status, "ok");
  EXPECT_LE(std::abs(c.model.scale_factor - 648000.0 / std::numbers::pi),
            3.0 * std::sqrt(c.model.covariance(1, 1)));
  EXPECT_LE(std::abs(c.model.bias - kBias), 3.0 * std::sqrt(c.model.covariance(0, 0)));
}

TEST(Calibration, FileRoundTripsAndBadFilesAreRefusedNamingTheField) {
  const Scenario s = calibration_scenario();
  const CalibrationOptions o = options_for(s);
  const CalibrationResult c = calibrate(rows_of(simulate(s, 3)), o);
  ASSERT_EQ(c.status, "ok");
  const std::string text = calibration_to_json(c, o, "cal.csv");
  const AccelerationModel m = parse_calibration_json(text, "cal.json");
  EXPECT_EQ(m.scale_factor, c.model.scale_factor);
  EXPECT_EQ(m.bias, c.model.bias);
  EXPECT_EQ(m.covariance, c.model.covariance);
  EXPECT_EQ(m.units, AccelUnit::kMetrePerSecond2);

  auto refused = [&](const std::string& bad, const std::string& field, const CalibrationExpectation& e = {}) {
    try {
      (void)parse_calibration_json(bad, "cal.json", e);
      ADD_FAILURE() << "accepted: " << field;
    } catch (const CalibrationFileError& error) {
      EXPECT_NE(std::string(error.what()).find(field), std::string::npos) << error.what();
      EXPECT_EQ(std::string(error.what()).rfind("cal.json", 0), 0u) << error.what();
    }
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  refused(replaced("\"version\": 1", "\"version\": 2"), "field 'version'");
  refused(replaced("accelid-acceleration-calibration", "accelid-adaline-weights"), "field 'format'");
  refused(replaced("\"status\": \"ok\"", "\"status\": \"positions_flagged\""), "field 'status'");
  refused(replaced("\"model\": \"linear\"", "\"model\": \"spring\""), "field 'model'");
  refused(replaced("\"units\": \"m/s2\"", "\"units\": \"furlong\""), "field 'units'");
  refused(replaced("\"scale_factor\": ", "\"scale_factor_\": "), "field 'scale_factor'");
  refused(replaced("\"bias_std\": ", "\"bias_std\": 1e3, \"x\": "), "field 'bias_std'");
  refused(text.substr(0, text.size() / 2), "not valid JSON");
  refused("[1, 2]", "not a calibration file");
  // Units the caller did not ask for: a distinct error (the CLI's usage error), naming the field.
  try {
    (void)parse_calibration_json(text, "cal.json", {.units = AccelUnit::kMilliGal});
    ADD_FAILURE();
  } catch (const CalibrationUnitsError& e) {
    EXPECT_NE(std::string(e.what()).find("field 'units'"), std::string::npos) << e.what();
  }
  try {
    (void)parse_calibration_json(text, "cal.json", {.signal_units = AngleUnit::kRad});
    ADD_FAILURE();
  } catch (const CalibrationUnitsError& e) {
    EXPECT_NE(std::string(e.what()).find("field 'signal_units'"), std::string::npos) << e.what();
  }
}

TEST(Calibration, BadDataNamesThePositionOrLine) {
  const Scenario s = calibration_scenario();
  const std::vector<CalibrationSample> rows = rows_of(simulate(s, 4));
  auto fails_with = [&](std::vector<CalibrationSample> bad, const std::string& text) {
    try {
      (void)calibrate(bad, options_for(s));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const CalibrationError& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  {
    auto bad = rows;
    bad[70].known = kNaN;
    fails_with(bad, "line 71: the known input");
  }
  {
    auto bad = rows;
    for (std::size_t i = 1200; i < 1210; ++i) bad[i].known = 1.0;  // a 1 s position: shorter than a period
    fails_with(bad, "position 3 (lines 1201-1210");  // splits position 3 in two
  }
  {
    std::vector<CalibrationSample> two(rows.begin(), rows.begin() + 1200);  // 2 positions for 2 parameters
    fails_with(two, "at least 3 positions");
  }
  {
    auto bad = rows;
    bad[500].t = bad[499].t;
    fails_with(bad, "line 501: time does not increase");
  }
  // A time jump inside a constant input ends a position: both halves are fitted.
  auto jumped = rows;
  for (std::size_t i = 300; i < jumped.size(); ++i) jumped[i].t += 100.0;
  EXPECT_EQ(calibrate(jumped, options_for(s)).positions.size(), 9u);
}

}  // namespace
}  // namespace accelid
