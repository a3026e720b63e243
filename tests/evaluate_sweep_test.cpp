#include "accelid/evaluate/sweep.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

std::string sweep_error(const std::string& text) {
  try {
    (void)parse_sweep(text, "--sweep");
  } catch (const std::invalid_argument& e) { return e.what(); }
  return {};
}

TEST(EvaluateSweep, ParsesKeyRangeAndSteps) {
  const SweepSpec s = parse_sweep("omega0_error=-0.05:0.05:11");
  EXPECT_EQ(s.key, "omega0_error");
  EXPECT_EQ(s.steps, 11);
  const std::vector<double> v = s.values();
  ASSERT_EQ(v.size(), 11u);
  EXPECT_EQ(v.front(), -0.05);
  EXPECT_EQ(v.back(), 0.05);
  EXPECT_EQ(v[5], 0.0);
  EXPECT_EQ(v[2], -0.03);  // rounded to the decimal a user would type, not -0.030000000000000002
  const SweepSpec single = parse_sweep("sigma=2:2:1");
  EXPECT_EQ(single.values(), std::vector<double>{2.0});
  EXPECT_EQ(parse_sweep("window_periods=1:5:5").values(), (std::vector<double>{1, 2, 3, 4, 5}));
}

TEST(EvaluateSweep, ParseErrorsNameTheFaultyPart) {
  const auto has = [](const std::string& message, const std::string& part) {
    return message.find(part) != std::string::npos;
  };
  std::string m = sweep_error("omega0_error");
  EXPECT_TRUE(has(m, "--sweep") && has(m, "'='")) << m;
  m = sweep_error("nonsense=0:1:3");
  EXPECT_TRUE(has(m, "KEY 'nonsense'")) << m;
  m = sweep_error("units=0:1:3");
  EXPECT_TRUE(has(m, "KEY 'units'")) << m;
  m = sweep_error("sigma=0:1");
  EXPECT_TRUE(has(m, "FROM:TO:STEPS")) << m;
  m = sweep_error("sigma=a:1:3");
  EXPECT_TRUE(has(m, "FROM = 'a'")) << m;
  m = sweep_error("sigma=0:inf:3");
  EXPECT_TRUE(has(m, "TO = 'inf'")) << m;
  for (const char* steps : {"0", "2.5", "x", "100000"}) {
    m = sweep_error(std::string("sigma=0:1:") + steps);
    EXPECT_TRUE(has(m, std::string("STEPS = '") + steps + "'")) << m;
  }
  m = sweep_error("sigma=0:1:1");
  EXPECT_TRUE(has(m, "STEPS = 1")) << m;
}

TEST(EvaluateSweep, DerivedAndMethodKeysSetWhatTheySay) {
  EvaluationSetup setup;
  setup.scenario.omega0 = 0.12;
  set_evaluation_key(setup, "omega0_error", -0.02);
  EXPECT_DOUBLE_EQ(setup.scenario.assumed_omega0, 0.12 * 0.98);
  set_evaluation_key(setup, "xi_error", "-0.5");
  EXPECT_DOUBLE_EQ(setup.scenario.assumed_xi, setup.scenario.xi * 0.5);
  set_evaluation_key(setup, "window_periods", 3.0);
  EXPECT_EQ(setup.methods.window_periods, 3.0);
  apply_assignment(setup, "adaline_records = 7");
  EXPECT_EQ(setup.methods.adaline_records, 7u);
  apply_assignment(setup, "sigma=0.5");
  EXPECT_EQ(setup.scenario.sigma, 0.5);
  apply_assignment(setup, "units=deg");
  EXPECT_EQ(setup.scenario.units, AngleUnit::kDeg);
  const auto error = [&](const std::string& assignment) {
    try {
      apply_assignment(setup, assignment, "--set");
    } catch (const std::invalid_argument& e) { return std::string(e.what()); }
    return std::string();
  };
  EXPECT_NE(error("omega0_error").find("KEY=VALUE"), std::string::npos);
  EXPECT_NE(error("bogus=1").find("bogus"), std::string::npos);
  EXPECT_NE(error("adaline_records=2.5").find("adaline_records"), std::string::npos);
  EXPECT_NE(error("omega0_error=-1").find("omega0_error"), std::string::npos);
  EXPECT_NE(error("sigma=abc").find("sigma"), std::string::npos);
  // Every numeric scenario key is sweepable.
  for (const auto& key : Scenario::keys()) {
    if (Scenario::is_text_key(key)) continue;
    EXPECT_NO_THROW((void)parse_sweep(key + "=1:2:2")) << key;
  }
}

TEST(EvaluateSweep, MismatchSweepReproducesTheLsqFrequencyResponse) {
  // docs/theory.md 3.4 as a sweep. Noise-free, xi = 0, small amplitude (no nonlinearity): the LSQ error at each
  // sample is the oscillation leaking through the assumed-parameter filter, e(t) = A |H_P(w_true)| sin(w t + psi)
  // (lsq_analysis.hpp), so its RMS over the span is A |H_P| / sqrt(2), up to the partial period at the span's
  // ends (relative error <= 1 / (w T_span) = 1 / (0.1 x 475 s) ~ 2 %, allowed 5 %). Second formulation:
  // lsq_frequency_response of the assumed coefficients at the true frequency.
  Scenario s;
  s.dt = 0.5;
  s.xi = 0.0;
  s.assumed_xi = 0.0;
  s.sigma = 0.0;
  s.amplitude_deg = 0.05;  // A = 180"; -A^2/16 = 5e-8: no measurable pendulum frequency shift
  const EvaluationSetup base{s, MethodOptions{}};
  MonteCarloOptions o;
  o.runs = 1;
  const SweepResult sweep = run_sweep(base, {Method::kLsq}, parse_sweep("omega0_error=-0.04:0.04:3"), o);
  ASSERT_EQ(sweep.points.size(), 3u);
  const double amplitude = 180.0;
  for (const auto& point : sweep.points) {
    const double rmse = point.result.methods.front().alpha_p.rmse();
    if (point.value == 0.0) {
      EXPECT_LT(rmse, 1e-3) << "no mismatch, no noise: nothing but rounding";
      continue;
    }
    Scenario assumed = s;
    assumed.assumed_omega0 = s.omega0 * (1.0 + point.value);
    const OscillatorParameters p = assumed.assumed_parameters();
    const LsqCoefficients c = lsq_coefficients(p, point.result.window);
    const double leak = std::abs(lsq_frequency_response(c, p.dt, s.omega0));
    const double expected = amplitude * leak / std::sqrt(2.0);
    std::printf(
        "omega0_error %+.2f: LSQ RMSE %.3f\", A |H_P| / sqrt 2 = %.3f\" (|eps| A / sqrt 2 = %.3f\")\n",
        point.value, rmse, expected, std::abs(point.value) * amplitude / std::sqrt(2.0));
    EXPECT_NEAR(rmse / expected, 1.0, 0.05) << point.value;
  }
  // The sweep's settings are those of the point.
  EXPECT_DOUBLE_EQ(sweep.points.front().result.scenario.assumed_omega0, s.omega0 * 0.96);
  EXPECT_EQ(sweep_axis_label("omega0_error"), "assumed w0 error (%)");
  EXPECT_EQ(sweep_axis_scale("omega0_error"), 100.0);
}

TEST(EvaluateSweep, InvalidValuesNameTheKeyAndValue) {
  const EvaluationSetup base{Scenario{}, MethodOptions{}};
  MonteCarloOptions o;
  o.runs = 1;
  try {
    (void)run_sweep(base, {Method::kLsq}, parse_sweep("dt=0:1:2"), o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dt = 0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace accelid
