// The window fit's bounded step (window_fit.hpp, "Bounded step"): over records that trigger the acquisition
// when the window fills and failed acquisitions and their retries (a lead without a swing; a re-acquisition
// after a numerical failure runs the same job), stepped sample by sample,
//  * no step does more work (window rows of the deferred job and of the step itself, the estimator's work
//    counter) than the documented bound, while the unbudgeted estimator does the acquisition in one step of
//    many times that;
//  * the rows of the budgeted estimator equal those of the unbudgeted one (sweep_budget 0) bit for bit wherever
//    both are estimates, with the same statuses, and the extra warmup rows per acquisition stay below the
//    documented deferral.
// Seeds fixed and printed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/estimate/window_fit/window_fit.hpp"
#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"

namespace accelid {
namespace {

constexpr unsigned kSeed = 20260712;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Comparison {
  long both = 0, differ = 0, status_differ = 0, extra_warmup = 0, max_work = 0, unbounded_work = 0;
  long acquisitions = 0, drops = 0, bound = 0;
};

Comparison compare(const Scenario& s, const std::vector<double>& alpha, WindowFit::Options options) {
  WindowFit bounded(s.assumed_parameters(), options);
  options.sweep_budget = 0;
  WindowFit unbounded(s.assumed_parameters(), options);
  Comparison c;
  c.bound = bounded.step_work_bound();
  for (const double value : alpha) {
    const Estimate b = bounded.step(value);
    const Estimate u = unbounded.step(value);
    EXPECT_LE(bounded.step_work(), bounded.step_work_bound());
    const bool b_warm = b.status == Status::kWarmup, u_warm = u.status == Status::kWarmup;
    if (b_warm && !u_warm) ++c.extra_warmup;
    if (b_warm || u_warm) continue;
    ++c.both;
    if (b.status != u.status) ++c.status_differ;
    if (!same_bits(b.alpha_p, u.alpha_p) || !same_bits(b.alpha_p_std, u.alpha_p_std) ||
        !same_bits(b.omega0, u.omega0) || !same_bits(b.xi_std, u.xi_std) || !same_bits(b.nis, u.nis))
      ++c.differ;
  }
  c.max_work = bounded.max_step_work();
  c.unbounded_work = unbounded.max_step_work();
  c.acquisitions = unbounded.acquisitions();
  EXPECT_EQ(bounded.acquisitions(), unbounded.acquisitions());
  c.drops = bounded.drops();
  std::printf(
      "window %d: bound %ld units, max step %ld, without a budget %ld; %ld rows estimated by both, %ld "
      "differ "
      "in value, %ld in status; %ld extra warmup rows over %ld acquisitions; %ld backlogs dropped\n",
      bounded.window(), c.bound, c.max_work, c.unbounded_work, c.both, c.differ, c.status_differ,
      c.extra_warmup, c.acquisitions, c.drops);
  return c;
}

void expect_rows_equal(const Comparison& c, long samples) {
  EXPECT_EQ(c.drops, 0);
  EXPECT_GT(c.both, samples / 2);
  EXPECT_EQ(c.differ, 0);
  EXPECT_EQ(c.status_differ, 0);
}

TEST(WindowFitBoundedStep, DefaultBudgetBoundsEveryStepAndKeepsTheRows) {
  Scenario s;
  const std::vector<double> alpha = test::every_job_record(s, kSeed);
  std::printf("seed %u, %zu samples\n", kSeed, alpha.size());
  const WindowFit::Options options{};
  ASSERT_EQ(options.sweep_budget, 4);
  const Comparison c = compare(s, alpha, options);
  const long window = c.bound / options.sweep_budget - 1;
  EXPECT_EQ(c.bound, 4 * (window + 1));
  EXPECT_LE(c.max_work, c.bound);
  // The deferral saves what the counter sees: the acquisition is tens of sweeps.
  EXPECT_GT(c.unbounded_work, 10 * c.bound);
  expect_rows_equal(c, static_cast<long>(alpha.size()));
  // A typical acquisition (about 30 sweeps of Gauss-Newton and trial passes and the search) at 4 sweeps per
  // step, then the replay at one sweep net per step (3 per sample): well within two windows per acquisition.
  EXPECT_LE(c.extra_warmup, c.acquisitions * 2 * window);
}

// 200 s of the sensor alone (the element at rest) before the swing: windows without a swing are acquisitions
// that fail (kRankDeficient) and are retried every eighth of a window; the budgeted copy replays them too.
TEST(WindowFitBoundedStep, FailedAcquisitionsAndRetriesKeepTheRows) {
  Scenario s;
  const std::vector<double> swing = test::every_job_record(s, kSeed);
  std::mt19937_64 rng(kSeed + 1);
  std::normal_distribution<double> noise(0.0, s.sigma);
  std::vector<double> alpha;
  for (int k = 0; k < 2000; ++k) alpha.push_back(s.alpha_p + noise(rng));
  alpha.insert(alpha.end(), swing.begin(), swing.end());
  std::printf("seed %u, %zu samples\n", kSeed + 1, alpha.size());
  const Comparison c = compare(s, alpha, WindowFit::Options{});
  EXPECT_LE(c.max_work, c.bound);
  EXPECT_GE(c.acquisitions, 3);
  expect_rows_equal(c, static_cast<long>(swing.size()));
}

// A short window (2 periods at 1 Hz: 114 samples) with two Gauss-Newton steps per sample and the smallest
// budget in use with them (2 iterations + 2 sweeps), over a jump of the oscillation (the element released
// again from 3 times the amplitude at a 40 % higher rate) that the tracking has to follow.
TEST(WindowFitBoundedStep, ShortWindowAndTheSmallestBudgetKeepTheRows) {
  Scenario s = test::wrong_guesses(default_scenario());
  s.dt = 1.0;
  s.duration = 6000.0;
  std::vector<double> alpha = simulate(s, kSeed + 2).alpha;
  Scenario other = s;
  other.omega0 = 1.4 * s.omega0;
  other.amplitude_deg = 3.0 * s.amplitude_deg;
  const std::vector<double> jump = simulate(other, kSeed + 3).alpha;
  for (std::size_t k = alpha.size() / 2; k < alpha.size(); ++k) alpha[k] = jump[k];
  WindowFit::Options options;
  options.iterations = 2;
  options.sweep_budget = 4;  // raised to 2 iterations + 2 = 6
  std::printf("seeds %u, %u, %zu samples\n", kSeed + 2, kSeed + 3, alpha.size());
  const Comparison c = compare(s, alpha, options);
  EXPECT_LE(c.max_work, c.bound);
  EXPECT_EQ(c.bound, 6 * (WindowFit(s.assumed_parameters(), options).window() + 1));
  expect_rows_equal(c, static_cast<long>(alpha.size()));
}

TEST(WindowFitBoundedStep, BudgetIsAtLeastATrackingStep) {
  WindowFit::Options options;
  options.iterations = 3;
  options.sweep_budget = 4;
  const WindowFit fit(default_scenario().assumed_parameters(), options);
  EXPECT_EQ(fit.step_work_bound(), (2 * 3 + 2) * static_cast<long>(fit.window() + 1));
  options.sweep_budget = 3;
  EXPECT_THROW(WindowFit(default_scenario().assumed_parameters(), options), std::invalid_argument);
  options.sweep_budget = 0;
  EXPECT_EQ(WindowFit(default_scenario().assumed_parameters(), options).step_work_bound(),
            WindowFit::kUnlimitedWork);
}

}  // namespace
}  // namespace accelid
