// Monte Carlo honesty of every method under AR(1) sensor noise with the default noise model (auto): default
// records with 1" AR(1) of a 5 s or 20 s correlation time on the 1" white noise (the sigma each method is told),
// w0 and xi told. Per method: the share of tested rows that are `ok`, the share of `ok` rows beyond 3 std, and
// var(z) = mean z^2 of the `ok` rows, z = (alpha_P - truth) / alpha_p_std, with its Monte Carlo bound
// 2 sd_r / sqrt(R) from the R runs' own mean z^2 (one run's rows are strongly correlated, so the runs set the
// bound). The targets (docs/consistency.md): ok >= 90 %, beyond 3 std <= 1 %, var(z) in [0.5, 2]; the test
// asserts the part that is reached (expect_honest). Seeds fixed and printed (override: ACCELID_SEED).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/estimate/window_fit/window_fit.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

struct Honesty {
  double ok_share = 0.0, beyond = 0.0, beyond_bound = 0.0, z_var = 0.0, z_var_bound = 0.0;
};

template <typename Make>
Honesty honesty(const char* name, double tau, int runs, std::uint64_t seed, Make make) {
  test::HonestyTally tally;
  for (int r = 0; r < runs; ++r) {
    Scenario sc = default_scenario();
    sc.ar1_sigma = 1.0;
    sc.ar1_tau = tau;
    const SimulatedRecord record = simulate(sc, seed + static_cast<std::uint64_t>(r));
    auto estimator = make(sc);
    for (std::size_t i = 0; i < record.size(); ++i)
      tally.row(estimator.step(record.alpha[i]), record.alpha_p_true[i]);
    tally.end_run();
  }
  Honesty h;
  h.ok_share = tally.ok_share();
  h.beyond = tally.beyond();
  h.beyond_bound = tally.beyond_bound();
  h.z_var = tally.z_var();
  h.z_var_bound = tally.z_var_bound();
  std::printf("%-10s tau %4.1f s, %d runs from seed %llu: ok %.3f, beyond 3 std %.4f, var(z) %.2f +- %.2f\n",
              name, tau, runs, static_cast<unsigned long long>(seed), h.ok_share, h.beyond, h.z_var,
              h.z_var_bound);
  return h;
}

// What the noise model reaches today, below the targets (docs/tracking.md "Coloured noise"): most tested rows
// `ok` (>= 75 %, target 90 %), and var(z) within 8x of the target's upper end (2) up to the runs' bound
// (without the model 1-5 % of the rows are `ok` and their var(z) is 11-124). The std stays too small because
// the innovations see less of the noise's low-frequency power than alpha_P's error does.
void expect_honest(const Honesty& h) {
  EXPECT_GE(h.ok_share, 0.75);
  EXPECT_LE(h.z_var - h.z_var_bound, 8.0 * 2.0);
  EXPECT_GE(h.z_var + h.z_var_bound, 0.5);
}

// kalman, lsq and adaptive, whose std the noise model scales (noise_model.hpp, "The std": f's upper one-sigma
// bound, and auto staying on over a coloured record): >= 85 % of the tested rows `ok`, var(z) within 4x of the
// target's upper end up to the runs' bound (measured on these seeds 1.7-2.2 at tau 5 s, 2.8-4.1 at 20 s; 20 runs
// from seed 101 in docs/tracking.md).
void expect_scaled_honest(const Honesty& h) {
  EXPECT_GE(h.ok_share, 0.85);
  EXPECT_LE(h.z_var - h.z_var_bound, 4.0 * 2.0);
  EXPECT_GE(h.z_var + h.z_var_bound, 0.5);
}

constexpr int kRuns = test::monte_carlo_runs(8, 3);

class NoiseHonesty : public ::testing::TestWithParam<double> {};

TEST_P(NoiseHonesty, Kalman) {
  const std::uint64_t seed = test::test_seed(3100);
  ACCELID_SEED_TRACE(seed);
  expect_scaled_honest(honesty("kalman", GetParam(), kRuns, seed, [](const Scenario& sc) {
    return KalmanFilter(sc.assumed_parameters(), {.sigma = sc.sigma, .noise_model = NoiseModelKind::kAuto});
  }));
}

// lsq and adaline, whose std is the sandwich variance under the AR(1) identified with the window's projection
// (window_noise_variance.hpp): >= 95 % ok (target 90 %), var(z) in the target's [0.5, 2] up to the runs'
// bound, and <= 3 % of the ok rows beyond 3 std (target 1 %: measured 0.3 % at tau 5 s, 1.9 % at 20 s here).
void expect_window_honest(const Honesty& h) {
  EXPECT_GE(h.ok_share, 0.95);
  EXPECT_LE(h.beyond, 0.03);
  EXPECT_LE(h.z_var - h.z_var_bound, 2.0);
  EXPECT_GE(h.z_var + h.z_var_bound, 0.5);
}

TEST_P(NoiseHonesty, Lsq) {
  const std::uint64_t seed = test::test_seed(3200);
  ACCELID_SEED_TRACE(seed);
  expect_window_honest(honesty("lsq", GetParam(), kRuns, seed, [](const Scenario& sc) {
    return SlidingLsq(sc.assumed_parameters(),
                      {.window = 1257, .sigma = sc.sigma, .noise_model = NoiseModelKind::kAuto});
  }));
}

TEST_P(NoiseHonesty, Adaline) {
  const std::uint64_t seed = test::test_seed(3500);
  ACCELID_SEED_TRACE(seed);
  expect_window_honest(honesty("adaline", GetParam(), kRuns, seed, [](const Scenario& sc) {
    Adaline::Options o;
    o.nominal = sc.assumed_parameters();
    o.sigma = sc.sigma;
    o.noise_model = NoiseModelKind::kAuto;
    return Adaline(o);
  }));
}

TEST_P(NoiseHonesty, Adaptive) {
  const std::uint64_t seed = test::test_seed(3300);
  ACCELID_SEED_TRACE(seed);
  const Honesty h = honesty("adaptive", GetParam(), kRuns, seed, [](const Scenario& sc) {
    AdaptiveEkf::Options o;
    o.noise_model = NoiseModelKind::kAuto;
    return AdaptiveEkf(sc.assumed_parameters(), o);
  });
  expect_scaled_honest(h);
  // With sigma_DK from the start-up fit (noise_std 0, the library's default): var(z) within 2x of the target's
  // upper end up to the runs' bound, and at most 10 % of the ok rows beyond 3 std (measured on these seeds:
  // 2.15 +- 0.68 and 3.0 % at tau 5 s, 3.15 +- 2.83 and 4.5 % at 20 s; the same before the coloured memory,
  // whose std there stays below the scaled one).
  EXPECT_LE(h.z_var - h.z_var_bound, 2.0 * 2.0);
  EXPECT_LE(h.beyond, 0.10);
}

TEST_P(NoiseHonesty, WindowFit) {
  const std::uint64_t seed = test::test_seed(3400);
  ACCELID_SEED_TRACE(seed);
  expect_honest(honesty("window-fit", GetParam(), kRuns, seed, [](const Scenario& sc) {
    WindowFit::Options o;
    o.noise_model = NoiseModelKind::kAuto;
    return WindowFit(sc.assumed_parameters(), o);
  }));
}

// A correlation time of a third of the window (40 s, 400 samples): the identification holds few correlation
// times. What is reached (window_noise_variance.hpp: the identification's memory and the young
// identification's profile): >= 95 % ok and var(z) in the target's [0.5, 2] up to the runs' bound; the share
// beyond 3 std is not yet the target's 1 % (measured 0.8-1.9 % over 10 runs from seeds 101, 301, 501 and 4.4 %
// on these 8 runs, from the first rows after the first window), so it is bounded at 6 % up to the runs' bound
// (one run in four carries most of it: the sanitizer build's 3 runs from the same seed give 11.7 %).
void expect_slow_window_honest(const Honesty& h) {
  EXPECT_GE(h.ok_share, 0.95);
  EXPECT_LE(h.beyond - h.beyond_bound, 0.06);
  EXPECT_LE(h.z_var - h.z_var_bound, 2.0);
  EXPECT_GE(h.z_var + h.z_var_bound, 0.5);
}

TEST(NoiseHonestySlow, LsqAndAdalineAtTau40) {
  const std::uint64_t seed = test::test_seed(3600);
  ACCELID_SEED_TRACE(seed);
  expect_slow_window_honest(honesty("lsq", 40.0, kRuns, seed, [](const Scenario& sc) {
    return SlidingLsq(sc.assumed_parameters(),
                      {.window = 1257, .sigma = sc.sigma, .noise_model = NoiseModelKind::kAuto});
  }));
  expect_slow_window_honest(honesty("adaline", 40.0, kRuns, seed, [](const Scenario& sc) {
    Adaline::Options o;
    o.nominal = sc.assumed_parameters();
    o.sigma = sc.sigma;
    o.noise_model = NoiseModelKind::kAuto;
    return Adaline(o);
  }));
}

INSTANTIATE_TEST_SUITE_P(Tau, NoiseHonesty, ::testing::Values(5.0, 20.0), [](const auto& info) {
  return "tau" + std::to_string(static_cast<int>(info.param));
});

}  // namespace
}  // namespace accelid
