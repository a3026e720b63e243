// Tests of the windowed chi-square consistency test (consistency_monitor.hpp).
#include "accelid/estimate/consistency_monitor.hpp"

#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include "test_util.hpp"

namespace accelid {
namespace {

// Runs `n` iid chi^2(1) values (squares of standard normals) through a monitor and returns the flag per row.
std::vector<char> flags_on_clean_values(double rate, int window, int n, std::uint64_t seed) {
  ConsistencyMonitor monitor({.alarm_rate = rate, .window = window}, window);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<char> flags(static_cast<std::size_t>(n));
  for (auto& f : flags) {
    const double z = normal(rng);
    f = monitor.push(z * z) ? 1 : 0;
  }
  return flags;
}

TEST(ConsistencyMonitor, ThresholdsAreTheChiSquareQuantiles) {
  const ConsistencyMonitor monitor({.alarm_rate = 1e-4, .window = 50}, 50);
  for (int m : {1, 2, 10, 50}) {
    // The threshold's upper tail is the alarm rate (Boost's cdf, to its own accuracy).
    const boost::math::chi_squared chi2(m);
    EXPECT_NEAR(boost::math::cdf(boost::math::complement(chi2, monitor.threshold(m))), 1e-4, 1e-4 * 1e-9)
        << m;
  }
  // chi^2(1)'s upper 1e-4 point is z^2 with P(|Z| > z) = 1e-4, z = 3.8906: 15.137.
  EXPECT_NEAR(monitor.threshold(1), 15.1367, 1e-3);
}

TEST(ConsistencyMonitor, PartialWindowsAreTestedAgainstTheirOwnDegreesOfFreedom) {
  ConsistencyMonitor monitor({.alarm_rate = 0.01, .window = 10}, 10);
  // One value of 7 (above chi^2(1)'s 6.63) alarms at once; with a second value 0 the sum 7 is below chi^2(2)'s 9.21.
  EXPECT_TRUE(monitor.push(7.0));
  EXPECT_FALSE(monitor.push(0.0));
  EXPECT_EQ(monitor.count(), 2);
  EXPECT_DOUBLE_EQ(monitor.statistic(), 7.0);
  // NaN is not a test: nothing changes.
  EXPECT_FALSE(monitor.push(kNaN));
  EXPECT_EQ(monitor.count(), 2);
  monitor.reset();
  EXPECT_EQ(monitor.count(), 0);
  EXPECT_FALSE(monitor.alarm());
}

// With an estimated scale the window's statistic is m F(m, nu): the thresholds are its quantiles, above the
// chi-square ones and tending to them as nu grows; and a Monte Carlo of the whole chain (s^2 from nu degrees of
// freedom, W chi^2(1) values normalised by it) flags the alarm rate of windows, within 5 binomial sigma.
TEST(ConsistencyMonitor, AnEstimatedScaleGivesFisherThresholdsThatKeepTheRate) {
  const int w = 50;
  const double rate = 1e-2;
  ConsistencyMonitor known({.alarm_rate = rate}, w), estimated({.alarm_rate = rate}, w);
  estimated.set_scale_dof(40.0);
  for (int m = 1; m <= w; ++m) EXPECT_GT(estimated.threshold(m), known.threshold(m)) << "m = " << m;
  estimated.set_scale_dof(1e9);
  for (int m = 1; m <= w; ++m)
    EXPECT_NEAR(estimated.threshold(m), known.threshold(m), 1e-6 * known.threshold(m));

  const std::uint64_t seed = test::test_seed(183);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  const double nu = 40.0;
  std::chi_squared_distribution<double> scale(nu);
  const int trials = 20000;
  int flagged = 0;
  ConsistencyMonitor monitor({.alarm_rate = rate}, w);
  monitor.set_scale_dof(nu);
  for (int k = 0; k < trials; ++k) {
    monitor.reset();
    const double s2 = scale(rng) / nu;  // the estimated variance over the true one
    for (int i = 0; i < w; ++i) {
      const double y = normal(rng);
      monitor.push(y * y / s2);
    }
    flagged += monitor.alarm() ? 1 : 0;
  }
  const double share = static_cast<double>(flagged) / trials;
  const double sd = std::sqrt(rate * (1.0 - rate) / trials);
  std::printf("estimated scale (nu = 40): %d of %d full windows flagged, %.4f (rate %.4f +- %.4f)\n", flagged,
              trials, share, rate, sd);
  EXPECT_NEAR(share, rate, 5.0 * sd);
}

TEST(ConsistencyMonitor, ApplyTurnsOnlyOkIntoModelMismatch) {
  ConsistencyMonitor monitor({.alarm_rate = 0.01, .window = 5}, 5);
  monitor.push(1e6);
  EXPECT_EQ(monitor.apply(Status::kOk), Status::kModelMismatch);
  EXPECT_EQ(monitor.apply(Status::kGap), Status::kGap);
  EXPECT_EQ(monitor.apply(Status::kOutlier), Status::kOutlier);
  EXPECT_EQ(to_string(Status::kModelMismatch), "model_mismatch");
  EXPECT_EQ(static_cast<int>(Status::kModelMismatch), 6);  // appended: the older codes keep their numbers
}

// The per-row false-alarm rate is the alarm rate (the marginal law of each row's statistic is chi^2(m)). Bound:
// the rows' flags are dependent only within W rows and Cov(I_i, I_j) <= a, so Var(share) <= a (2W - 1) / N;
// Chebyshev at 1/k^2 = 1e-3 (k = 31.6) bounds |share - a| by k sqrt(a (2W - 1) / N). The data's own spread
// (batch means over 100 blocks much longer than W) gives a tighter 5-sigma band, checked too.
TEST(ConsistencyMonitor, FalseAlarmShareOnCleanValuesIsTheAlarmRate) {
  const std::uint64_t seed = test::test_seed(181);
  ACCELID_SEED_TRACE(seed);
  struct Case {
    double rate;
    int window;
  };
  for (const Case c : {Case{0.01, 50}, Case{1e-3, 600}}) {
    SCOPED_TRACE("rate " + std::to_string(c.rate) + " window " + std::to_string(c.window));
    const int n = 2'000'000;
    const auto flags = flags_on_clean_values(c.rate, c.window, n, seed);
    const int blocks = 100, block = n / blocks;
    double total = 0.0, sum_sq = 0.0;
    for (int b = 0; b < blocks; ++b) {
      double count = 0.0;
      for (int i = b * block; i < (b + 1) * block; ++i) count += flags[static_cast<std::size_t>(i)];
      const double share = count / block;
      total += share;
      sum_sq += share * share;
    }
    const double share = total / blocks;
    const double block_sd = std::sqrt((sum_sq / blocks - share * share) * blocks / (blocks - 1));
    const double chebyshev = std::sqrt(1e3) * std::sqrt(c.rate * (2.0 * c.window - 1.0) / n);
    std::printf("rate %g, W %d: share %.4g (batch-means sd of the mean %.2g, Chebyshev bound %.2g)\n", c.rate,
                c.window, share, block_sd / std::sqrt(blocks), chebyshev);
    EXPECT_NEAR(share, c.rate, chebyshev);
    EXPECT_NEAR(share, c.rate, 5.0 * block_sd / std::sqrt(blocks) + 1e-12);
  }
}

// A mean NIS of 2 (a noise std 1.41x the assumed one) is found: with W = 100 the statistic's mean 200 is far above
// chi^2(100)'s 1e-4 point (~154), so nearly every full window alarms.
TEST(ConsistencyMonitor, DetectsAnInflatedInnovationVariance) {
  ConsistencyMonitor monitor({.alarm_rate = 1e-4, .window = 100}, 100);
  std::mt19937_64 rng(test::test_seed(182));
  std::normal_distribution<double> normal;
  int alarms = 0;
  const int n = 10'000;
  for (int i = 0; i < n; ++i) {
    const double z = normal(rng);
    alarms += monitor.push(2.0 * z * z) ? 1 : 0;
  }
  // P(chi^2(100) * 2 < 154) = P(chi^2(100) < 77) ~ 0.04 per row.
  EXPECT_GE(alarms, 0.9 * n);
}

TEST(ConsistencyMonitor, AHugeValueLeavesNoTraceOnceItHasLeftTheWindow) {
  ConsistencyMonitor monitor({.alarm_rate = 1e-4, .window = 20}, 20);
  monitor.push(1e300);
  EXPECT_TRUE(monitor.alarm());
  monitor.push(std::numeric_limits<double>::infinity());
  double exact = 0.0;
  for (int i = 0; i < 20; ++i) {
    const double v = 0.5 + 0.01 * i;
    monitor.push(v);
    exact += v;
  }
  EXPECT_FALSE(monitor.alarm());
  EXPECT_NEAR(monitor.statistic(), exact, 1e-12 * exact);
}

TEST(ConsistencyMonitor, OptionsAreValidatedNamingTheField) {
  EXPECT_NO_THROW((ConsistencyOptions{.alarm_rate = 0.0}.validate()));
  for (double bad : {-1e-3, 0.5, 2.0, kNaN}) {
    try {
      ConsistencyOptions{.alarm_rate = bad}.validate();
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("alarm_rate"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW((ConsistencyOptions{.window = -1}.validate()), std::invalid_argument);
  // Off: never alarms.
  ConsistencyMonitor off({.alarm_rate = 0.0}, 10);
  EXPECT_FALSE(off.enabled());
  EXPECT_FALSE(off.push(1e9));
}

TEST(ConsistencyMonitor, DefaultWindowIsOnePeriodClamped) {
  const OscillatorParameters p{.omega0 = 1.0, .xi = 0.005, .dt = 0.1};
  EXPECT_EQ(default_consistency_window(p),
            static_cast<int>(std::lround(2 * M_PI / (p.damped_rate() * p.dt))));
  EXPECT_EQ(default_consistency_window({.omega0 = 10.0, .xi = 0.0, .dt = 0.1}), kMinDefaultWindow);
  EXPECT_EQ(default_consistency_window({.omega0 = 0.1, .xi = 0.005, .dt = 0.1}), kMaxDefaultWindow);
}

}  // namespace
}  // namespace accelid
