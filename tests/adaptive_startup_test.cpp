// The adaptive estimator's start-up check and re-acquisition (adaptive_ekf.hpp, "Start-up check"), with the
// defaults a user gets from `accelid estimate --method adaptive` (only the first guesses are given):
//  * a release from a hand: the angle pulled away from the equilibrium over tens of seconds, then free; the
//    `ok` rows after five periods of free swing have w0 within 1 % of the truth, and the pull is warmup;
//  * a sensor that runs 200 s before the element swings: those rows are warmup, the start waits for the swing;
//  * a w0 that jumps by 8 % mid-record: the estimator re-runs its start-up on the recent window and its
//    `ok` rows from five periods after the jump have w0 within 1 % of the new truth.
// Seeds are fixed and printed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/simulate/scenario.hpp"
#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"

namespace accelid {
namespace {

struct Tally {
  long ok = 0;  // ok rows in the checked span
  long off = 0;  // of them, w0 more than 1 % off the truth
  long warmup = 0;  // warmup rows before the free swing
};

// A hand holds the element at rest at the equilibrium for `rest_s`, pulls it to the release angle along a
// smooth ramp of `pull_s`, and lets go: the simulator's free swing (released at rest, phase pi/2) follows.
std::vector<double> hand_release(const Scenario& free, double rest_s, double pull_s, unsigned seed,
                                 std::size_t& release_index) {
  const SimulatedRecord swing = simulate(free, seed);
  std::mt19937_64 rng(seed + 1000);
  std::normal_distribution<double> noise(0.0, free.sigma);
  const double amplitude = free.amplitude_deg * 3600.0;  // arcsec
  std::vector<double> alpha;
  for (double t = 0.0; t < rest_s + pull_s - 0.5 * free.dt; t += free.dt) {
    const double u = std::clamp((t - rest_s) / pull_s, 0.0, 1.0);
    const double pulled = amplitude * 0.5 * (1.0 - std::cos(std::numbers::pi * u));
    alpha.push_back(free.alpha_p + pulled + noise(rng));
  }
  release_index = alpha.size();
  alpha.insert(alpha.end(), swing.alpha.begin(), swing.alpha.end());
  return alpha;
}

TEST(AdaptiveStartup, ReleaseFromAHandOkRowsAfterFivePeriodsHaveTheTrueOmega0) {
  // The default element (w0 0.1 rad/s, a 63 s period), first guesses 10 % high in w0 and 50 % low in xi.
  Scenario free = test::wrong_guesses(default_scenario());
  free.phase = std::numbers::pi / 2.0;  // released at rest, at +A
  free.duration = 900.0;
  const double period = 2.0 * std::numbers::pi / free.omega0;
  for (const unsigned seed : {1u, 2u, 3u}) {
    for (const double pull_s : {20.0, 40.0}) {
      std::size_t release = 0;
      const std::vector<double> alpha = hand_release(free, 30.0, pull_s, seed, release);
      AdaptiveEkf ekf(free.assumed_parameters());
      const std::vector<Estimate> out = test::run(ekf, alpha);
      Tally tally;
      const std::size_t from = release + static_cast<std::size_t>(std::lround(5.0 * period / free.dt));
      for (std::size_t k = 0; k < out.size(); ++k) {
        if (k < release && out[k].status == Status::kWarmup) ++tally.warmup;
        if (k < from || out[k].status != Status::kOk) continue;
        ++tally.ok;
        if (std::abs(out[k].omega0 / free.omega0 - 1.0) > 0.01) ++tally.off;
      }
      std::printf(
          "seed %u, pull %.0f s: %ld of %zu rows before the release warmup; %ld ok rows after five periods, "
          "%ld of them > 1 %% off in w0; %ld samples skipped by the start-up check, %ld re-acquisitions; "
          "final w0 %.5f (truth %.5f)\n",
          seed, pull_s, tally.warmup, release, tally.ok, tally.off, ekf.startup_skipped(),
          ekf.reacquisitions(), out.back().omega0, free.omega0);
      EXPECT_EQ(tally.off, 0) << "seed " << seed << ", pull " << pull_s;
      // Most of the record after five periods is trusted (the target must not be met by saying nothing).
      EXPECT_GT(tally.ok, static_cast<long>(0.8 * static_cast<double>(out.size() - from)))
          << "seed " << seed << ", pull " << pull_s;
    }
  }
}

TEST(AdaptiveStartup, SensorThatRunsBeforeTheElementSwingsWaitsForTheSwing) {
  // 200 s of the sensor alone (the element at rest at alpha_P, white noise), then the default swing.
  const Scenario s = test::wrong_guesses(default_scenario());
  const double period = 2.0 * std::numbers::pi / s.omega0;
  for (const unsigned seed : {1u, 2u}) {
    std::size_t release = 0;
    const std::vector<double> swing = simulate(s, seed).alpha;
    std::mt19937_64 rng(seed + 2000);
    std::normal_distribution<double> noise(0.0, s.sigma);
    std::vector<double> alpha;
    for (int k = 0; k < 2000; ++k) alpha.push_back(s.alpha_p + noise(rng));
    release = alpha.size();
    alpha.insert(alpha.end(), swing.begin(), swing.end());
    AdaptiveEkf ekf(s.assumed_parameters());
    const std::vector<Estimate> out = test::run(ekf, alpha);
    long before = 0, ok = 0, off = 0;
    for (std::size_t k = 0; k < release; ++k) before += out[k].status == Status::kWarmup ? 1 : 0;
    const std::size_t from = release + static_cast<std::size_t>(std::lround(5.0 * period / s.dt));
    for (std::size_t k = from; k < out.size(); ++k) {
      if (out[k].status != Status::kOk) continue;
      ++ok;
      if (std::abs(out[k].omega0 / s.omega0 - 1.0) > 0.01) ++off;
    }
    std::printf(
        "seed %u: %ld of %zu rows before the swing warmup; %ld ok rows after five periods, %ld > 1 %% off\n",
        seed, before, release, ok, off);
    EXPECT_EQ(before, static_cast<long>(release)) << "seed " << seed;
    EXPECT_EQ(off, 0) << "seed " << seed;
    EXPECT_GT(ok, static_cast<long>(0.8 * static_cast<double>(out.size() - from))) << "seed " << seed;
  }
}

TEST(AdaptiveStartup, Omega0JumpIsReacquired) {
  // w0 jumps by +8 % at 400 s of a 1000 s default record (first guesses 10 % high, 50 % low).
  Scenario s = test::wrong_guesses(default_scenario());
  s.duration = 1000.0;
  s.omega0_step = 0.08;
  s.omega0_step_time = 400.0;
  const double period = 2.0 * std::numbers::pi / s.omega0;
  for (const unsigned seed : {1u, 2u, 3u}) {
    const SimulatedRecord record = simulate(s, seed);
    AdaptiveEkf ekf(s.assumed_parameters());
    const std::vector<Estimate> out = test::run(ekf, record.alpha);
    const std::size_t jump = static_cast<std::size_t>(std::lround(s.omega0_step_time / s.dt));
    const std::size_t from = jump + static_cast<std::size_t>(std::lround(5.0 * period / s.dt));
    Tally tally;
    for (std::size_t k = from; k < out.size(); ++k) {
      if (out[k].status != Status::kOk) continue;
      ++tally.ok;
      if (std::abs(out[k].omega0 / record.omega0_true[k] - 1.0) > 0.01) ++tally.off;
    }
    std::printf(
        "seed %u: %ld re-acquisitions; %ld ok rows from five periods after the jump, %ld of them > 1 %% off; "
        "final w0 %.5f (truth %.5f)\n",
        seed, ekf.reacquisitions(), tally.ok, tally.off, out.back().omega0, record.omega0_true.back());
    EXPECT_GE(ekf.reacquisitions(), 1) << "seed " << seed;
    EXPECT_EQ(tally.off, 0) << "seed " << seed;
    EXPECT_LE(std::abs(out.back().omega0 / record.omega0_true.back() - 1.0), 0.01) << "seed " << seed;
  }
}

}  // namespace
}  // namespace accelid
