#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/evaluate/heap_tuning.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <mutex>
#include <vector>

#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

/// A small default-like scenario: dt = 0.5 s keeps Debug runs short while a 2-period window still holds
/// 252 samples. Amplitude 0.05 deg: the pendulum's frequency shift -A^2/16 (docs/theory.md 3.4) is 5e-8, so the
/// model the estimators assume is exact to far below the noise.
Scenario small_scenario(double duration) {
  Scenario s;
  s.dt = 0.5;
  s.duration = duration;
  s.amplitude_deg = 0.05;
  return s;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same_stats(const ErrorStats& a, const ErrorStats& b, const char* what) {
  EXPECT_EQ(a.count, b.count) << what;
  EXPECT_EQ(a.missing, b.missing) << what;
  EXPECT_TRUE(same_bits(a.sum, b.sum)) << what;
  EXPECT_TRUE(same_bits(a.sum_squares, b.sum_squares)) << what;
  EXPECT_TRUE(same_bits(a.max_abs, b.max_abs)) << what;
}

void expect_same_curve(const std::vector<double>& a, const std::vector<double>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(same_bits(a[i], b[i])) << what << " at " << i;
}

TEST(EvaluateMonteCarlo, LeastSquaresRmseIsTheCramerRaoBound) {
  // One estimate per run (the span is the last sample), made from a window of exactly the CRLB reference
  // length K = 126 (dt = 1 s, 2 damped periods), so the N errors are independent N(0, s^2) with s the bound
  // (LS is efficient for the linear Gaussian model, docs/theory.md 3.3).
  // Monte Carlo bound: N RMSE^2 / s^2 ~ chi^2_N, whose variance is 2N, so RMSE^2 / s^2 has sd sqrt(2 / N)
  // and, by the delta method, RMSE / s = 1 + (chi^2_N / N - 1) / 2 has sd 1 / sqrt(2N). The mean error has
  // sd s / sqrt(N). Both are tested at 4 sd (two-sided false-alarm probability 6e-5 each); N = 600 makes
  // that 1 +- 0.115 for the ratio.
  const std::uint64_t seed = test::test_seed(20240601);
  ACCELID_SEED_TRACE(seed);
  Scenario s;
  s.dt = 1.0;
  s.duration = 126.0;
  s.amplitude_deg = 0.05;
  const MethodFactory factory(s, {Method::kLsq});
  ASSERT_EQ(factory.window(), 126);
  MonteCarloOptions o;
  o.runs = 600;
  o.base_seed = seed;
  o.threads = 2;
  o.span_begin = s.duration;
  o.span_end = s.duration;
  o.keep_curves = false;
  const MonteCarloResult r = run_monte_carlo(factory, o);
  ASSERT_EQ(r.crlb.window, 126);
  const MethodMetrics& lsq = r.methods.front();
  ASSERT_EQ(lsq.alpha_p.count, o.runs);
  const double n = o.runs;
  std::printf("LSQ RMSE / CRLB = %.4f over %d runs (1 +- %.4f at 4 sd); bias / CRLB = %.4f\n",
              lsq.crlb_ratio_known, o.runs, 4.0 / std::sqrt(2.0 * n), lsq.alpha_p.bias() / r.crlb.known);
  EXPECT_NEAR(lsq.crlb_ratio_known, 1.0, 4.0 / std::sqrt(2.0 * n));
  EXPECT_NEAR(lsq.alpha_p.bias(), 0.0, 4.0 * r.crlb.known / std::sqrt(n));
  // The w0/xi-unknown bound is larger, so the same RMSE is a smaller fraction of it.
  EXPECT_LT(lsq.crlb_ratio_unknown, lsq.crlb_ratio_known);
}

TEST(EvaluateMonteCarlo, ResultsAreBitIdenticalForAnyThreadCount) {
  const std::uint64_t seed = test::test_seed(77);
  ACCELID_SEED_TRACE(seed);
  Scenario s = small_scenario(200.0);
  s.alpha_p_step = 2.0;
  s.step_time = 150.0;
  s.step_width = 5.0;
  MethodOptions m;
  m.adaline_records = 2;
  m.adaline_stride = 5;
  m.adaline_epochs = 2;
  s.assumed_omega0 = 0.101;  // a mismatch, so the ADALINE really trains
  const MethodFactory factory(s, {Method::kKalman, Method::kLsq, Method::kAdaline}, m);
  ASSERT_TRUE(factory.adaline_training().has_value());
  MonteCarloOptions o;
  o.runs = 5;
  o.base_seed = seed;
  std::vector<MonteCarloResult> results;
  for (const int threads : {1, 2, 3}) {
    o.threads = threads;
    results.push_back(run_monte_carlo(factory, o));
  }
  const MonteCarloResult& one = results.front();
  for (std::size_t k = 1; k < results.size(); ++k) {
    const MonteCarloResult& other = results[k];
    ASSERT_EQ(other.methods.size(), one.methods.size());
    expect_same_curve(other.t, one.t, "t");
    expect_same_curve(other.run0_alpha, one.run0_alpha, "run0_alpha");
    for (std::size_t i = 0; i < one.methods.size(); ++i) {
      const MethodMetrics& a = one.methods[i];
      const MethodMetrics& b = other.methods[i];
      SCOPED_TRACE(std::string(to_string(a.method)) + ", threads " + std::to_string(k + 1));
      expect_same_stats(a.alpha_p, b.alpha_p, "alpha_p");
      expect_same_stats(a.alpha_p_second_half, b.alpha_p_second_half, "alpha_p_second_half");
      expect_same_stats(a.alpha_c, b.alpha_c, "alpha_c");
      expect_same_stats(a.alpha_s, b.alpha_s, "alpha_s");
      EXPECT_TRUE(same_bits(a.crlb_ratio_known, b.crlb_ratio_known));
      EXPECT_TRUE(same_bits(a.settling_start, b.settling_start));
      EXPECT_TRUE(same_bits(a.settling_step, b.settling_step));
      EXPECT_TRUE(same_bits(a.mean_nis, b.mean_nis));
      expect_same_curve(a.run0_alpha_p, b.run0_alpha_p, "run0_alpha_p");
      expect_same_curve(a.ensemble_rmse, b.ensemble_rmse, "ensemble_rmse");
      expect_same_curve(a.ensemble_bias, b.ensemble_bias, "ensemble_bias");
    }
  }
  // Not vacuous: the methods do produce numbers.
  EXPECT_GT(one.methods.front().alpha_p.count, 0);
}

// evaluate/heap_tuning.hpp changes only where memory comes from: glibc must accept both thresholds (older glibc
// refuses an mmap threshold above 32 MiB), and the results stay bit-identical with it.
TEST(EvaluateMonteCarlo, AllocatorSettingIsAcceptedAndChangesNoResult) {
  const std::uint64_t seed = test::test_seed(78);
  ACCELID_SEED_TRACE(seed);
  const MethodFactory factory(small_scenario(200.0), {Method::kKalman, Method::kLsq});
  MonteCarloOptions o;
  o.runs = 4;
  o.threads = 2;
  o.base_seed = seed;
  const MonteCarloResult before = run_monte_carlo(factory, o);
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
  EXPECT_TRUE(keep_freed_memory_in_heaps());
#elif defined(__GLIBC__)
  keep_freed_memory_in_heaps();  // under ASan, malloc and mallopt are the sanitizer's, which refuses the setting
#else
  EXPECT_FALSE(keep_freed_memory_in_heaps());
#endif
  const MonteCarloResult after = run_monte_carlo(factory, o);
  ASSERT_EQ(after.methods.size(), before.methods.size());
  for (std::size_t i = 0; i < before.methods.size(); ++i) {
    SCOPED_TRACE(to_string(before.methods[i].method));
    expect_same_stats(before.methods[i].alpha_p, after.methods[i].alpha_p, "alpha_p");
    expect_same_curve(before.methods[i].ensemble_rmse, after.methods[i].ensemble_rmse, "ensemble_rmse");
  }
  EXPECT_GT(before.methods.front().alpha_p.count, 0);
}

TEST(EvaluateMonteCarlo, RunZeroUsesTheBaseSeedAndTheFactorysEstimator) {
  // Second formulation of run 0: simulate with the base seed and step the factory's estimator by hand.
  const Scenario s = small_scenario(150.0);
  const MethodFactory factory(s, {Method::kLsq});
  MonteCarloOptions o;
  o.runs = 1;
  o.base_seed = 12345;
  const MonteCarloResult r = run_monte_carlo(factory, o);
  const SimulatedRecord record = simulate(s, o.base_seed);
  auto estimator = factory.make(Method::kLsq);
  const MethodMetrics& lsq = r.methods.front();
  ASSERT_EQ(lsq.run0_alpha_p.size(), record.size());
  ErrorStats by_hand;
  for (std::size_t i = 0; i < record.size(); ++i) {
    const double estimate = estimator->step(record.alpha[i]).alpha_p;
    EXPECT_TRUE(same_bits(lsq.run0_alpha_p[i], estimate)) << i;
    if (record.t[i] >= r.span_begin - 1e-9) by_hand.add(estimate, record.alpha_p_true[i]);
    // With one run the ensemble RMSE is |error|.
    if (std::isfinite(estimate))
      EXPECT_DOUBLE_EQ(lsq.ensemble_rmse[i], std::abs(estimate - record.alpha_p_true[i]));
  }
  expect_same_stats(lsq.alpha_p, by_hand, "alpha_p by hand");
  // The default span starts at the end of the first CRLB window, (K - 1) dt.
  EXPECT_DOUBLE_EQ(r.span_begin, (r.crlb.window - 1) * s.dt);
}

TEST(EvaluateMonteCarlo, KalmanMeanNisIsOne) {
  // Under the model the innovations are white with NIS ~ chi^2(1): the mean of n of them has sd sqrt(2 / n).
  // n = 4 runs x ~350 samples = 1400: sd 0.038, tested at 4 sd.
  const std::uint64_t seed = test::test_seed(4242);
  ACCELID_SEED_TRACE(seed);
  const MethodFactory factory(small_scenario(300.0), {Method::kKalman, Method::kLsq});
  MonteCarloOptions o;
  o.runs = 4;
  o.base_seed = seed;
  o.keep_curves = false;
  const MonteCarloResult r = run_monte_carlo(factory, o);
  const MethodMetrics& kalman = *r.find(Method::kKalman);
  ASSERT_GT(kalman.nis_count, 1000);
  EXPECT_NEAR(kalman.mean_nis, 1.0, 4.0 * std::sqrt(2.0 / static_cast<double>(kalman.nis_count)));
  // LSQ reports the NIS of its one-step prediction error (sliding_lsq.hpp): chi^2(1) under the model. Consecutive
  // values are correlated by O(1/K), which the 4-sigma band of independent values does not allow for: 5 sigma.
  const MethodMetrics& lsq = *r.find(Method::kLsq);
  ASSERT_GT(lsq.nis_count, 1000);
  EXPECT_NEAR(lsq.mean_nis, 1.0, 5.0 * std::sqrt(2.0 / static_cast<double>(lsq.nis_count)));
}

TEST(EvaluateMonteCarlo, HonestyComparesWithTheTruthAtTheTimeTheEstimateRefersTo) {
  // A slow ramp of alpha_P (a tanh change 4000 s wide, slope c = 0.01 "/s at its centre): the LSQ row at t
  // estimates alpha_P(t_ref), t_ref the window's centroid (K - 1) dt / 2 = 62.75 s back, so against the truth
  // at t it is off by c (t - t_ref) ~ 0.63", several times its std (a K = 252 window mean of 1" noise is of
  // order 0.1"), so mean z^2 against the truth at t is far above 2. Against the truth at t_ref its error is
  // the window mean's: the ramp's curvature (at most 0.77 x 80 / (2 W^2) = 2e-6 "/s^2) biases a window mean
  // by half of it times the window's time variance (126^2 / 12 s^2), about 1e-3", far below the noise. So mean z^2 = 1,
  // tested against [0.5, 2] (the honesty target) widened by the result's own Monte Carlo half-width.
  const std::uint64_t seed = test::test_seed(2412);
  ACCELID_SEED_TRACE(seed);
  Scenario s = small_scenario(900.0);
  s.alpha_p_step = 80.0;
  s.step_time = 450.0;
  s.step_width = 4000.0;
  const MethodFactory factory(s, {Method::kLsq});
  MonteCarloOptions o;
  o.runs = 4;
  o.base_seed = seed;
  o.keep_curves = false;
  const MonteCarloResult r = run_monte_carlo(factory, o);
  const MethodMetrics& lsq = *r.find(Method::kLsq);
  ASSERT_GT(lsq.ok_share, 0.9) << "a ramp the window follows is no model mismatch";
  EXPECT_GT(lsq.z_var, 0.5 - lsq.z_var_bound);
  EXPECT_LT(lsq.z_var, 2.0 + lsq.z_var_bound);
}

TEST(EvaluateMonteCarlo, SettlingTimesOfTheSlidingWindowAreBracketed) {
  // LSQ, window K dt = 126 s (K = 252), sigma = 1", threshold 3 CRLB ~ 0.19" on the ensemble RMSE of 8 runs.
  //  * start: the first estimate (t = (K - 1) dt) already has RMSE ~ CRLB (8 RMSE^2/CRLB^2 ~ chi^2_8, which
  //    exceeds 72 with probability 1e-12), so it settles at once: exactly (K - 1) dt.
  //  * step of 10" (width w = 10 s at 200 s): half-way through the window the error is ~5" >> 0.19", so the
  //    settling time exceeds K dt / 2; once the window starts after step_time + 4 w the true alpha_P is within
  //    10 (1 - tanh 4) / 2 = 3.4e-3" of its final value, so it has settled by 4 w + K dt.
  const std::uint64_t seed = test::test_seed(99);
  ACCELID_SEED_TRACE(seed);
  Scenario s = small_scenario(500.0);
  s.alpha_p_step = 10.0;
  s.step_time = 200.0;
  s.step_width = 10.0;
  const MethodFactory factory(s, {Method::kLsq});
  MonteCarloOptions o;
  o.runs = 8;
  o.base_seed = seed;
  o.keep_curves = false;
  const MonteCarloResult r = run_monte_carlo(factory, o);
  const MethodMetrics& lsq = r.methods.front();
  const double window_s = factory.window() * s.dt;
  EXPECT_DOUBLE_EQ(lsq.settling_start, (factory.window() - 1) * s.dt);
  EXPECT_GT(lsq.settling_step, window_s / 2.0);
  EXPECT_LE(lsq.settling_step, 4.0 * s.step_width + window_s + s.dt);
  // No step: no step settling time.
  const MonteCarloResult flat = run_monte_carlo(MethodFactory(small_scenario(200.0), {Method::kLsq}), o);
  EXPECT_TRUE(std::isnan(flat.methods.front().settling_step));
}

TEST(EvaluateMonteCarlo, SpanAndProgressAreHonoured) {
  const MethodFactory factory(small_scenario(200.0), {Method::kLsq});
  MonteCarloOptions o;
  o.runs = 4;
  o.threads = 2;
  o.span_begin = 150.0;
  o.span_end = 160.0;
  std::vector<int> calls;
  std::mutex mutex;
  const MonteCarloResult r = run_monte_carlo(factory, o, [&](int done, int total) {
    const std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(total, 4);
    calls.push_back(done);
  });
  EXPECT_EQ(calls, (std::vector<int>{1, 2, 3, 4}));
  // 150, 150.5, ..., 160: 21 samples per run, all with an LSQ estimate; second half from 155 s: 11 samples.
  EXPECT_EQ(r.methods.front().alpha_p.count, 4 * 21);
  EXPECT_EQ(r.methods.front().alpha_p_second_half.count, 4 * 11);
}

TEST(EvaluateMonteCarlo, BadOptionsAndOverlappingSeedsAreNamed) {
  const auto message = [](const MonteCarloOptions& o) {
    try {
      o.validate();
    } catch (const std::invalid_argument& e) { return std::string(e.what()); }
    return std::string();
  };
  EXPECT_NE(message({.runs = 0}).find("runs"), std::string::npos);
  EXPECT_NE(message({.threads = -1}).find("threads"), std::string::npos);
  EXPECT_NE(message({.span_begin = 5.0, .span_end = 1.0}).find("span_end"), std::string::npos);
  EXPECT_NE(message({.settling_threshold = -1.0}).find("settling_threshold"), std::string::npos);
  // Evaluation seeds may not reuse the ADALINE's training seeds.
  MethodOptions m;
  m.adaline_records = 1;
  m.adaline_epochs = 1;
  m.adaline_seed = 10;
  const MethodFactory factory(small_scenario(200.0), {Method::kAdaline}, m);
  MonteCarloOptions o;
  o.runs = 3;
  o.base_seed = 8;  // seeds 8, 9, 10: 10 is a training seed
  try {
    (void)run_monte_carlo(factory, o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos) << e.what();
  }
  o.base_seed = 11;
  EXPECT_NO_THROW((void)run_monte_carlo(factory, o));
}

}  // namespace
}  // namespace accelid
