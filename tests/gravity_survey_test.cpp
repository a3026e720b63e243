// The simulated survey line (evaluate/survey.hpp): the estimator's share of the anomaly error after the filter,
// the reference against a second formulation, and the navigation and truth through `accelid gravity`.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "accelid/evaluate/survey.hpp"
#include "accelid/gravity/normal_gravity.hpp"
#include "accelid/io/csv_reader.hpp"
#include "cli_test_util.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

using test::run_accelid;

/// A half-hour line.
Scenario short_survey() {
  Scenario s = survey_scenario();
  s.duration = 1800.0;
  return s;
}

TEST(GravitySurvey, TheEstimatorAddsAtMostTwentyPercentToTheFiltersOwnError) {
  // As `accelid evaluate --scenario survey` configures it: the filter from the default resolution (1440 m),
  // the LSQ window, kalman's q_r and adaptive's memory from the filter, each row reduced at its t_ref or at
  // the centroid of the method's measured response (no navigation lag given).
  const Scenario s = short_survey();
  SurveyEvaluationOptions o;
  o.runs = test::monte_carlo_runs(4, 2);
  o.base_seed = 11;
  o.resolution = 1440.0;
  const double speed = survey_line_median_speed(s);
  MethodOptions mo;
  apply_survey_choices(mo, s, filter_for_resolution(o.resolution, speed).length_s);
  EXPECT_EQ(mo.window_periods, 1.0);
  const MethodFactory factory(s, {Method::kLsq, Method::kKalman, Method::kAdaptive}, mo);
  const SurveyEvaluation r = evaluate_survey(factory, o);
  EXPECT_NEAR(r.half_wavelength, o.resolution, 0.01 * o.resolution);
  // The LSQ's delay found from t_ref is the window's centroid, (K - 1) dt / 2 for its near-uniform l_P.
  EXPECT_NEAR(r.methods[0].estimator_delay, 0.5 * static_cast<double>(factory.window() - 1) * s.dt,
              0.05 * 0.5 * factory.window() * s.dt);
  // The Kalman filter's is its exponential smoother's centroid, (1 - K) / K samples.
  const double lambda = mo.kalman_q_r / (factory.sigma() * factory.sigma());
  const double gain = 0.5 * (std::sqrt(lambda * lambda + 4.0 * lambda) - lambda);
  EXPECT_NEAR(r.methods[1].estimator_delay, (1.0 - gain) / gain * s.dt, 0.05 * (1.0 - gain) / gain * s.dt);
  for (const SurveyMethodResult& m : r.methods) {
    // The per-run ratio scatters; the pooled ratio's uncertainty is about its std over sqrt(runs).
    const double se = m.ratio_std / std::sqrt(static_cast<double>(o.runs));
    std::cout << to_string(m.method) << ", seeds " << o.base_seed << ".." << o.base_seed + o.runs - 1
              << ": rmse " << m.rmse << " mGal, reference " << m.reference_rmse << " mGal, ratio " << m.ratio
              << " +- " << se << ", delay " << m.estimator_delay << " s, rows " << m.rows
              << ", half-wavelength " << r.half_wavelength << " m\n";
    // Most rows compared: a method whose flags or memory took the bumps out would be measured off them.
    EXPECT_GT(m.rows, s.sample_count() * static_cast<std::size_t>(o.runs) / 2) << to_string(m.method);
    // Within 20 % of the filter's own error, both ways.
    EXPECT_LE(std::abs(m.ratio - 1.0), 0.2 + 3.0 * se) << to_string(m.method);
  }
}

/// The response from alpha_P to the output of `method` configured for the survey at 1440 m, on the survey's
/// element (its angles: the acceleration model only sets alpha_P's level), a step of sigma / 10 at
/// `step_time` (s; NaN: the scenario's).
EstimatorResponse survey_response(Method method, int runs, MethodOptions* chosen = nullptr,
                                  double step_time = std::numeric_limits<double>::quiet_NaN()) {
  Scenario element = survey_scenario();
  element.accel_model = "none";
  if (!std::isnan(step_time)) element.step_time = step_time;
  MethodOptions mo;
  apply_survey_choices(mo, element,
                       filter_for_resolution(1440.0, survey_line_median_speed(survey_scenario())).length_s);
  if (chosen != nullptr) *chosen = mo;
  const MethodFactory factory(element, {method}, mo);
  ResponseOptions ro;
  ro.runs = runs;
  ro.step = 0.1 * factory.sigma();
  return measure_response(
      element, [&factory, method] { return factory.make(method); }, ro);
}

TEST(GravitySurvey, KalmanQrFromTheResolutionHasTheBoxcarsSpreadAndTheDerivedStepDelay) {
  // The Kalman filter is linear: the paired response is exact with one run.
  MethodOptions mo;
  const EstimatorResponse r = survey_response(Method::kKalman, 1, &mo);
  const Scenario s = survey_scenario();
  const double boxcar = mo.window_periods * s.assumed_parameters().period();
  const double sigma = arcsec_to_units(s.sigma, s.units);
  EXPECT_DOUBLE_EQ(mo.kalman_q_r, survey_kalman_q_r(boxcar, sigma, s.dt));
  EXPECT_NEAR(mo.kalman_q_r, 12.0 * sigma * sigma / ((boxcar / s.dt) * (boxcar / s.dt)), 1e-15);
  const double delay = kalman_step_delay(mo.kalman_q_r, sigma, s.dt);
  std::cout << "q_r " << mo.kalman_q_r << ": step delay " << r.step_delay << " s (derived " << delay
            << " s), spread " << response_spread(r) << " s (boxcar " << boxcar / std::sqrt(12.0)
            << " s), centroid " << response_centroid(r) << " s\n";
  EXPECT_LE(std::abs(r.step_delay - delay), 0.05 * delay);
  EXPECT_LE(std::abs(response_spread(r) - boxcar / std::sqrt(12.0)), 0.05 * boxcar / std::sqrt(12.0));
  EXPECT_NEAR(r.final_value, 1.0, 1e-3);
  // The derivation's step delay: ln 2 / -ln(1 - K) samples, K^2 / (1 - K) = q_r / sigma^2.
  EXPECT_NEAR(kalman_step_delay(1e-4, 1.0, 0.1), std::log(2.0) / -std::log1p(-0.00995012) * 0.1, 1e-3);
  EXPECT_THROW((void)survey_kalman_q_r(0.0, 1.0, 0.1), std::invalid_argument);
}

TEST(GravitySurvey, AdaptiveMemoryFromTheResolutionHasTheBoxcarsSpread) {
  // The adaptive estimator is not linear: its paired response scatters over the runs, and its spread per
  // second of memory (kAdaptiveSpreadPerMemory) is a measured one, 0.75-0.80 over memories of 15-35 s: 10 %.
  MethodOptions mo;
  const EstimatorResponse r = survey_response(Method::kAdaptive, test::monte_carlo_runs(4, 2), &mo);
  const Scenario s = survey_scenario();
  const double boxcar = mo.window_periods * s.assumed_parameters().period();
  EXPECT_NEAR(mo.adaptive.memory_periods * s.assumed_parameters().period(), survey_adaptive_memory_s(boxcar),
              1e-9);
  std::cout << "memory " << survey_adaptive_memory_s(boxcar) << " s: spread " << response_spread(r)
            << " s (boxcar " << boxcar / std::sqrt(12.0) << " s), centroid " << response_centroid(r)
            << " s, step delay " << r.step_delay << " s\n";
  EXPECT_LE(std::abs(response_spread(r) - boxcar / std::sqrt(12.0)), 0.1 * boxcar / std::sqrt(12.0));
  EXPECT_NEAR(r.final_value, 1.0, 0.05);
  // In the record's middle, where the evaluation measures its delay, the swing has decayed below the noise and
  // w0, xi are held: the response is faster, between the finite memory's own spread (N / 2) and the boxcar's.
  const EstimatorResponse mid =
      survey_response(Method::kAdaptive, test::monte_carlo_runs(4, 2), nullptr, 0.5 * s.duration);
  const double memory = survey_adaptive_memory_s(boxcar);
  std::cout << "at " << 0.5 * s.duration << " s: spread " << response_spread(mid) << " s, centroid "
            << response_centroid(mid) << " s\n";
  const double low = 0.5 * memory, high = boxcar / std::sqrt(12.0);
  EXPECT_LE(std::abs(response_spread(mid) - 0.5 * (low + high)), 0.5 * (high - low));
  EXPECT_LT(response_centroid(mid), response_centroid(r));
}

TEST(GravitySurvey, TheReferenceIsTheFilterAppliedToTheTrueAnomaly) {
  const Scenario s = short_survey();
  const SurveySimulation sim = simulate_survey(s, 5);
  GravityOptions g;
  const std::vector<char> ok(sim.record.size(), 1);
  const GravityResult ref = reduce_gravity(sim.record.t, sim.specific_force, {}, ok, sim.nav, g);
  const FilteredSeries direct = filter_zero_phase(filter_taps(g.filter, s.dt), sim.anomaly_true);
  double worst = 0.0, scale = 0.0;
  std::size_t rows = 0;
  for (std::size_t i = 0; i < sim.record.size(); ++i) {
    if (ref.status[i] != GravityStatus::kOk) continue;
    worst = std::max(worst, std::abs(ref.anomaly[i] / kMgal - direct.value[i]));
    scale = std::max(scale, std::abs(direct.value[i] - sim.anomaly_true[i]));
    ++rows;
  }
  ASSERT_GT(rows, 1000u);
  ASSERT_GT(scale, 0.01);  // the filter's own error is there to be measured
  // The swell's h'' from the differentiator and the Eötvös from differentiated positions leave < 1e-3 mGal.
  EXPECT_LE(worst, 1e-3) << "filter's own error up to " << scale << " mGal";
}

std::vector<std::vector<double>> columns_of(const std::string& text, const std::vector<std::string>& names) {
  std::istringstream in(text);
  CsvReader reader(in, "csv");
  std::vector<int> idx;
  for (const auto& n : names) idx.push_back(reader.require_column(n));
  reader.select(idx);
  std::vector<std::vector<double>> out(names.size());
  while (reader.read_row()) {
    for (std::size_t c = 0; c < names.size(); ++c) out[c].push_back(reader.value(c));
  }
  return out;
}

TEST(GravitySurvey, WindowFromTheFilterLength) {
  // The largest whole number of periods <= L / 8, at least 1.
  EXPECT_EQ(survey_window_periods(480.0, 62.9), 1.0);
  EXPECT_EQ(survey_window_periods(1100.0, 62.9), 2.0);
  EXPECT_EQ(survey_window_periods(60.0, 62.9), 1.0);
  EXPECT_THROW((void)survey_window_periods(480.0, 0.0), std::invalid_argument);
}

TEST(GravitySurvey, NavigationAndTruthRoundTripThroughAccelidGravity) {
  const auto dir = test::temp_dir() / "gravity_survey";
  std::filesystem::create_directories(dir);
  const std::string rec = (dir / "rec.csv").string(), nav = (dir / "nav.csv").string(),
                    est = (dir / "est.csv").string();
  auto r =
      run_accelid("simulate --scenario survey --set duration=1200 --seed 3 -o " + rec + " --nav-out " + nav);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto n = columns_of(test::read_file(nav), {"t", "anomaly_true", "specific_force_true"});
  const auto e = columns_of(test::read_file(rec), {"t", "accel_true"});
  ASSERT_EQ(n[0].size(), e[0].size());
  for (std::size_t i = 0; i < n[0].size(); ++i) {
    ASSERT_EQ(n[0][i], e[0][i]);
    ASSERT_LE(std::abs(n[2][i] - e[1][i]), 1e-9 * std::abs(e[1][i])) << "row " << i;
  }
  // The true specific force as an estimate, reduced with the defaults: the filtered true anomaly comes back.
  std::ostringstream text;
  text.precision(17);
  text << "t,accel,status\n";
  for (std::size_t i = 0; i < n[0].size(); ++i) text << n[0][i] << "," << n[2][i] << ",ok\n";
  test::write_file(est, text.str());
  r = run_accelid("gravity --nav " + nav + " " + est + " --accel-units mGal");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto g = columns_of(r.out, {"t", "anomaly"});
  const FilteredSeries direct = filter_zero_phase(filter_taps(SurveyFilter{}, 0.1), n[1]);
  std::size_t compared = 0;
  for (std::size_t i = 0; i < g[0].size(); ++i) {
    if (!std::isfinite(g[1][i]) || !direct.complete[i]) continue;
    EXPECT_LE(std::abs(g[1][i] - direct.value[i]), 1e-3) << "t " << g[0][i];
    ++compared;
  }
  EXPECT_GT(compared, n[0].size() / 2);
}

}  // namespace
}  // namespace accelid
