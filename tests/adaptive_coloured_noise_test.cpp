// Monte Carlo honesty of the adaptive estimator's coloured memory (adaptive_ekf.hpp, "Coloured noise";
// finite_memory.hpp, "Coloured sensor noise") with --noise-model auto under AR(1) sensor noise: default records
// with 1" AR(1) of a 5 s or 20 s correlation time on the 1" white noise (sigma_DK told). Per correlation time:
// the share of tested rows that are `ok`, the share of `ok` rows beyond 3 std, var(z) = mean z^2 of the `ok`
// rows with its Monte Carlo bound 2 sd_r / sqrt(R) from the R runs' own mean z^2 (one run's rows are strongly
// correlated, so the runs set the bound), and the identified correlation time at the end of each record
// against the truth. Seeds fixed and printed (override: ACCELID_SEED).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

struct Honesty {
  double ok_share = 0.0, beyond = 0.0, z_var = 0.0, z_var_bound = 0.0;
  double log_tau_mean = 0.0, log_tau_bound = 0.0;  // log(identified / true correlation time), runs' mean
};

Honesty honesty(double tau, int runs, std::uint64_t seed) {
  test::HonestyTally tally;
  double log_sum = 0.0, log_sum_sq = 0.0;
  for (int r = 0; r < runs; ++r) {
    Scenario sc = default_scenario();
    sc.ar1_sigma = 1.0;
    sc.ar1_tau = tau;
    const SimulatedRecord record = simulate(sc, seed + static_cast<std::uint64_t>(r));
    AdaptiveEkf::Options o;
    o.noise_std = sc.sigma;
    o.noise_model = NoiseModelKind::kAuto;
    AdaptiveEkf ekf(sc.assumed_parameters(), o);
    for (std::size_t i = 0; i < record.size(); ++i)
      tally.row(ekf.step(record.alpha[i]), record.alpha_p_true[i]);
    tally.end_run();
    const double phi = ekf.finite_memory().coloured_fit().phi;
    const double identified = -sc.dt / std::log(phi);
    const double log_ratio = std::log(identified / tau);
    log_sum += log_ratio;
    log_sum_sq += log_ratio * log_ratio;
  }
  Honesty h;
  h.ok_share = tally.ok_share();
  h.beyond = tally.beyond();
  h.z_var = tally.z_var();
  h.z_var_bound = tally.z_var_bound();
  h.log_tau_mean = log_sum / runs;
  const double log_sd =
      std::sqrt(std::max(0.0, (log_sum_sq - runs * h.log_tau_mean * h.log_tau_mean) / (runs - 1)));
  h.log_tau_bound = 2.0 * log_sd / std::sqrt(static_cast<double>(runs));
  std::printf(
      "adaptive, auto: tau %4.1f s, %d runs from seed %llu: ok %.3f, beyond 3 std %.4f, var(z) %.2f +- %.2f, "
      "identified tau / true %.2f (log +- %.2f)\n",
      tau, runs, static_cast<unsigned long long>(seed), h.ok_share, h.beyond, h.z_var, h.z_var_bound,
      std::exp(h.log_tau_mean), h.log_tau_bound);
  return h;
}

constexpr int kRuns = test::monte_carlo_runs(8, 3);

class AdaptiveColouredNoise : public ::testing::TestWithParam<double> {};

// The targets (>= 90 % ok, var(z) in [0.5, 2] up to the runs' bound), and a beyond-3-std share within 3x of
// the target's 1 % (a Gaussian z gives 0.27 %; measured over 100 runs from seed 1001: 0.69 % at 5 s, 1.87 % at
// 20 s, docs/tracking.md). The identified correlation time: within a factor 1.5 of the truth up to the runs'
// bound (the noise model's phi, before, was 1.5-3x short).
TEST_P(AdaptiveColouredNoise, StdIsHonestAndCorrelationTimeIdentified) {
  const std::uint64_t seed = test::test_seed(3600);
  ACCELID_SEED_TRACE(seed);
  const Honesty h = honesty(GetParam(), kRuns, seed);
  EXPECT_GE(h.ok_share, 0.90);
  EXPECT_LE(h.z_var - h.z_var_bound, 2.0);
  EXPECT_GE(h.z_var + h.z_var_bound, 0.5);
  EXPECT_LE(h.beyond, 0.03);
  EXPECT_LE(std::abs(h.log_tau_mean) - h.log_tau_bound, std::log(1.5));
}

INSTANTIATE_TEST_SUITE_P(Tau, AdaptiveColouredNoise, ::testing::Values(5.0, 20.0), [](const auto& info) {
  return "Tau" + std::to_string(static_cast<int>(info.param)) + "s";
});

// White records with auto: the coloured candidates are carried but their std is not used (no AR(1) in use,
// the memory's own lag-sum test below its threshold), so every row equals the white noise model's, bit for bit.
TEST(AdaptiveColouredNoise, WhiteRecordsKeepTheWhiteRows) {
  const std::uint64_t seed = test::test_seed(3650);
  ACCELID_SEED_TRACE(seed);
  for (int r = 0; r < 2; ++r) {
    const Scenario sc = default_scenario();
    const SimulatedRecord record = simulate(sc, seed + static_cast<std::uint64_t>(r));
    AdaptiveEkf::Options o;
    o.noise_std = sc.sigma;
    AdaptiveEkf white(sc.assumed_parameters(), o);
    o.noise_model = NoiseModelKind::kAuto;
    AdaptiveEkf automatic(sc.assumed_parameters(), o);
    long differing = 0;
    for (std::size_t i = 0; i < record.size(); ++i) {
      const Estimate a = white.step(record.alpha[i]);
      const Estimate b = automatic.step(record.alpha[i]);
      const bool same = a.status == b.status &&
          (a.alpha_p == b.alpha_p || (std::isnan(a.alpha_p) && std::isnan(b.alpha_p))) &&
          (a.alpha_p_std == b.alpha_p_std || (std::isnan(a.alpha_p_std) && std::isnan(b.alpha_p_std)));
      differing += same ? 0 : 1;
    }
    EXPECT_EQ(differing, 0) << "run " << r;
  }
}

}  // namespace
}  // namespace accelid
