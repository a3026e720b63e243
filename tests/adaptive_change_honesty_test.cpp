// The adaptive estimator's `ok` rows after a change of alpha_P and amid model error, with its defaults (the
// evaluate configuration: first guesses from the scenario, sigma told): a row is ok only where the model fits
// and alpha_p_std is honest.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/simulate/scenario.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

struct OkRows {
  long rows = 0, ok = 0, beyond3 = 0, flagged = 0;
  double z2 = 0.0;
};

// The rows after the first two periods (evaluate's span). Rows from a second before a step's centre until
// its detection are left out: a real-time estimate cannot know of a step its samples do not yet show at the
// alarm rate (docs/tracking.md).
OkRows run(const Scenario& s, std::uint64_t seed, bool skip_undetected) {
  const SimulatedRecord r = simulate(s, seed);
  AdaptiveEkf::Options o;
  o.noise_std = s.sigma;
  AdaptiveEkf ekf(s.assumed_parameters(), o);
  const double span_begin = 2.0 * 2.0 * std::numbers::pi / s.true_parameters().damped_rate();
  OkRows out;
  double detected = -1e300;
  long changes = 0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    const Estimate e = ekf.step(r.alpha[i]);
    if (ekf.changes_detected() != changes) {
      changes = ekf.changes_detected();
      detected = r.t[i];
    }
    if (r.t[i] < span_begin || !std::isfinite(e.alpha_p)) continue;
    ++out.rows;
    if (e.status == Status::kModelMismatch) ++out.flagged;
    if (e.status != Status::kOk) continue;
    if (skip_undetected) {
      double centre = -1e300;
      for (int k = 0; k < static_cast<int>(s.step_count); ++k) {
        const double c = s.step_time + k * s.step_interval;
        if (c - 1.0 <= r.t[i]) centre = c;
      }
      if (r.t[i] >= centre - 1.0 && detected < centre - 1.0) continue;
    }
    const double z = (e.alpha_p - r.alpha_p_true[i]) / e.alpha_p_std;
    ++out.ok;
    out.z2 += z * z;
    out.beyond3 += std::abs(z) > 3.0 ? 1 : 0;
  }
  return out;
}

OkRows total(const Scenario& s, std::uint64_t first_seed, int records, bool skip_undetected) {
  OkRows sum;
  for (int k = 0; k < records; ++k) {
    const OkRows r = run(s, first_seed + static_cast<std::uint64_t>(k), skip_undetected);
    sum.rows += r.rows;
    sum.ok += r.ok;
    sum.beyond3 += r.beyond3;
    sum.flagged += r.flagged;
    sum.z2 += r.z2;
  }
  return sum;
}

// Honest ok rows: z ~ N(0, 1), mean z^2 = 1. The rows of a record are correlated over about a memory (N =
// 1257 samples), so n ok rows hold about n / N independent ones: mean z^2 within 1 +- 3 sqrt(2 N / n). The
// share beyond 3 std is bounded at 10 %, not at the Gaussian 0.27 %: a residual level error after the
// detection, which the phase plane takes back from R, is not yet in the std (docs/tracking.md, "Not done yet").
TEST(AdaptiveChangeHonesty, OkRowsAfterADetectedStepAreNearlyHonest) {
  const std::uint64_t seed = test::test_seed(7101);
  const int records = 6;
  std::printf("steps records, seeds %llu..%llu\n", static_cast<unsigned long long>(seed),
              static_cast<unsigned long long>(seed + records - 1));
  const Scenario s = steps_scenario();
  const OkRows r = total(s, seed, records, true);
  const double memory = 2.0 * 2.0 * std::numbers::pi / s.assumed_parameters().damped_rate() / s.dt;
  const double independent = static_cast<double>(r.ok) / memory;
  const double mean_z2 = r.z2 / static_cast<double>(r.ok);
  const double share = static_cast<double>(r.beyond3) / static_cast<double>(r.ok);
  std::printf("%ld ok rows of %ld (%.1f independent): mean z^2 %.3g, %.3g %% beyond 3 std\n", r.ok, r.rows,
              independent, mean_z2, 100.0 * share);
  ASSERT_GT(r.ok, r.rows / 20);  // the rows after a change become ok again
  EXPECT_LE(std::abs(mean_z2 - 1.0), 3.0 * std::sqrt(2.0 / independent));
  EXPECT_LE(share, 0.10);
}

// On hard records (a resonant harmonic, AR(1) noise, drift, wrong guesses) the model does not fit: rows are
// not ok, or, where they are, honest (at most 1 % beyond 3 std).
TEST(AdaptiveChangeHonesty, NoOverConfidentOkRowsAmidModelError) {
  const std::uint64_t seed = test::test_seed(1);
  const int records = 3;
  std::printf("hard records, seeds %llu..%llu\n", static_cast<unsigned long long>(seed),
              static_cast<unsigned long long>(seed + records - 1));
  const OkRows r = total(hard_scenario(), seed, records, false);
  std::printf("%ld ok rows of %ld, %ld beyond 3 std\n", r.ok, r.rows, r.beyond3);
  EXPECT_LE(r.beyond3, r.ok / 100);
}

// White records the model explains: the extra conditions of ok flag about the alarm rate. The share's spread
// (consistency_monitor.hpp): flagged rows come in runs of up to a memory here, Var(share) <= a (2 N - 1) / n
// per condition; the bound is the documented 1e-3.
TEST(AdaptiveChangeHonesty, WhiteRecordsKeepTheirOkRows) {
  const std::uint64_t seed = test::test_seed(7301);
  const int records = 6;
  std::printf("default records, seeds %llu..%llu\n", static_cast<unsigned long long>(seed),
              static_cast<unsigned long long>(seed + records - 1));
  const OkRows r = total(default_scenario(), seed, records, false);
  const double flagged = static_cast<double>(r.flagged) / static_cast<double>(r.rows);
  std::printf("%ld rows, %.3g flagged model_mismatch; ok rows mean z^2 %.3g\n", r.rows, flagged,
              r.z2 / static_cast<double>(r.ok));
  EXPECT_LE(flagged, 1e-3);
}

}  // namespace
}  // namespace accelid
