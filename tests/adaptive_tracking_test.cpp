// Tests of the self-calibrating estimator's finite alpha_P memory (adaptive_ekf.hpp, "Finite memory"), all
// with the defaults a user gets from `accelid estimate --method adaptive` (plus --sigma): efficiency against
// the Cramer-Rao bound of the memory's window with w0 and xi unknown, the honesty of the finite-memory
// alpha_p_std, the response to a step (with the detector: back within 3 std after one memory; without it:
// the documented delay), the detector's false alarms on clean records, the hard scenario's targets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "accelid/formats/scenario_toml.hpp"
#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/adaptive/adaptive_smoother.hpp"
#include "accelid/evaluate/crlb.hpp"
#include "accelid/evaluate/methods.hpp"
#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/evaluate/report.hpp"
#include "accelid/simulate/scenario.hpp"
#include <string>
#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

using test::chi_square_quantile;
using test::kZ;

using test::run;

AdaptiveEkf::Options with_sigma(double sigma) {
  AdaptiveEkf::Options o;
  o.noise_std = sigma;
  return o;
}

// Default scenario, first guesses only, no step: the error at the last sample of each run (4.8 memories
// after the start: the start-up's prior has decayed by e^-9). Errors within a run are correlated over many
// memories (w0's error, which has the long memory, times the amplitude), so one point per run: M runs give
// sum (e / std)^2 ~ chi^2_M and sum (e / CRLB)^2 / M ~ (RMSE/CRLB)^2 chi^2_M / M. Asserted at 99.9 %: the
// normalised-error variance within [chi^2_M(0.0005), chi^2_M(0.9995)] / M, and RMSE / CRLB(window of the
// memory, w0 and xi unknown) <= 1.1 sqrt(chi^2_M(0.9995) / M) (the target 1.1 with the sampling error of M
// runs). Measured: variance 0.93-1.06 and RMSE / CRLB 0.71-0.86 over four sets of 40 seeds.
TEST(AdaptiveTracking, EfficientAgainstTheMemorysWindowAndHonestStd) {
  const std::uint64_t seed = test::test_seed(1700);
  ACCELID_SEED_TRACE(seed);
  const Scenario s = default_scenario();
  const CramerRaoBounds crlb = cramer_rao_bounds(s, 2.0);
  const int runs = 32;
  double normalised = 0.0, efficiency = 0.0;
  for (int r = 0; r < runs; ++r) {
    const SimulatedRecord record = simulate(s, seed + static_cast<std::uint64_t>(r));
    AdaptiveEkf ekf(s.assumed_parameters(), with_sigma(s.sigma));
    const std::vector<Estimate> out = run(ekf, record.alpha);
    ASSERT_EQ(out.back().status, Status::kOk);
    const double error = out.back().alpha_p - record.alpha_p_true.back();
    normalised += std::pow(error / out.back().alpha_p_std, 2);
    efficiency += std::pow(error / crlb.unknown, 2);
  }
  const double m = runs;
  const double variance = normalised / m, ratio = std::sqrt(efficiency / m);
  std::printf("%d runs: normalised-error variance %.3f, RMSE / CRLB(2 periods, w0 xi unknown %.4f\") %.3f\n",
              runs, variance, crlb.unknown, ratio);
  EXPECT_GT(variance, chi_square_quantile(m, -kZ) / m);
  EXPECT_LT(variance, chi_square_quantile(m, kZ) / m);
  EXPECT_LT(ratio, 1.1 * std::sqrt(chi_square_quantile(m, kZ) / m));
}

struct StepRun {
  std::vector<double> response;  // (alpha_p - before) / step, from the step on, mean over the runs
  double error_after_memory = 0.0;  // largest |error| / std one memory after the step over the runs
  long detections = 0;
  double memory = 0.0;  // samples
};

StepRun step_response(double step, bool detector, std::uint64_t seed, int runs) {
  Scenario s = default_scenario();
  s.alpha_p_step = step;
  s.step_width = 1e-3;  // a step within one sample
  StepRun result;
  for (int r = 0; r < runs; ++r) {
    const SimulatedRecord record = simulate(s, seed + static_cast<std::uint64_t>(r));
    AdaptiveEkf::Options o = with_sigma(s.sigma);
    if (!detector) o.change_threshold = std::numeric_limits<double>::infinity();
    AdaptiveEkf ekf(s.assumed_parameters(), o);
    const std::vector<Estimate> out = run(ekf, record.alpha);
    const auto begin = static_cast<std::size_t>(std::lround(s.step_time / s.dt)) + 1;
    result.memory = ekf.memory_samples();
    result.response.resize(out.size() - begin, 0.0);
    for (std::size_t i = begin; i < out.size(); ++i)
      result.response[i - begin] += (out[i].alpha_p - s.alpha_p) / step / runs;
    const std::size_t after = begin + static_cast<std::size_t>(std::lround(result.memory));
    result.error_after_memory =
        std::max(result.error_after_memory,
                 std::abs(out[after].alpha_p - record.alpha_p_true[after]) / out[after].alpha_p_std);
    result.detections += ekf.changes_detected();
  }
  return result;
}

// First sample (in samples after the step) at which the mean response reaches `level`.
double crossing(const std::vector<double>& response, double level) {
  for (std::size_t i = 0; i < response.size(); ++i)
    if (response[i] >= level) return static_cast<double>(i);
  return std::numeric_limits<double>::infinity();
}

// A 10" step (10 sigma per sample) with the default detector: signalled once per run, followed within a few
// samples, and one memory later the error is within 3 of its own std in every run.
TEST(AdaptiveTracking, DetectedStepIsFollowedAndSettledAfterOneMemory) {
  const std::uint64_t seed = test::test_seed(1710);
  ACCELID_SEED_TRACE(seed);
  const int runs = 4;
  const StepRun r = step_response(10.0, true, seed, runs);
  const double t90 = crossing(r.response, 0.9);
  std::printf(
      "10\" step, detector on: %ld detections in %d runs, 90 %% after %.0f samples, one memory (%.0f "
      "samples) later |error| <= %.2f std\n",
      r.detections, runs, t90, r.memory, r.error_after_memory);
  EXPECT_EQ(r.detections, runs);
  EXPECT_LE(t90, 20.0);  // detection after ~h / (10 - k) = 5 samples, then one update
  EXPECT_LE(r.error_after_memory, 3.0);
}

// A 0.5" step (half a sigma per sample, at the CUSUM's drift: not detected) without the detector: the
// memory's own response. The level model's steady gain K = 2 / N (adaptive_ekf.hpp) alone would give the
// 50 % delay ln 2 / K = 0.35 N and the 90 % time ln 10 / K = 1.15 N (measured 0.37 N and 1.08 N with
// amplitude_walk_sigma = 0); the model-error walk, raised by the step's own innovations, slows it to the
// documented 0.58 N and 1.62 N (docs/tracking.md). Tolerance 0.1 N (0.2 N at 90 %, where the slope is
// flatter): the mean of 4 runs has a std of ~0.015" = 3 % of the step, and the response's slope at 50 % is
// ~0.5 / N per sample, so 3 % is ~0.06 N of timing.
TEST(AdaptiveTracking, UndetectedStepHasTheDocumentedDelay) {
  const std::uint64_t seed = test::test_seed(1);
  ACCELID_SEED_TRACE(seed);
  const StepRun r = step_response(0.5, false, seed, 4);
  const double t50 = crossing(r.response, 0.5) / r.memory, t90 = crossing(r.response, 0.9) / r.memory;
  std::printf("0.5\" step, no detector: 50 %% delay %.3f N, 90 %% at %.3f N (N = %.0f samples)\n", t50, t90,
              r.memory);
  EXPECT_NEAR(t50, 0.58, 0.1);
  EXPECT_NEAR(t90, 1.62, 0.2);
}

// False alarms on clean default records: for white Gaussian innovations the CUSUM's mean run length at
// h = 50, k = 0.5 is ~1e22 samples (Siegmund's approximation), so none is expected; 20 records (120,000
// samples after the start-up) may show none.
TEST(AdaptiveTracking, NoFalseAlarmsOnCleanRecords) {
  const std::uint64_t seed = test::test_seed(1720);
  ACCELID_SEED_TRACE(seed);
  const Scenario s = default_scenario();
  long detections = 0;
  for (int r = 0; r < 20; ++r) {
    const SimulatedRecord record = simulate(s, seed + static_cast<std::uint64_t>(r));
    AdaptiveEkf ekf(s.assumed_parameters(), with_sigma(s.sigma));
    run(ekf, record.alpha);
    detections += ekf.changes_detected();
  }
  std::printf("false alarms in 20 clean records: %ld\n", detections);
  EXPECT_EQ(detections, 0);
}

// The hard scenario (w0 drifting and 2 % off, xi 50 % off, a harmonic at 0.97 w0, forcing, outliers, a +10"
// change at 300 s) exactly as `accelid evaluate --scenario hard --runs 10 --methods adaptive` runs it (the
// method factory's defaults, seeds 1-10, the evaluation span from the end of the first 2-period window):
// RMSE <= 3" over the span and <= 2" over its second half, the targets (measured 1.94" and 0.73").
TEST(AdaptiveTracking, HardScenarioAsEvaluateRunsIt) {
  const MethodFactory factory(hard_scenario(), {Method::kAdaptive}, MethodOptions{});
  MonteCarloOptions o;
  o.runs = 10;
  o.base_seed = 1;
  o.keep_curves = false;
  const MonteCarloResult r = run_monte_carlo(factory, o);
  const MethodMetrics& m = *r.find(Method::kAdaptive);
  std::printf("hard, 10 runs: RMSE %.2f\", second half %.2f\"\n", m.alpha_p.rmse(),
              m.alpha_p_second_half.rmse());
  EXPECT_LE(m.alpha_p.rmse(), 3.0);
  EXPECT_LE(m.alpha_p_second_half.rmse(), 2.0);
}

// The built-in `steps` scenario (four +5" steps, 120 s apart from 150 s) as `accelid evaluate --scenario steps
// --runs 10 --methods adaptive,lsq` runs it: the truth has the four steps, the table has the settled-error
// column, and the adaptive estimator's settled error after every step is below 5 CRLBs of the 2-period window
// and a fifth of the LSQ's (measured 0.087-0.121" = 2.8-3.9 CRLB; LSQ 1.5-2.0", its 2-period window longer than
// the 120 s between steps). Above 1 CRLB because 60 s after a detected step the memory has grown back only to
// ~0.6 N (std ~1.3 CRLB) and the level is still being refined.
TEST(AdaptiveTracking, StepsScenarioAndTheSettledErrorColumn) {
  const Scenario s = load_scenario("steps");
  const SimulatedRecord record = simulate(s, 1);
  EXPECT_NEAR(record.alpha_p_true.front(), s.alpha_p, 1e-9);
  EXPECT_NEAR(record.alpha_p_true.back(), s.alpha_p + 4.0 * s.alpha_p_step, 1e-9);
  const auto at = [&](double t) {
    return record.alpha_p_true[static_cast<std::size_t>(std::lround(t / s.dt))];
  };
  EXPECT_NEAR(at(200.0), s.alpha_p + s.alpha_p_step, 1e-9);
  EXPECT_NEAR(at(400.0), s.alpha_p + 3.0 * s.alpha_p_step, 1e-9);
  const MethodFactory factory(s, {Method::kAdaptive, Method::kLsq}, MethodOptions{});
  MonteCarloOptions o;
  o.runs = 10;
  o.keep_curves = false;
  const MonteCarloResult r = run_monte_carlo(factory, o);
  const MethodMetrics& m = *r.find(Method::kAdaptive);
  const MethodMetrics& lsq = *r.find(Method::kLsq);
  ASSERT_EQ(m.settled_after_steps.size(), 4u);
  ASSERT_EQ(lsq.settled_after_steps.size(), 4u);
  for (std::size_t j = 0; j < 4; ++j) {
    const double e = m.settled_after_steps[j];
    std::printf("settled after step %zu: %.4f\" (CRLB %.4f\", lsq %.3f\")\n", j, e, r.crlb.unknown,
                lsq.settled_after_steps[j]);
    EXPECT_LT(e, 5.0 * r.crlb.unknown);
    EXPECT_LT(e, 0.2 * lsq.settled_after_steps[j]);
  }
  EXPECT_NE(markdown_table(r).find("settled after each step"), std::string::npos);
}

// The smoother with the same memory follows the step too (two-sided: no lag), and a run repeats bit for bit.
TEST(AdaptiveTracking, SmootherFollowsTheStepAndRunsRepeat) {
  const std::uint64_t seed = test::test_seed(1730);
  ACCELID_SEED_TRACE(seed);
  Scenario s = default_scenario();
  s.alpha_p_step = 10.0;
  s.step_width = 1e-3;
  const SimulatedRecord record = simulate(s, seed);
  const AdaptiveSmoother smoother(s.assumed_parameters(), with_sigma(s.sigma));
  const std::vector<Estimate> a = smoother.smooth(record.alpha), b = smoother.smooth(record.alpha);
  const auto step = static_cast<std::size_t>(std::lround(s.step_time / s.dt));
  double worst = 0.0;
  for (std::size_t i = step + 100; i < a.size(); ++i)
    worst = std::max(worst, std::abs(a[i].alpha_p - record.alpha_p_true[i]));
  std::printf("smoother: largest |error| from 10 s after the step on %.3f\"\n", worst);
  EXPECT_LT(worst, 0.5);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::isnan(a[i].alpha_p), std::isnan(b[i].alpha_p));
    if (std::isfinite(a[i].alpha_p)) ASSERT_EQ(a[i].alpha_p, b[i].alpha_p);
  }
}

}  // namespace
}  // namespace accelid
