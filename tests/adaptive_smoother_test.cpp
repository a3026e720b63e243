// Tests of the fixed-interval smoother of the adaptive EKF (adaptive_smoother.hpp): it reproduces the batch
// nonlinear least-squares fit of the whole record when the parameters are constant, and it is never worse
// than the filter on the same record.
#include "accelid/estimate/adaptive/adaptive_smoother.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_fit.hpp"
#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

constexpr double kArcsec = test::kArcsecRad;
using test::wrong_guesses;

double rmse(const std::vector<Estimate>& estimates, const SimulatedRecord& record, std::size_t from) {
  double sum = 0.0;
  long count = 0;
  for (std::size_t i = from; i < estimates.size(); ++i) {
    if (!std::isfinite(estimates[i].alpha_p)) continue;
    sum += std::pow(estimates[i].alpha_p - record.alpha_p_true[i], 2);
    ++count;
  }
  return std::sqrt(sum / static_cast<double>(count));
}

// With constant parameters and no random walks, the smoothed state at every sample is the posterior of the
// whole record, i.e. the batch nonlinear least-squares fit (adaptive_fit.hpp) propagated to that sample; the
// two differ only by the start-up prior, which counts the first window 1 + 1/startup_inflation = 1.01 times
// (a shift of ~1 % of the start-up std, 0.01 x 0.03" ~ 3e-4"), and by the EKF's first-order linearisation
// about its own (converged, 1e-5 relative) estimates. Asserted: R, w0 and xi within 0.1 of the batch std,
// the oscillation a(t) = alpha_S within 0.1 of alpha_P's std at every sample, and R the same at every sample
// (a constant's smoothed value does not depend on time) to 1e-6 of its std.
TEST(AdaptiveSmoother, MatchesTheBatchFitWithConstantParameters) {
  const std::uint64_t seed = test::test_seed(901);
  ACCELID_SEED_TRACE(seed);
  Scenario s = wrong_guesses(default_scenario());
  s.duration = 300.0;
  const SimulatedRecord record = simulate(s, seed);
  AdaptiveSmoother::Options options;
  options.memory_whole = true;  // constant alpha_P: the batch fit's model
  options.omega0_walk = options.xi_walk = options.drift_walk = 0.0;
  const AdaptiveSmoother smoother(s.assumed_parameters(), options);
  const std::vector<Estimate> smoothed = smoother.smooth(record.alpha);
  ASSERT_EQ(smoothed.size(), record.size());

  AdaptiveFitter fitter(s.assumed_parameters());
  const AdaptiveFit fit = fitter.fit(record.alpha);
  ASSERT_EQ(fit.status, Status::kOk);
  const double std_r = std::sqrt(fit.covariance(adaptive::kOffset, adaptive::kOffset)) / kArcsec;
  const double std_w = std::sqrt(fit.covariance(adaptive::kOmega0, adaptive::kOmega0));
  const double std_xi = std::sqrt(fit.covariance(adaptive::kXi, adaptive::kXi));
  const Estimate& first = smoothed.front();
  std::printf(
      "smoothed - batch, in batch stds: R %.4f, w0 %.4f, xi %.4f; smoothed std / batch std of R %.4f\n",
      (first.alpha_p - fit.x0(adaptive::kOffset) / kArcsec) / std_r,
      (first.omega0 - fit.x0(adaptive::kOmega0)) / std_w, (first.xi - fit.x0(adaptive::kXi)) / std_xi,
      first.alpha_p_std / std_r);
  EXPECT_NEAR(first.alpha_p, fit.x0(adaptive::kOffset) / kArcsec, 0.1 * std_r);
  EXPECT_NEAR(first.omega0, fit.x0(adaptive::kOmega0), 0.1 * std_w);
  EXPECT_NEAR(first.xi, fit.x0(adaptive::kXi), 0.1 * std_xi);
  EXPECT_NEAR(first.alpha_p_std, std_r, 0.1 * std_r);

  // The batch trajectory, sample by sample, against the smoothed one.
  const adaptive::OscillatorPropagator propagator(Equilibrium::kStable, s.dt, 1);
  adaptive::State x = fit.x0;
  double worst = 0.0;
  for (std::size_t i = 0; i < record.size(); ++i) {
    if (i > 0) x = propagator.propagate(x);
    worst = std::max(worst, std::abs(smoothed[i].alpha_s - x(adaptive::kAngle) / kArcsec) / std_r);
    ASSERT_NEAR(smoothed[i].alpha_p, smoothed.back().alpha_p, 1e-6 * std_r) << "sample " << i;
  }
  std::printf("largest |smoothed - batch| of the oscillation: %.4f std(R)\n", worst);
  EXPECT_LT(worst, 0.1);
}

// Never worse than the filter: on hard-scenario records (docs/theory.md 5.4: drifting w0, alpha_P anomaly, harmonic,
// coloured noise, outliers) with random walks on everything, the smoothed alpha_P's RMSE is at most the
// real-time filter's, on the samples the filter has estimates for, and at every sample the smoothed std is
// at most the filtered one (P_k|N <= P_k|k is a theorem of the RTS recursion; 1e-9 relative slack for
// round-off).
TEST(AdaptiveSmoother, NeverWorseThanTheFilter) {
  const std::uint64_t seed = test::test_seed(902);
  ACCELID_SEED_TRACE(seed);
  Scenario s = hard_scenario();
  // The non-stationary options of tests/adaptive_scenarios_test.cpp.
  AdaptiveSmoother::Options options;
  options.memory_whole = true;  // these walks in place of the finite memory: P_k|N <= P_k|k of the same model
  options.alpha_p_walk = 0.4;  // "/sqrt(s): the anomaly of 10" in ~60 s
  options.omega0_walk = 5e-4;  // per period
  options.xi_walk = 1e-3;
  options.amplitude_walk = 5.0;  // " per period: absorbs the harmonic and the forcing near w0
  const AdaptiveSmoother smoother(s.assumed_parameters(), options);
  for (std::uint64_t run = 0; run < 2; ++run) {
    const SimulatedRecord record = simulate(s, seed + run);
    const AdaptiveSmootherResult result = smoother.run(record.alpha);
    AdaptiveEkf ekf(s.assumed_parameters(), options);
    std::vector<Estimate> realtime;
    for (const double value : record.alpha) realtime.push_back(ekf.step(value));
    const std::size_t from = ekf.startup_samples();
    const double filtered = rmse(realtime, record, from);
    const double forward = rmse(result.filtered, record, from);
    const double smoothed = rmse(result.smoothed, record, from);
    std::printf("run %llu: RMSE(alpha_P) real-time filter %.3f\", forward pass %.3f\", smoother %.3f\"\n",
                static_cast<unsigned long long>(run), filtered, forward, smoothed);
    EXPECT_LE(smoothed, filtered);
    EXPECT_LE(smoothed, forward);
    for (std::size_t i = 0; i < record.size(); ++i) {
      ASSERT_LE(result.smoothed[i].alpha_p_std, result.filtered[i].alpha_p_std * (1.0 + 1e-9))
          << "sample " << i;
      ASSERT_LE(result.smoothed[i].omega0_std, result.filtered[i].omega0_std * (1.0 + 1e-9))
          << "sample " << i;
    }
  }
}

TEST(AdaptiveSmoother, KeepsTheFiltersStatusesAndHandlesEmptyRecords) {
  const AdaptiveSmoother smoother(OscillatorParameters{});
  EXPECT_TRUE(smoother.smooth({}).empty());
  Scenario s = wrong_guesses(default_scenario());
  s.duration = 200.0;
  SimulatedRecord record = simulate(s, 3);
  record.alpha[1500] = kNaN;
  record.alpha[1600] += 100.0;
  const AdaptiveSmootherResult result = AdaptiveSmoother(s.assumed_parameters()).run(record.alpha);
  EXPECT_EQ(result.smoothed[1500].status, Status::kGap);
  EXPECT_EQ(result.smoothed[1600].status, Status::kOutlier);
  EXPECT_EQ(result.filtered[1600].status, Status::kOutlier);
  EXPECT_TRUE(std::isfinite(result.smoothed[1500].alpha_p));
  EXPECT_EQ(result.smoothed[1700].status, Status::kOk);
}

// Records too short for the start-up fit to start (fewer than 7 finite samples): no estimate at all, rather than
// one from a prior built on the spread of a handful of samples (one sample gave alpha_p_std = 2e-7 with status
// ok before this test).
TEST(AdaptiveSmoother, RecordsTooShortToFitAreWarmupEverywhere) {
  const AdaptiveSmoother smoother(OscillatorParameters{});
  const std::vector<std::vector<double>> records = {{100.0},
                                                    {100.0, 101.0, 102.0, 101.0, 100.0, 99.0},
                                                    {100.0, kNaN, 101.0, kNaN, 102.0, 101.0, kNaN, 100.0}};
  for (const std::vector<double>& record : records) {
    SCOPED_TRACE(record.size());
    const AdaptiveSmootherResult result = smoother.run(record);
    ASSERT_EQ(result.smoothed.size(), record.size());
    ASSERT_EQ(result.filtered.size(), record.size());
    for (std::size_t k = 0; k < record.size(); ++k) {
      EXPECT_EQ(result.smoothed[k].status, Status::kWarmup);
      EXPECT_EQ(result.filtered[k].status, Status::kWarmup);
      EXPECT_TRUE(std::isnan(result.smoothed[k].alpha_p));
      EXPECT_TRUE(std::isnan(result.smoothed[k].alpha_p_std));
    }
  }
  // Shorter than the start-up window but long enough to fit (one period of the default scenario): estimates.
  Scenario s = default_scenario();
  s.duration = 2.0 * std::numbers::pi / s.omega0;
  const SimulatedRecord record = simulate(s, 5);
  ASSERT_LT(record.alpha.size(), AdaptiveEkf(s.assumed_parameters()).startup_samples());
  const AdaptiveSmootherResult result = AdaptiveSmoother(s.assumed_parameters()).run(record.alpha);
  ASSERT_EQ(result.smoothed.size(), record.alpha.size());
  for (std::size_t k = 0; k < record.alpha.size(); ++k) {
    EXPECT_NE(result.smoothed[k].status, Status::kWarmup);
    EXPECT_TRUE(std::isfinite(result.smoothed[k].alpha_p));
  }
}

}  // namespace
}  // namespace accelid
