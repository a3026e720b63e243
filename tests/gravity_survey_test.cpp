// The simulated survey line (evaluate/survey.hpp): the estimator's share of the anomaly error after the filter,
// the reference against a second formulation, and the navigation and truth through `accelid gravity`.
#include <gtest/gtest.h>

#include <cmath>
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
  // the LSQ window from the filter, each row reduced at its t_ref (no navigation lag given).
  const Scenario s = short_survey();
  SurveyEvaluationOptions o;
  o.runs = test::monte_carlo_runs(4, 2);
  o.base_seed = 11;
  o.resolution = 1440.0;
  const double speed = survey_line_median_speed(s);
  MethodOptions mo;
  mo.window_periods = survey_window_periods(filter_for_resolution(o.resolution, speed).length_s,
                                            s.assumed_parameters().period());
  EXPECT_EQ(mo.window_periods, 1.0);
  const MethodFactory factory(s, {Method::kLsq}, mo);
  const SurveyEvaluation r = evaluate_survey(factory, o);
  const SurveyMethodResult& m = r.methods.front();
  // The delay found from t_ref is the window's centroid, (K - 1) dt / 2 for the LSQ's near-uniform l_P.
  EXPECT_NEAR(m.estimator_delay, 0.5 * static_cast<double>(factory.window() - 1) * s.dt,
              0.05 * 0.5 * factory.window() * s.dt);
  EXPECT_NEAR(r.half_wavelength, o.resolution, 0.01 * o.resolution);
  // The per-run ratio scatters; the pooled ratio's uncertainty is about its std over sqrt(runs).
  const double se = m.ratio_std / std::sqrt(static_cast<double>(o.runs));
  std::cout << "seeds " << o.base_seed << ".." << o.base_seed + o.runs - 1 << ": rmse " << m.rmse
            << " mGal, reference " << m.reference_rmse << " mGal, ratio " << m.ratio << " +- " << se
            << ", half-wavelength " << r.half_wavelength << " m\n";
  ASSERT_GT(m.rows, 1000u);
  // Within 20 % of the filter's own error, both ways.
  EXPECT_LE(std::abs(m.ratio - 1.0), 0.2 + 3.0 * se);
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
