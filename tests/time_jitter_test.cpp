// tests/time_jitter_test.cpp: time stamps that jitter and drift (io/sample_clock.hpp, docs/time-stamps.md): the
// clock's tolerance, gaps, drift and nominal dt; the simulator's time_jitter and dt_drift keys; and the Kalman
// filter's timed step on jittered records against the bound its own covariance states (the CRLB of the linear
// model at the actual sample times), with the nominal grid measurably worse.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/estimator.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/io/sample_clock.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

// Stamps of a 10 Hz logger whose sample times jitter with std `jitter` dt (truncated at 4 std).
std::vector<double> jittered_stamps(std::size_t n, double jitter, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i)
    t[i] = 0.1 * static_cast<double>(i) + 0.1 * jitter * std::clamp(normal(rng), -4.0, 4.0);
  return t;
}

TEST(SampleClock, AcceptsAFewPercentJitterByDefaultAndTheStrictRuleRefusesIt) {
  const std::uint64_t seed = test::test_seed(31);
  ACCELID_SEED_TRACE(seed);
  const std::vector<double> t = jittered_stamps(20000, 0.03, seed);
  SampleClock clock(std::nullopt);
  EXPECT_EQ(clock.jitter(), kDefaultTimeJitter);
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto missing = clock.advance(t[i]);
    ASSERT_TRUE(missing) << "stamp " << i << ": " << clock.problem();
    ASSERT_EQ(*missing, 0u) << "stamp " << i;
    if (i > 0) ASSERT_EQ(clock.step(), t[i] - t[i - 1]);
  }
  // The nominal dt is the telescoped mean of the first 64 steps: its error is (e_64 - e_0) / 64, std
  // sqrt(2) 0.03 dt / 64 = 6.6e-4 dt; 5 std.
  ASSERT_TRUE(clock.settled());
  EXPECT_NEAR(*clock.dt(), 0.1, 5.0 * 6.6e-5);
  EXPECT_NEAR(clock.grid_dt(), 0.1, 5.0 * 6.6e-5);
  // A step's deviation is the difference of two stamp errors: rms sqrt(2) 0.03 (to a few % with 2e4 steps,
  // plus the grid interval's own noise early on).
  EXPECT_NEAR(clock.stats().rms(), std::sqrt(2.0) * 0.03, 0.1 * std::sqrt(2.0) * 0.03);
  EXPECT_GT(clock.stats().beyond_strict, 0u);
  std::printf("3 %% stamp jitter: step rms %.4f dt, max %.4f dt (tolerance %.2f)\n", clock.stats().rms(),
              clock.stats().max_deviation, kDefaultTimeJitter);

  // --time-jitter 0: the strict rule, which refuses the first step that deviates by more than 1e-3.
  SampleClock strict(std::nullopt, 0.0);
  std::size_t i = 0;
  while (strict.advance(t[i])) ++i;
  EXPECT_LE(i, 3u);
  EXPECT_NE(strict.problem().find("irregular sampling"), std::string::npos) << strict.problem();
  EXPECT_EQ(strict.problem().find("--time-jitter"), std::string::npos) << strict.problem();
}

TEST(SampleClock, AGapIsAGapAndAStampBeyondTheToleranceIsAnError) {
  SampleClock clock(0.1);
  EXPECT_EQ(clock.advance(0.0), 0u);
  EXPECT_EQ(clock.advance(0.103), 0u);
  EXPECT_EQ(clock.advance(0.197), 0u);
  EXPECT_EQ(clock.advance(0.5 + 0.01),
            2u);  // 3 intervals (0.0985 s, followed) plus 18 %: two missing samples
  EXPECT_DOUBLE_EQ(clock.step(), 0.51 - 0.197);
  // 1.27 intervals (of 0.102 s now): beyond the default 0.25, named with the rule.
  EXPECT_FALSE(clock.advance(0.51 + 0.13));
  EXPECT_NE(clock.problem().find("irregular sampling: time step 0.13 s is not a whole multiple of dt = "),
            std::string::npos)
      << clock.problem();
  EXPECT_NE(clock.problem().find("to within --time-jitter 0.25"), std::string::npos) << clock.problem();
  // Within a wider tolerance it is accepted.
  SampleClock wide(0.1, 0.35);
  EXPECT_EQ(wide.advance(0.0), 0u);
  EXPECT_EQ(wide.advance(0.13), 0u);
  // The tolerance's range.
  EXPECT_THROW(SampleClock(0.1, 0.5), std::invalid_argument);
  EXPECT_THROW(SampleClock(0.1, -0.01), std::invalid_argument);
  EXPECT_THROW(SampleClock(0.1, kNaN), std::invalid_argument);
  // A regular grid written in decimals gives the first step as the nominal dt, exactly (as the strict rule).
  SampleClock decimal(std::nullopt);
  for (int k = 0; k <= 100; ++k)
    ASSERT_TRUE(decimal.advance(std::stod(std::to_string(k / 10) + "." + std::to_string(k % 10))));
  EXPECT_EQ(*decimal.dt(), 0.1);
  EXPECT_EQ(decimal.stats().beyond_strict, 0u);
}

TEST(SampleClock, FollowsASlowDriftSoThatALateGapIsCountedInTheActualInterval) {
  // The interval grows linearly by 20 % over 10^4 samples, a gap of 100 samples near the end: in the actual
  // interval it is 99 missing samples, in the nominal one it would be ~119.
  SampleClock clock(0.1);
  double t = 0.0;
  const int n = 10000;
  for (int i = 0; i < n; ++i) {
    const double h = 0.1 * (1.0 + 0.2 * i / n);
    if (i == 9000) {
      t += 99.0 * h;
      const auto missing = clock.advance(t + h);
      ASSERT_TRUE(missing) << clock.problem();
      EXPECT_EQ(*missing, 99u);
    } else {
      ASSERT_TRUE(clock.advance(t + h)) << "stamp " << i << ": " << clock.problem();
    }
    t += h;
  }
  EXPECT_NEAR(clock.grid_dt(), 0.12, 0.12 * 1e-3);
  EXPECT_EQ(*clock.dt(), 0.1);  // the given dt stays the nominal one
  EXPECT_NEAR(clock.stats().max_drift, 0.2, 2e-3);
  // The strict rule, with its fixed dt, refuses the drift once it exceeds 1e-3 of a step.
  SampleClock strict(0.1, 0.0);
  t = 0.0;
  int accepted = 0;
  for (int i = 0; i < n; ++i, ++accepted) {
    t += 0.1 * (1.0 + 0.2 * i / n);
    if (!strict.advance(t)) break;
  }
  EXPECT_LT(accepted, n / 10);
}

TEST(Simulator, TimeJitterAndDtDriftMoveTheSampleTimesAndTheSamplesWithThem) {
  Scenario s = default_scenario();
  s.duration = 400.0;
  s.xi = 0.0;
  s.amplitude_deg = 0.01;  // nearly linear: a(t) = A sin(w0 t + phase) to ~A^2/16 relative in frequency
  s.time_jitter = 0.03;
  const SimulatedRecord r = simulate(s, 5);
  double sum_squares = 0.0;
  const double amplitude = s.amplitude_deg * 3600.0;
  double worst = 0.0;
  for (std::size_t i = 1; i < r.size(); ++i) {
    const double e = (r.t[i] - 0.1 * static_cast<double>(i)) / s.dt;
    sum_squares += e * e;
    ASSERT_GT(r.t[i], r.t[i - 1]);
    ASSERT_LE(std::abs(e), 4.0 * s.time_jitter + 1e-12);
    worst = std::max(worst, std::abs(r.alpha_zm_true[i] - amplitude * std::sin(s.omega0 * r.t[i] + s.phase)));
  }
  const double n = static_cast<double>(r.size() - 1);
  // chi-square bounds on the variance of 4000 normal stamp errors (the 4-std truncation removes 6e-5 of them).
  EXPECT_GE(sum_squares / (s.time_jitter * s.time_jitter), test::chi_square_quantile(n, -test::kZ));
  EXPECT_LE(sum_squares / (s.time_jitter * s.time_jitter), test::chi_square_quantile(n, test::kZ));
  // The samples are taken at the jittered times: the angle there, not at i dt (which is off by up to
  // w0 A 0.12 dt = 0.04").
  EXPECT_LE(worst, 1e-4 * amplitude) << worst;
  // dt_drift: the last interval is dt (1 + dt_drift).
  s.time_jitter = 0.0;
  s.dt_drift = 0.01;
  const SimulatedRecord d = simulate(s, 5);
  const std::size_t last = d.size() - 1;
  // t_i - t_{i-1} = dt (1 + dt_drift (i - 1/2) dt / duration) exactly for the quadratic t_i.
  EXPECT_NEAR((d.t[last] - d.t[last - 1]) / s.dt,
              1.0 + s.dt_drift * (static_cast<double>(last) - 0.5) * s.dt / s.duration, 1e-9);
  s.time_jitter = 0.2;
  EXPECT_THROW(s.validate(), std::invalid_argument);
}

// Monte Carlo: the default scenario (0.5 deg release, 1" noise, 600 s, w0 and xi known) with 3 % sample-time
// jitter, 100 runs. The filter given the actual steps (through Estimator::step(alpha, dt), the CLI's call, with
// the CLI's rule timed_interval) is consistent with its own std, which with Q = 0 is the CRLB of the linear model
// at the actual sample times: the sum of z^2 = (error / std)^2 of the final alpha_P over the runs within the
// two-sided 99.9 % chi-square bounds of N dof, and the sum of the NIS of every sample after the first 10 of a run
// within those of its count (white innovations). On the nominal grid the timing error is an extra noise
// w0 a(t) 0.003 s (0.54" at the release, against 1" of noise), which the innovations show: its NIS sum is beyond
// the upper bound. (Its alpha_P is barely worse: that error is nearly orthogonal to a constant.)
TEST(KalmanTimedStep, ReachesItsBoundOnJitteredStampsWhereTheNominalGridDoesNot) {
  const std::uint64_t seed = test::test_seed(100);
  ACCELID_SEED_TRACE(seed);
  Scenario s = default_scenario();
  s.time_jitter = 0.03;
  const int runs = 100;
  const OscillatorParameters p = s.assumed_parameters();
  double z2_actual = 0.0, z2_nominal = 0.0, mse_actual = 0.0, mse_nominal = 0.0, variance = 0.0;
  double nis_actual = 0.0, nis_nominal = 0.0;
  std::size_t nis_count = 0;
  for (int run = 0; run < runs; ++run) {
    const SimulatedRecord r = simulate(s, seed + static_cast<std::uint64_t>(run));
    auto actual = make_estimator<KalmanFilter>("kalman", p, KalmanFilter::Options{.sigma = s.sigma});
    auto nominal = make_estimator<KalmanFilter>("kalman", p, KalmanFilter::Options{.sigma = s.sigma});
    ASSERT_TRUE(actual->uses_sample_times());
    Estimate a, b;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const double h = i == 0 ? kNaN : timed_interval(r.t[i] - r.t[i - 1], 0, p.dt);
      a = std::isnan(h) ? actual->step(r.alpha[i]) : actual->step(r.alpha[i], h);
      b = nominal->step(r.alpha[i]);
      if (i >= 10) {
        nis_actual += a.nis;
        nis_nominal += b.nis;
        ++nis_count;
      }
    }
    const double truth = r.alpha_p_true.back();
    z2_actual += std::pow((a.alpha_p - truth) / a.alpha_p_std, 2);
    z2_nominal += std::pow((b.alpha_p - truth) / b.alpha_p_std, 2);
    mse_actual += std::pow(a.alpha_p - truth, 2) / runs;
    mse_nominal += std::pow(b.alpha_p - truth, 2) / runs;
    variance += a.alpha_p_std * a.alpha_p_std / runs;
  }
  const double lower = test::chi_square_quantile(runs, -test::kZ),
               upper = test::chi_square_quantile(runs, test::kZ);
  const auto count = static_cast<double>(nis_count);
  const double nis_lower = test::chi_square_quantile(count, -test::kZ) / count;
  const double nis_upper = test::chi_square_quantile(count, test::kZ) / count;
  std::printf(
      "3 %% jitter, %d runs: rms error of alpha_P: actual times %.4f\", nominal grid %.4f\", filter std "
      "(CRLB) %.4f\"; sum z^2 %.1f and %.1f (bounds %.1f, %.1f); mean NIS %.4f and %.4f (bounds %.4f, "
      "%.4f)\n",
      runs, std::sqrt(mse_actual), std::sqrt(mse_nominal), std::sqrt(variance), z2_actual, z2_nominal, lower,
      upper, nis_actual / count, nis_nominal / count, nis_lower, nis_upper);
  EXPECT_GE(z2_actual, lower);
  EXPECT_LE(z2_actual, upper);
  EXPECT_GE(nis_actual / count, nis_lower);
  EXPECT_LE(nis_actual / count, nis_upper);
  EXPECT_GT(nis_nominal / count, nis_upper);
}

TEST(EstimatorInterface, ATimedStepIsForwardedOnlyToEstimatorsThatHaveOne) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  auto kalman = make_estimator<KalmanFilter>("kalman", p, KalmanFilter::Options{.sigma = 1.0});
  auto lsq = make_estimator<SlidingLsq>("lsq", p, SlidingLsq::Options{.window = 126, .sigma = 1.0});
  EXPECT_TRUE(kalman->uses_sample_times());
  EXPECT_FALSE(lsq->uses_sample_times());
  // lsq ignores dt (the nominal grid): the same numbers with and without it.
  auto lsq2 = make_estimator<SlidingLsq>("lsq", p, SlidingLsq::Options{.window = 126, .sigma = 1.0});
  for (int i = 0; i < 300; ++i) {
    const double z = 100.0 + 1800.0 * std::cos(0.01 * i);
    const double x = lsq->step(z).alpha_p, y = lsq2->step(z, 0.13).alpha_p;
    ASSERT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << i;
  }
  // timed_interval: NaN for a step within 1e-9 of nominal, the split step otherwise.
  EXPECT_TRUE(std::isnan(timed_interval(0.30000000000000004 - 0.2, 0, 0.1)));
  EXPECT_TRUE(std::isnan(timed_interval(kNaN, 0, 0.1)));
  EXPECT_DOUBLE_EQ(timed_interval(0.33, 2, 0.1), 0.11);
}

// The self-calibrating estimator on the same jittered records (3 % of dt, --sigma given as the CLI passes it):
// given the actual steps, its innovations are not inflated (the mean NIS of the ok rows below the upper
// chi-square bound of their count; the lower side also holds the EKF's own w0, xi errors, so it is not tested)
// and its final alpha_P is consistent with its std; on the nominal grid the timing error raises the NIS of the
// same records (paired: the same noise, so even the small excess the finite memory leaves is seen). A timed
// step at the nominal dt is step(alpha), bit for bit.
TEST(AdaptiveTimedStep, FollowsTheActualStepsOfJitteredStamps) {
  const std::uint64_t seed = test::test_seed(200);
  ACCELID_SEED_TRACE(seed);
  Scenario s = default_scenario();
  s.time_jitter = 0.03;
  const int runs = 20;
  const OscillatorParameters p = s.assumed_parameters();
  AdaptiveEkf::Options options;
  options.noise_std = s.sigma;
  double z2_actual = 0.0, nis_actual = 0.0, nis_nominal = 0.0;
  std::size_t nis_count = 0;
  for (int run = 0; run < runs; ++run) {
    const SimulatedRecord r = simulate(s, seed + static_cast<std::uint64_t>(run));
    auto actual = make_estimator<AdaptiveEkf>("adaptive", p, options);
    AdaptiveEkf nominal(p, options), same(p, options), plain(p, options);
    ASSERT_TRUE(actual->uses_sample_times());
    Estimate a, b;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const double h = i == 0 ? kNaN : timed_interval(r.t[i] - r.t[i - 1], 0, p.dt);
      a = std::isnan(h) ? actual->step(r.alpha[i]) : actual->step(r.alpha[i], h);
      b = nominal.step(r.alpha[i]);
      if (run == 0) {
        const Estimate x = same.step(r.alpha[i], p.dt), y = plain.step(r.alpha[i]);
        ASSERT_TRUE(x.alpha_p == y.alpha_p || (std::isnan(x.alpha_p) && std::isnan(y.alpha_p))) << i;
      }
      if (a.status == Status::kOk && b.status == Status::kOk && std::isfinite(a.nis) &&
          std::isfinite(b.nis)) {
        nis_actual += a.nis;
        nis_nominal += b.nis;
        ++nis_count;
      }
    }
    z2_actual += std::pow((a.alpha_p - r.alpha_p_true.back()) / a.alpha_p_std, 2);
  }
  const auto count = static_cast<double>(nis_count);
  std::printf(
      "adaptive, 3 %% jitter, %d runs: sum z^2 of the final alpha_P %.1f (bounds %.1f, %.1f); mean NIS "
      "actual %.4f, nominal %.4f over %zu rows\n",
      runs, z2_actual, test::chi_square_quantile(runs, -test::kZ), test::chi_square_quantile(runs, test::kZ),
      nis_actual / count, nis_nominal / count, nis_count);
  EXPECT_LE(z2_actual, test::chi_square_quantile(runs, test::kZ));
  EXPECT_LE(nis_actual / count, test::chi_square_quantile(count, test::kZ) / count);
  EXPECT_LT(nis_actual, nis_nominal);
}

}  // namespace
}  // namespace accelid
