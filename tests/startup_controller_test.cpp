// Tests of the adaptive filter's start-up controller (startup_controller.hpp): a clean window starts from a
// fit near the truth, and with a small budget the same fit, bit for bit, some samples later (kept for the
// replay); a leading stretch a hand holds is dropped by the start-up check (a whole number of eighths of the
// window or its older half, the rest kept); a window of noise without a swing drops its older half; the
// re-acquisition's run counts mismatch and outlier rows, ignores gaps and is cleared by an ok row, and a
// refit that explains the recent data better than the filter restarts on the run's samples. Seeds fixed.
#include "accelid/estimate/adaptive/startup_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"

namespace accelid::adaptive {
namespace {

constexpr unsigned kSeed = 20260711;
constexpr long kUnlimited = std::numeric_limits<long>::max();

StartupController::Config config_for(std::size_t window, long budget = kUnlimited) {
  return {.window = window,
          .reacquire_samples = 100,
          .startup_check = 3.0,
          .max_substep_phase = 0.02,
          .fit = {},
          .budget = budget};
}

std::size_t two_periods(const OscillatorParameters& p) {
  return static_cast<std::size_t>(std::lround(2.0 * 2.0 * std::numbers::pi / (p.damped_rate() * p.dt)));
}

// Pushes samples from `alpha[k]` on until advance() reports something other than kBusy; k is left at the
// sample after the one that reported.
StartupController::Outcome run_until(StartupController& c, const std::vector<double>& alpha, std::size_t& k,
                                     long budget = kUnlimited) {
  while (k < alpha.size()) {
    c.push(alpha[k++], kNaN);
    long left = budget;
    const StartupController::Outcome outcome = c.advance(left);
    if (outcome != StartupController::Outcome::kBusy) return outcome;
  }
  return StartupController::Outcome::kBusy;
}

TEST(StartupController, CleanWindowStartsFromAFitNearTheTruthAndABudgetOnlyDelaysIt) {
  const Scenario s = test::wrong_guesses(default_scenario());
  const SimulatedRecord record = simulate(s, kSeed);
  const OscillatorParameters guess = s.assumed_parameters();
  const std::size_t window = two_periods(guess);
  StartupController controller(guess, config_for(window));
  std::size_t k = 0;
  ASSERT_EQ(run_until(controller, record.alpha, k), StartupController::Outcome::kStart);
  EXPECT_EQ(k, window);
  EXPECT_EQ(controller.samples().size(), window);
  ASSERT_TRUE(controller.fit().ok());
  // The fit's own std (2 periods, A = 1800", sigma = 1": ~1e-5 relative in w0); 5 of them.
  const double w0_std = std::sqrt(controller.fit().covariance(kOmega0, kOmega0));
  std::printf("seed %u: fitted w0 %.7f +- %.1e (truth %.7f)\n", kSeed, controller.fit().x0(kOmega0), w0_std,
              s.omega0);
  EXPECT_NEAR(controller.fit().x0(kOmega0), s.omega0, 5.0 * w0_std);
  EXPECT_EQ(controller.skipped(), 0);

  // 64 units per sample: the same fit later; every sample since the window's first is kept, and no call did
  // more than budget + one indivisible piece.
  constexpr long kBudget = 64;
  StartupController slow(guess, config_for(window, kBudget));
  std::size_t j = 0;
  long most = 0;
  StartupController::Outcome outcome = StartupController::Outcome::kBusy;
  while (outcome == StartupController::Outcome::kBusy && j < record.alpha.size()) {
    slow.push(record.alpha[j++], kNaN);
    long left = kBudget;
    outcome = slow.advance(left);
    most = std::max(most, kBudget - left);
  }
  ASSERT_EQ(outcome, StartupController::Outcome::kStart);
  std::printf(
      "budget %ld: started after %zu samples (%zu deferred, %zu kept for them), most work in a call %ld\n",
      kBudget, j, j - window, slow.pending_capacity(), most);
  EXPECT_GT(j, window);
  EXPECT_EQ(slow.samples().size(), j);
  EXPECT_LE(j - window, slow.pending_capacity());
  EXPECT_LE(most, kBudget + AdaptiveFitter::max_chunk(window) - 1);
  EXPECT_EQ(slow.fit().x0, controller.fit().x0);
  EXPECT_EQ(slow.fit().covariance, controller.fit().covariance);
  EXPECT_EQ(slow.fit().iterations, controller.fit().iterations);
}

TEST(StartupController, HeldLeadIsDroppedAndTheRestKept) {
  // The element held 40 s above the equilibrium (a hand), then the free swing.
  Scenario s = test::wrong_guesses(default_scenario());
  s.phase = std::numbers::pi / 2.0;
  const SimulatedRecord record = simulate(s, kSeed);
  const OscillatorParameters guess = s.assumed_parameters();
  std::mt19937_64 rng(kSeed);
  std::normal_distribution<double> noise(0.0, s.sigma);
  std::vector<double> alpha;
  for (int k = 0; k < 400; ++k) alpha.push_back(s.alpha_p + 0.5 * s.amplitude_deg * 3600.0 + noise(rng));
  alpha.insert(alpha.end(), record.alpha.begin(), record.alpha.end());
  const std::size_t window = two_periods(guess);
  StartupController controller(guess, config_for(window));
  std::size_t k = 0;
  ASSERT_EQ(run_until(controller, alpha, k), StartupController::Outcome::kDropped);
  const std::size_t segment = window / 8;
  std::printf("skipped %ld of the 400 held samples (segments of %zu)\n", controller.skipped(), segment);
  // Whole eighths (an unexplained lead), or the older half (a fit that could not identify the swing).
  const auto skipped = static_cast<std::size_t>(controller.skipped());
  EXPECT_TRUE(skipped % segment == 0 || skipped == window / 2) << skipped;
  EXPECT_GE(controller.skipped(), 400 - static_cast<long>(segment));
  EXPECT_LE(controller.skipped(), static_cast<long>(window / 2));
  EXPECT_EQ(controller.samples().size(), window - skipped);
  // The kept samples are the window's tail, in order.
  EXPECT_EQ(controller.samples()[0], alpha[skipped]);
  // Filling up again gives a start.
  EXPECT_EQ(run_until(controller, alpha, k), StartupController::Outcome::kStart);
}

TEST(StartupController, NoiseWithoutASwingDropsTheOlderHalf) {
  const OscillatorParameters guess = test::wrong_guesses(default_scenario()).assumed_parameters();
  const std::size_t window = two_periods(guess);
  StartupController controller(guess, config_for(window));
  std::mt19937_64 rng(kSeed);
  std::normal_distribution<double> noise(100.0, 1.0);
  std::vector<double> alpha(window);
  for (double& v : alpha) v = noise(rng);
  std::size_t k = 0;
  EXPECT_EQ(run_until(controller, alpha, k), StartupController::Outcome::kDropped);
  EXPECT_EQ(controller.skipped(), static_cast<long>(window / 2));
  EXPECT_EQ(controller.samples().size(), window - window / 2);
}

TEST(StartupController, ReacquisitionRunAndRestart) {
  const Scenario s = test::wrong_guesses(default_scenario());
  const SimulatedRecord record = simulate(s, kSeed);
  const OscillatorParameters guess = s.assumed_parameters();
  const std::size_t window = two_periods(guess);
  StartupController controller(guess, config_for(window));
  std::size_t k = 0;
  ASSERT_EQ(run_until(controller, record.alpha, k), StartupController::Outcome::kStart);
  controller.started();
  ASSERT_EQ(controller.phase(), StartupController::Phase::kRun);
  // The run: 99 mismatch rows and gaps between them are not due; an ok row clears it.
  const double big = 100.0 * test::kArcsecRad;
  for (int j = 0; j < 99; ++j) {
    controller.observe(Status::kModelMismatch, big);
    controller.observe(Status::kGap, kNaN);
  }
  controller.observe(Status::kOk, 0.0);
  for (int j = 0; j < 99; ++j) controller.observe(j % 2 ? Status::kOutlier : Status::kModelMismatch, big);
  EXPECT_EQ(controller.phase(), StartupController::Phase::kRun);
  controller.observe(Status::kModelMismatch, big);
  ASSERT_EQ(controller.phase(), StartupController::Phase::kRefit);
  // The recent window is the model's (a fit with ~1" residuals, the filter's innovations were 100"): restart
  // on the run's 100 samples.
  long budget = kUnlimited;
  ASSERT_EQ(controller.advance(budget), StartupController::Outcome::kRestart);
  EXPECT_EQ(controller.reacquisitions(), 1);
  EXPECT_EQ(controller.samples().size(), 100u);
  EXPECT_EQ(controller.samples()[0], record.alpha[window - 100]);
  // Innovations no larger than the fit's residuals: not a new start.
  ASSERT_EQ(run_until(controller, record.alpha, k), StartupController::Outcome::kStart);
  controller.started();
  for (int j = 0; j < 100; ++j) controller.observe(Status::kModelMismatch, 0.5 * test::kArcsecRad);
  ASSERT_EQ(controller.phase(), StartupController::Phase::kRefit);
  budget = kUnlimited;
  EXPECT_EQ(controller.advance(budget), StartupController::Outcome::kBusy);
  EXPECT_EQ(controller.phase(), StartupController::Phase::kRun);
  EXPECT_EQ(controller.reacquisitions(), 1);
}

}  // namespace
}  // namespace accelid::adaptive
