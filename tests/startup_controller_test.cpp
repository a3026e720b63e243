// Tests of the adaptive filter's start-up controller (startup_controller.hpp): a clean window starts from a
// fit near the truth; a leading stretch a hand holds is dropped by the start-up check (a whole number of
// eighths of the window or its older half, the rest kept); a window of noise without a swing drops its older half; the
// re-acquisition's run counts mismatch and outlier rows, ignores gaps and is cleared by an ok row, and a
// refit that explains the recent data better than the filter restarts on the run's samples. Seeds fixed.
#include "accelid/estimate/adaptive/startup_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"

namespace accelid::adaptive {
namespace {

constexpr unsigned kSeed = 20260711;

StartupController::Config config_for(std::size_t window) {
  return {.window = window, .reacquire_samples = 100, .startup_check = 3.0, .max_substep_phase = 0.02};
}

std::size_t two_periods(const OscillatorParameters& p) {
  return static_cast<std::size_t>(std::lround(2.0 * 2.0 * std::numbers::pi / (p.damped_rate() * p.dt)));
}

TEST(StartupController, CleanWindowStartsFromAFitNearTheTruth) {
  const Scenario s = test::wrong_guesses(default_scenario());
  const SimulatedRecord record = simulate(s, kSeed);
  const OscillatorParameters guess = s.assumed_parameters();
  StartupController controller(guess, config_for(two_periods(guess)));
  std::size_t k = 0;
  while (!controller.collect(record.alpha[k])) ++k;
  EXPECT_EQ(k + 1, controller.window_samples());
  ASSERT_EQ(controller.check_window(), StartupController::Outcome::kStart);
  ASSERT_TRUE(controller.fit().ok());
  // The fit's own std (2 periods, A = 1800", sigma = 1": ~1e-5 relative in w0); 5 of them.
  const double w0_std = std::sqrt(controller.fit().covariance(kOmega0, kOmega0));
  std::printf("seed %u: fitted w0 %.7f +- %.1e (truth %.7f)\n", kSeed, controller.fit().x0(kOmega0), w0_std,
              s.omega0);
  EXPECT_NEAR(controller.fit().x0(kOmega0), s.omega0, 5.0 * w0_std);
  EXPECT_EQ(controller.skipped(), 0);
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
  while (!controller.collect(alpha[k])) ++k;
  ASSERT_EQ(controller.check_window(), StartupController::Outcome::kDropped);
  const std::size_t segment = window / 8;
  std::printf("skipped %ld of the 400 held samples (segments of %zu)\n", controller.skipped(), segment);
  // Whole eighths (an unexplained lead), or the older half (a fit that could not identify the swing).
  const auto skipped = static_cast<std::size_t>(controller.skipped());
  EXPECT_TRUE(skipped % segment == 0 || skipped == window / 2) << skipped;
  EXPECT_GE(controller.skipped(), 400 - static_cast<long>(segment));
  EXPECT_LE(controller.skipped(), static_cast<long>(window / 2));
  EXPECT_EQ(controller.buffered(), window - static_cast<std::size_t>(controller.skipped()));
  // The kept samples are the window's tail, in order.
  EXPECT_EQ(controller.window()[0], alpha[static_cast<std::size_t>(controller.skipped())]);
  // Filling up again gives a start.
  while (!controller.collect(alpha[++k])) {}
  EXPECT_EQ(controller.check_window(), StartupController::Outcome::kStart);
}

TEST(StartupController, NoiseWithoutASwingDropsTheOlderHalf) {
  const OscillatorParameters guess = test::wrong_guesses(default_scenario()).assumed_parameters();
  const std::size_t window = two_periods(guess);
  StartupController controller(guess, config_for(window));
  std::mt19937_64 rng(kSeed);
  std::normal_distribution<double> noise(100.0, 1.0);
  std::size_t k = 0;
  while (!controller.collect(noise(rng))) ++k;
  EXPECT_EQ(controller.check_window(), StartupController::Outcome::kDropped);
  EXPECT_EQ(controller.skipped(), static_cast<long>(window / 2));
  EXPECT_EQ(controller.buffered(), window - window / 2);
}

TEST(StartupController, ReacquisitionRunAndRestart) {
  const Scenario s = test::wrong_guesses(default_scenario());
  const SimulatedRecord record = simulate(s, kSeed);
  const OscillatorParameters guess = s.assumed_parameters();
  const std::size_t window = two_periods(guess);
  StartupController controller(guess, config_for(window));
  for (std::size_t k = 0; k < window; ++k) controller.remember(record.alpha[k]);
  // The run: 99 mismatch rows and gaps between them are not due; an ok row clears it.
  const double big = 100.0 * test::kArcsecRad;
  for (int k = 0; k < 99; ++k) {
    EXPECT_FALSE(controller.observe(Status::kModelMismatch, big));
    EXPECT_FALSE(controller.observe(Status::kGap, kNaN));
  }
  EXPECT_FALSE(controller.observe(Status::kOk, 0.0));
  for (int k = 0; k < 99; ++k)
    EXPECT_FALSE(controller.observe(k % 2 ? Status::kOutlier : Status::kModelMismatch, big));
  ASSERT_TRUE(controller.observe(Status::kModelMismatch, big));
  // The recent window is the model's (a fit with ~1" residuals, the filter's innovations were 100"): restart
  // on the run's 100 samples.
  ASSERT_TRUE(controller.reacquire());
  EXPECT_EQ(controller.reacquisitions(), 1);
  EXPECT_EQ(controller.buffered(), 100u);
  EXPECT_EQ(controller.window()[0], record.alpha[window - 100]);
  // Innovations no larger than the fit's residuals: not a new start.
  for (int k = 0; k < 100; ++k) controller.observe(Status::kModelMismatch, 0.5 * test::kArcsecRad);
  EXPECT_FALSE(controller.reacquire());
  EXPECT_EQ(controller.reacquisitions(), 1);
}

}  // namespace
}  // namespace accelid::adaptive
