// Tests of the whiteness (Ljung-Box) test of the consistency monitor (whiteness_test.hpp): its sliding sums
// against a direct computation, its per-row false-alarm rate on white values (binomial bounds from the trial
// count), its power on AR(1) noise, and what the estimators' rows say on white and on AR(1) records.
#include "accelid/estimate/whiteness_test.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/consistency_monitor.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

TEST(WhitenessTest, LagsArePowersOfTwoUpToThePeriodAndThePeriod) {
  const WhitenessTest test(1e-3, 628);
  const std::vector<int> expected{1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 628};
  EXPECT_EQ(test.lags(), expected);
  EXPECT_EQ(test.window(), 1256);
  EXPECT_EQ(WhitenessTest(1e-3, 64).lags().back(), 64);
  EXPECT_EQ(WhitenessTest(1e-3, 64).window(), WhitenessTest::kMinWindow);
  EXPECT_EQ(WhitenessTest(1e-3, 100000).lags().back(), WhitenessTest::kMaxLag);
}

// The sliding lagged sums equal the sums over the window computed directly, before and after the window is full
// and across the periodic recompute.
TEST(WhitenessTest, SlidingSumsEqualTheDirectSums) {
  const std::uint64_t seed = test::test_seed(271);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  WhitenessTest test(1e-3, 100);
  std::vector<double> all;
  for (int n = 1; n <= 2000; ++n) {
    all.push_back(normal(rng));
    test.push(all.back());
    if (n % 97 != 0) continue;
    const int count = std::min<int>(n, test.window());
    ASSERT_EQ(test.count(), count);
    const double* w = all.data() + (n - count);
    double c0 = 0.0;
    for (int i = 0; i < count; ++i) c0 += w[i] * w[i];
    double q = 0.0;
    int h = 0;
    for (std::size_t j = 0; j < test.lags().size(); ++j) {
      const int k = test.lags()[j];
      double c = 0.0;
      for (int i = k; i < count; ++i) c += w[i] * w[i - k];
      EXPECT_NEAR(test.autocorrelation(static_cast<int>(j)), c / c0, 1e-12) << "n " << n << " lag " << k;
      if (4 * k <= count) {
        q += (c / c0) * (c / c0) / (count - k);
        ++h;
      }
    }
    EXPECT_EQ(test.lags_in_use(), count >= WhitenessTest::kMinCount ? h : 0);
    if (count >= WhitenessTest::kMinCount)
      EXPECT_NEAR(test.statistic(), count * (count + 2.0) * q, 1e-9 * (1 + q));
  }
}

// Per-row false-alarm rate on white values: independent trials, each a full window of N(0, 1) values, tested at
// its last row. Q alone alarms a binomial(trials, a) share under its chi-square law; the alarm also needs the
// long-run variance above 1 (whiteness_test.hpp), which only removes alarms (about half of them: those with
// r_1 <= 0 and C_0 / n <= 1). So the share is at most a + 5 binomial sigma, and at least a / 4.
void expect_rate(int period, double rate, int trials, std::uint64_t fallback) {
  const std::uint64_t seed = test::test_seed(fallback);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  WhitenessTest test(rate, period);
  int alarms = 0;
  for (int t = 0; t < trials; ++t) {
    test.reset();
    for (int i = 0; i < test.window(); ++i) test.push(normal(rng));
    alarms += test.alarm() ? 1 : 0;
  }
  const double share = static_cast<double>(alarms) / trials;
  const double sd = std::sqrt(rate * (1.0 - rate) / trials);
  std::printf("period %d, a = %g: %d of %d trials alarmed (share %.5f, binomial sd %.5f)\n", period, rate,
              alarms, trials, share, sd);
  EXPECT_LE(share, rate + 5.0 * sd);
  EXPECT_GE(share, 0.25 * rate);
}

TEST(WhitenessTest, FalseAlarmRateOnWhiteValuesIsTheAlarmRate) {
  expect_rate(100, 0.01, 20000, 314);
  expect_rate(628, 0.01, 4000, 315);
}

// AR(1) noise (phi = exp(-dt / tau)) of std 1 on white noise of std 1, the coloured noise: the lag-1
// correlation is about 0.5, which a window of a few hundred values cannot miss.
TEST(WhitenessTest, Ar1NoiseAlarmsAtOnce) {
  for (const double tau : {5.0, 20.0}) {
    const std::uint64_t seed = test::test_seed(static_cast<std::uint64_t>(400 + tau));
    ACCELID_SEED_TRACE(seed);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal;
    const double phi = std::exp(-0.1 / tau);
    WhitenessTest test(1e-4, 628);
    double ar = normal(rng);
    int rows = 0, alarms = 0;
    for (int i = 0; i < 20000; ++i) {
      ar = phi * ar + std::sqrt(1.0 - phi * phi) * normal(rng);
      test.push((ar + normal(rng)) / std::sqrt(2.0));
      if (i >= 2 * WhitenessTest::kMinCount) {
        ++rows;
        alarms += test.alarm() ? 1 : 0;
      }
    }
    std::printf("tau %g s: %d of %d rows alarmed\n", tau, alarms, rows);
    EXPECT_EQ(alarms, rows) << "tau " << tau;
  }
}

TEST(WhitenessTest, MonitorSplitsTheRateAndCombinesTheAlarms) {
  const ConsistencyMonitor plain({.alarm_rate = 1e-3, .window = 50}, 50);
  const ConsistencyMonitor both({.alarm_rate = 1e-3, .window = 50}, 50, 100);
  EXPECT_FALSE(plain.whiteness().enabled());
  EXPECT_TRUE(both.whiteness().enabled());
  const ConsistencyMonitor half({.alarm_rate = 5e-4, .window = 50}, 50);
  for (int m : {1, 50}) EXPECT_DOUBLE_EQ(both.threshold(m), half.threshold(m));
  // A strongly correlated sequence of unit-variance values: the variance test stays quiet, whiteness alarms.
  ConsistencyMonitor monitor({.alarm_rate = 1e-3, .window = 50}, 50, 100);
  double x = 0.0;
  std::mt19937_64 rng(test::test_seed(17));
  std::normal_distribution<double> normal;
  for (int i = 0; i < 1000; ++i) {
    x = 0.99 * x + std::sqrt(1 - 0.99 * 0.99) * normal(rng);
    monitor.push(x * x, x);
  }
  EXPECT_TRUE(monitor.whiteness_alarm());
  EXPECT_TRUE(monitor.alarm());
  EXPECT_EQ(monitor.apply(Status::kOk), Status::kModelMismatch);
  monitor.reset();
  EXPECT_FALSE(monitor.alarm());
  EXPECT_EQ(monitor.whiteness().count(), 0);
}

// The estimators' rows: a default record with the AR(1) noise is not `ok` (the std would be several
// times too small); a white record is.
struct Shares {
  double ok = 0.0, flagged = 0.0;
};
template <typename F>
Shares shares(const SimulatedRecord& record, F&& step) {
  long ok = 0, flagged = 0, tested = 0;
  for (double a : record.alpha) {
    const Status s = step(a);
    if (s == Status::kOk || s == Status::kModelMismatch) ++tested;
    ok += s == Status::kOk;
    flagged += s == Status::kModelMismatch;
  }
  return {static_cast<double>(ok) / tested, static_cast<double>(flagged) / tested};
}

TEST(WhitenessTest, EstimatorsFlagAr1RecordsAndPassWhiteOnes) {
  for (const double ar1 : {0.0, 1.0}) {
    Scenario sc = default_scenario();
    sc.ar1_sigma = ar1;
    sc.ar1_tau = 5.0;
    const std::uint64_t seed = test::test_seed(ar1 > 0 ? 2701 : 2702);
    ACCELID_SEED_TRACE(seed);
    const SimulatedRecord record = simulate(sc, seed);
    const OscillatorParameters p = sc.assumed_parameters();
    // The white noise model: the whiteness test alone (noise_honesty_test has the default, auto).
    KalmanFilter kalman(p, {.sigma = sc.sigma, .noise_model = NoiseModelKind::kWhite});
    SlidingLsq lsq(p, {.window = 1257, .sigma = sc.sigma, .noise_model = NoiseModelKind::kWhite});
    AdaptiveEkf::Options adaptive_options;
    adaptive_options.noise_model = NoiseModelKind::kWhite;
    AdaptiveEkf adaptive(p, adaptive_options);
    const Shares k = shares(record, [&](double a) { return kalman.step(a).status; });
    const Shares l = shares(record, [&](double a) { return lsq.step(a).status; });
    const Shares d = shares(record, [&](double a) { return adaptive.step(a).status; });
    std::printf("ar1_sigma %g: ok share kalman %.4f lsq %.4f adaptive %.4f\n", ar1, k.ok, l.ok, d.ok);
    if (ar1 > 0) {
      // Flagged within the whiteness window's first lags (a few hundred samples).
      EXPECT_LT(k.ok, 0.05);
      EXPECT_LT(l.ok, 0.05);
      EXPECT_LT(d.ok, 0.05);
    } else {
      // Expected share 1e-4; one false alarm run is at most the whiteness window (1256 of ~6000 rows).
      EXPECT_GT(k.ok, 0.75);
      EXPECT_GT(l.ok, 0.75);
      EXPECT_GT(d.ok, 0.75);
    }
  }
}

}  // namespace
}  // namespace accelid
