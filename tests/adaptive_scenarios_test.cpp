// Evaluation of the self-calibrating estimator on the hard non-stationary scenario (docs/theory.md 5.4): w0 drifts
// by 3 % and is assumed 2 % low, xi is assumed 0.005 instead of 0.0075, A = 5 deg, an alpha_P anomaly of
// +10" around t = 300 s, thermal drift, a 20" harmonic at 0.97 w0, resonant forcing, k2, white + coloured
// noise, outliers, quantisation. The paper's LSQ is off by 114" here (43" in the second half); the issue's
// target is an RMSE of alpha_P over the second half of <= 2". (The default scenario's target, efficiency
// against the Cramer-Rao bound, is asserted in adaptive_ekf_test.cpp.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/adaptive/adaptive_smoother.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

// Options for a non-stationary record, chosen by a scan over the walks on this scenario (reported with
// the targets). They express what the scenario is: alpha_P changes by ~10" within a minute; w0 drifts (the drift
// state follows that) and two sinusoids near w0 (the harmonic, the forced response) that the model does not
// contain must be absorbed by the oscillation's own states, through a torque walk and walks on w0 and xi.
AdaptiveEkf::Options nonstationary_options() {
  AdaptiveEkf::Options o;
  o.memory_whole =
      true;  // these walks in place of the finite memory (the defaults: adaptive_tracking_test.cpp)
  o.alpha_p_walk = 0.4;  // "/sqrt(s): 10" in 60 s is 1.3 sigma of the walk
  o.omega0_walk = 5e-4;  // relative, per period
  o.xi_walk = 1e-3;  // units of w0, per period
  o.amplitude_walk = 5.0;  // " per period: the 20" harmonic beats against the oscillation
  return o;
}

double second_half_rmse(const std::vector<Estimate>& estimates, const SimulatedRecord& record) {
  double sum = 0.0;
  long count = 0;
  for (std::size_t i = record.size() / 2; i < record.size(); ++i) {
    sum += std::pow(estimates[i].alpha_p - record.alpha_p_true[i], 2);
    ++count;
  }
  return std::sqrt(sum / static_cast<double>(count));
}

// Filter: RMS over M seeded records of the per-record second-half RMSE. Measured over 12 seeds in a
// Release build: mean 1.94", range 1.76-2.12", per-record std 0.13": the 2" target is met on average, not
// by every record. Asserted: the M-record RMS <= 2" + 3 x 0.13" / sqrt(M) (the target, allowing three
// standard errors of the M-record mean), and every record <= 2.12" + 3 x 0.13" = 2.5".
// Smoother: every record <= 2" (measured 0.81-1.27").
TEST(AdaptiveScenarios, HardScenarioSecondHalf) {
  const std::uint64_t seed = test::test_seed(1000);
  ACCELID_SEED_TRACE(seed);
  const Scenario s = hard_scenario();
  const AdaptiveEkf::Options options = nonstationary_options();
  const int runs = 6;
  double sum_squares = 0.0;
  for (int run = 0; run < runs; ++run) {
    const SimulatedRecord record = simulate(s, seed + static_cast<std::uint64_t>(run));
    AdaptiveEkf ekf(s.assumed_parameters(), options);
    std::vector<Estimate> estimates;
    for (const double value : record.alpha) estimates.push_back(ekf.step(value));
    const double rmse = second_half_rmse(estimates, record);
    std::printf("record %d: filter second-half RMSE %.3f\"; final w0 %.5f (true %.5f), xi %.5f (true %.4f)\n",
                run, rmse, estimates.back().omega0, record.omega0_true.back(), estimates.back().xi, s.xi);
    EXPECT_LE(rmse, 2.5);
    sum_squares += rmse * rmse;
  }
  const double rms = std::sqrt(sum_squares / runs);
  std::printf("filter: RMS over %d records of the second-half RMSE %.3f\" (target 2\")\n", runs, rms);
  EXPECT_LE(rms, 2.0 + 3.0 * 0.13 / std::sqrt(static_cast<double>(runs)));

  const SimulatedRecord record = simulate(s, seed);
  const std::vector<Estimate> smoothed =
      AdaptiveSmoother(s.assumed_parameters(), options).smooth(record.alpha);
  const double smoothed_rmse = second_half_rmse(smoothed, record);
  std::printf("smoother: second-half RMSE %.3f\"\n", smoothed_rmse);
  EXPECT_LE(smoothed_rmse, 2.0);
}

}  // namespace
}  // namespace accelid
