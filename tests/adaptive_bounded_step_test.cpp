// The adaptive estimator's bounded step (adaptive_ekf.hpp, "Bounded step"): over a record that triggers the
// start-up, a re-acquisition, a detected change and gate recovery, stepped sample by sample,
//  * no step does more work (propagations and fit rows, the estimator's work counter) than the documented
//    bound, while the same estimator without a budget does the start-up in one step of many times that;
//  * the rows of the budgeted estimator equal those of the unbudgeted one bit for bit wherever both are
//    estimates (the deferred start replays the same samples from the same fit), and the extra warmup rows
//    per start are fewer than the deferral bound (the rows the delayed replay costs; printed).
//  * after a lead without a swing (failed starts), the rows are within the tolerance below instead.
// Seeds fixed and printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"

namespace accelid {
namespace {

constexpr unsigned kSeed = 20260712;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(AdaptiveBoundedStep, NoStepExceedsTheDocumentedWorkBound) {
  Scenario s;
  const std::vector<double> alpha = test::every_job_record(s, kSeed);
  std::printf("seed %u, %zu samples\n", kSeed, alpha.size());
  // The default (--step-budget 64), and no budget through the option (--step-budget 0).
  AdaptiveEkf bounded(s.assumed_parameters(), AdaptiveEkf::Options{});
  AdaptiveEkf::Options unlimited;
  unlimited.step_budget = 0;
  AdaptiveEkf unbounded(s.assumed_parameters(), unlimited);
  ASSERT_EQ(AdaptiveEkf::Options{}.step_budget, AdaptiveEkf::kStepBudget);
  long changes = 0;
  for (const double value : alpha) {
    bounded.step(value);
    unbounded.step(value);
    ASSERT_LE(bounded.step_work(), bounded.step_work_bound());
  }
  changes = bounded.changes_detected();
  std::printf(
      "bound %ld units (budget %ld + window %zu + one filter step); max step %ld units; without a "
      "budget %ld units; %ld re-acquisitions, %ld changes detected\n",
      bounded.step_work_bound(), AdaptiveEkf::kStepBudget, bounded.startup_samples(), bounded.max_step_work(),
      unbounded.max_step_work(), bounded.reacquisitions(), changes);
  EXPECT_LE(bounded.max_step_work(), bounded.step_work_bound());
  EXPECT_EQ(
      bounded.step_work_bound(),
      AdaptiveEkf::kFilterWork + AdaptiveEkf::kStepBudget + static_cast<long>(bounded.startup_samples()));
  // The record exercised the deferred jobs, and the counter sees what deferral saves.
  EXPECT_GE(bounded.reacquisitions(), 1);
  EXPECT_GE(changes, 1);
  EXPECT_GT(unbounded.max_step_work(), 10 * bounded.step_work_bound());
}

TEST(AdaptiveBoundedStep, RowsEqualTheUnbudgetedEstimatorsWhereBothEstimate) {
  Scenario s;
  const std::vector<double> alpha = test::every_job_record(s, kSeed);
  AdaptiveEkf bounded(s.assumed_parameters(), AdaptiveEkf::Options{}, AdaptiveEkf::kStepBudget);
  AdaptiveEkf unbounded(s.assumed_parameters(), AdaptiveEkf::Options{}, AdaptiveEkf::kUnlimitedBudget);
  long both = 0, differ = 0, extra_warmup = 0, status_differ = 0;
  for (std::size_t k = 0; k < alpha.size(); ++k) {
    const Estimate b = bounded.step(alpha[k]);
    const Estimate u = unbounded.step(alpha[k]);
    const bool b_warm = b.status == Status::kWarmup, u_warm = u.status == Status::kWarmup;
    if (b_warm && !u_warm) ++extra_warmup;
    if (b_warm || u_warm) continue;
    ++both;
    if (!same_bits(b.alpha_p, u.alpha_p) || !same_bits(b.alpha_p_std, u.alpha_p_std) ||
        !same_bits(b.omega0, u.omega0))
      ++differ;
    if (b.status != u.status) ++status_differ;
  }
  const long starts = 1 + bounded.reacquisitions();
  std::printf(
      "%ld rows estimated by both, %ld of them differ in value, %ld in status; %ld extra warmup rows "
      "over %ld starts (the deferred work and the replay); changes detected %ld and %ld\n",
      both, differ, status_differ, extra_warmup, starts, bounded.changes_detected(),
      unbounded.changes_detected());
  EXPECT_EQ(bounded.reacquisitions(), unbounded.reacquisitions());
  EXPECT_GT(both, static_cast<long>(alpha.size() / 2));
  EXPECT_EQ(differ, 0);
  // The deferral per start: the fit's work at the budget, then the replay of the window and the deferred
  // samples at kStepBudget / kFilterWork per step; a re-acquisition's refit runs as filter rows, not warmup.
  const long per_start = 2 * static_cast<long>(bounded.startup_samples());
  EXPECT_LE(extra_warmup, starts * per_start);
}

// The same record after 200 s of the sensor alone (the element at rest, white noise): the windows without a
// swing are not a start (kRankDeficient) and, with the budget, the samples that arrived during their deferred
// fits are dropped with them, so the budgeted start may be at a later window than the unbudgeted one. Its rows
// are then those of another start of the same filter. The tolerance (docs/tracking.md, "A bounded step"): from
// five periods after the swing begins, rows `ok` in both differ by less than a quarter of their reported std in
// alpha_P and in w0, fewer than 1 % of the rows both estimate differ in status, and the budgeted estimator has
// at most two windows more warmup rows.
TEST(AdaptiveBoundedStep, RowsAfterAQuietLeadAreWithinAQuarterStdOfTheUnbudgeted) {
  Scenario s;
  const std::vector<double> swing = test::every_job_record(s, kSeed);
  std::mt19937_64 rng(kSeed + 1);
  std::normal_distribution<double> noise(0.0, s.sigma);
  std::vector<double> alpha;
  for (int k = 0; k < 2000; ++k) alpha.push_back(s.alpha_p + noise(rng));
  const std::size_t release = alpha.size();
  alpha.insert(alpha.end(), swing.begin(), swing.end());
  AdaptiveEkf bounded(s.assumed_parameters(), AdaptiveEkf::Options{}, AdaptiveEkf::kStepBudget);
  AdaptiveEkf unbounded(s.assumed_parameters(), AdaptiveEkf::Options{}, AdaptiveEkf::kUnlimitedBudget);
  const std::size_t from =
      release + static_cast<std::size_t>(std::lround(5.0 * 2.0 * std::numbers::pi / s.omega0 / s.dt));
  long both = 0, both_ok = 0, status_differ = 0, identical = 0, extra_warmup = 0;
  double worst_alpha_p = 0.0, worst_omega0 = 0.0;
  for (std::size_t k = 0; k < alpha.size(); ++k) {
    const Estimate b = bounded.step(alpha[k]);
    const Estimate u = unbounded.step(alpha[k]);
    if (b.status == Status::kWarmup && u.status != Status::kWarmup) ++extra_warmup;
    if (k < from || b.status == Status::kWarmup || u.status == Status::kWarmup) continue;
    ++both;
    if (b.status != u.status) ++status_differ;
    if (b.status != Status::kOk || u.status != Status::kOk) continue;
    ++both_ok;
    if (same_bits(b.alpha_p, u.alpha_p) && same_bits(b.omega0, u.omega0)) ++identical;
    worst_alpha_p = std::max(worst_alpha_p, std::abs(b.alpha_p - u.alpha_p) / u.alpha_p_std);
    worst_omega0 = std::max(worst_omega0, std::abs(b.omega0 - u.omega0) / u.omega0_std);
  }
  std::printf(
      "seed %u: %ld rows estimated by both from five periods after the swing, %ld of them differ in status; "
      "%ld ok in both, %ld bit for bit, largest difference %.3g std in alpha_P, %.3g std in w0; %ld extra "
      "warmup rows; skipped %ld and %ld, re-acquisitions %ld and %ld\n",
      kSeed, both, status_differ, both_ok, identical, worst_alpha_p, worst_omega0, extra_warmup,
      bounded.startup_skipped(), unbounded.startup_skipped(), bounded.reacquisitions(),
      unbounded.reacquisitions());
  // Enough rows compared: the w0 step's and the burst's rows are model_mismatch while the model-error evidence
  // is up (adaptive_ekf.hpp, "Robustness").
  EXPECT_GT(both_ok, static_cast<long>((alpha.size() - from) / 3));
  EXPECT_LE(status_differ, both / 100);
  EXPECT_LT(worst_alpha_p, 0.25);
  EXPECT_LT(worst_omega0, 0.25);
  EXPECT_LE(extra_warmup, static_cast<long>(2 * bounded.startup_samples()));
}

}  // namespace
}  // namespace accelid
