// Tests of the noise model (noise_model.hpp): its closed forms (the moment identification of a white-plus-AR(1)
// sequence, the prewhitening), its identification of a simulated AR(1) against the closed form (bounds from the
// trial count), and auto's choice of white on white values, bit for bit.
#include "accelid/estimate/noise_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include "accelid/estimate/consistency_monitor.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

// u = w + a: white of variance 1 - lambda plus an AR(1) of coefficient phi and variance lambda (unit total).
std::vector<double> white_plus_ar1(double phi, double lambda, int n, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  std::vector<double> u(static_cast<std::size_t>(n));
  double a = std::sqrt(lambda) * normal(rng);  // stationary start
  for (double& x : u) {
    a = phi * a + std::sqrt(lambda * (1.0 - phi * phi)) * normal(rng);
    x = std::sqrt(1.0 - lambda) * normal(rng) + a;
  }
  return u;
}

TEST(NoiseModel, ParsesItsNames) {
  EXPECT_EQ(parse_noise_model("white"), NoiseModelKind::kWhite);
  EXPECT_EQ(parse_noise_model("ar1"), NoiseModelKind::kAr1);
  EXPECT_EQ(parse_noise_model("auto"), NoiseModelKind::kAuto);
  for (auto k : {NoiseModelKind::kWhite, NoiseModelKind::kAr1, NoiseModelKind::kAuto})
    EXPECT_EQ(parse_noise_model(to_string(k)), k);
  EXPECT_THROW(parse_noise_model("ar2"), std::invalid_argument);
  const ConsistencyOptions bad{.noise_model = static_cast<NoiseModelKind>(7)};
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

// r_1 = lambda phi and f = 1 + 2 lambda phi / (1 - phi) give phi and lambda back; the prewhitening's MA(1)
// coefficient solves theta / (1 + theta^2) = g1 / g0.
TEST(NoiseModel, MomentsGiveTheParametersBack) {
  for (const double phi : {0.5, 0.9, 0.98, 0.995}) {
    for (const double lambda : {0.2, 0.5, 1.0}) {
      const double r1 = lambda * phi;
      const double f = 1.0 + 2.0 * lambda * phi / (1.0 - phi);
      const NoiseParameters m = NoiseModel::from_moments(r1, f);
      EXPECT_NEAR(m.phi, phi, 1e-9) << phi << " " << lambda;
      EXPECT_NEAR(m.lambda, lambda, 1e-9) << phi << " " << lambda;
      EXPECT_DOUBLE_EQ(m.variance_ratio, f);
      const double g0 = (1 - lambda) * (1 + phi * phi) + lambda * (1 - phi * phi);
      const double g1 = -phi * (1 - lambda);
      EXPECT_NEAR(m.theta / (1 + m.theta * m.theta), g1 / g0, 1e-12);
      EXPECT_LE(std::abs(m.theta), 1.0);
    }
  }
  const NoiseParameters white = NoiseModel::from_moments(-0.1, 3.0);
  EXPECT_EQ(white.phi, 0.0);
  EXPECT_EQ(white.theta, 0.0);
  EXPECT_EQ(white.scale, 1.0);
  EXPECT_EQ(white.variance_ratio, 1.0);
}

// With the true parameters the whitened values of a white-plus-AR(1) sequence are white N(0, 1): their variance
// and lag-1, lag-10 autocorrelations within 4 standard errors (sqrt(2 / n), 1 / sqrt(n)).
TEST(NoiseModel, PrewhiteningWithTheTrueModelIsWhite) {
  const std::uint64_t seed = test::test_seed(2711);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const int n = 200000;
  for (const double phi : {0.9, 0.98}) {
    const double lambda = 0.5;
    const NoiseParameters m = NoiseModel::from_moments(lambda * phi, 1.0 + 2.0 * lambda * phi / (1.0 - phi));
    const std::vector<double> u = white_plus_ar1(phi, lambda, n, rng);
    Whitener whitener;
    std::vector<double> v;
    for (double x : u) v.push_back(whitener.push(x, m));
    double c0 = 0, c1 = 0, c10 = 0;
    for (int i = 100; i < n; ++i) {  // after the filter's start-up
      c0 += v[i] * v[i];
      c1 += v[i] * v[i - 1];
      c10 += v[i] * v[i - 10];
    }
    const double count = n - 100;
    std::printf("phi %.2f: var(v) %.4f r1 %.4f r10 %.4f\n", phi, c0 / count, c1 / c0, c10 / c0);
    EXPECT_NEAR(c0 / count, 1.0, 4.0 * std::sqrt(2.0 / count));
    EXPECT_NEAR(c1 / c0, 0.0, 4.0 / std::sqrt(count));
    EXPECT_NEAR(c10 / c0, 0.0, 4.0 / std::sqrt(count));
  }
}

// The identification of a simulated AR(1) (lambda = 1, phi = 0.9, 0.98: 10 and 50 samples of correlation time)
// against the closed form. The engine's r_k are sums over the N - k pairs of the window divided by the sum over
// its N values, so E r_k = phi^k (N - k) / N; the expected f is the lag set's trapezoid over those, and the
// expected identified phi is 1 - 2 r_1 / (f - 1) of them. The mean over the trials must lie within 4 standard
// errors of the trials (plus 1 % for the ratio's bias) of it.
TEST(NoiseModel, IdentifiesASimulatedAr1) {
  const std::uint64_t seed = test::test_seed(2712);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const int period = 628;
  const int trials = 40;
  for (const double phi : {0.9, 0.98}) {
    NoiseModel model(NoiseModelKind::kAr1, 1e-4, period);
    const int window = model.engine().window();
    const std::vector<int>& lags = model.engine().lags();
    const auto expected_r = [&](int k) { return std::pow(phi, k) * (window - k) / window; };
    double sum = expected_r(1);
    for (std::size_t j = 1; j < lags.size(); ++j)
      sum += 0.5 * (expected_r(lags[j - 1]) + expected_r(lags[j])) * (lags[j] - lags[j - 1]);
    const double f_expected = 1.0 + 2.0 * sum;
    const double phi_expected = 1.0 - 2.0 * expected_r(1) / (f_expected - 1.0);
    double mean = 0, mean_sq = 0, mean_f = 0;
    for (int t = 0; t < trials; ++t) {
      model.reset();
      for (double x : white_plus_ar1(phi, 1.0, 2 * window, rng)) model.push(x);
      ASSERT_TRUE(model.active());
      mean += model.parameters().phi / trials;
      mean_sq += model.parameters().phi * model.parameters().phi / trials;
      mean_f += model.parameters().variance_ratio / trials;
    }
    const double se = std::sqrt((mean_sq - mean * mean) / (trials - 1));
    std::printf(
        "phi %.3f: identified %.5f +- %.5f (closed form %.5f), f %.2f (closed form %.2f, infinite "
        "window %.2f)\n",
        phi, mean, se, phi_expected, mean_f, f_expected, (1 + phi) / (1 - phi));
    EXPECT_NEAR(mean, phi_expected, 4.0 * se + 0.01 * (1.0 - phi_expected));
  }
}

// auto on a coloured record stays on once on (noise_model.hpp, "When the model is in use"): white plus an AR(1)
// of 200 samples' correlation time (tau 20 s at 10 Hz, half the variance), the default element's period. The
// Ljung-Box statistic of the window dips below its threshold and the window's identification looks implausible
// now and then; with the model off there, a row would get the white std, sqrt(s^2 f) ~ 14x too small. Every
// row after the first one in use keeps a factor of at least sqrt(s^2) (s^2 the window's mean square).
TEST(NoiseModel, AutoStaysOnOverACorrelatedRecord) {
  const std::uint64_t seed = test::test_seed(2714);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const double phi = std::exp(-1.0 / 200.0);
  long off_after_on = 0, rows = 0;
  for (int trial = 0; trial < 4; ++trial) {
    NoiseModel model(NoiseModelKind::kAuto, 0.5e-4, 628);
    bool on = false;
    for (double x : white_plus_ar1(phi, 0.5, 6000, rng)) {
      model.push(x);
      on = on || model.active();
      if (!on) continue;
      ++rows;
      off_after_on += !model.active() || !(model.std_factor() > 1.0);
    }
    EXPECT_TRUE(on) << trial;
  }
  std::printf("auto on white plus AR(1), 4 records: off on %ld of %ld rows after the first in use\n",
              off_after_on, rows);
  EXPECT_EQ(off_after_on, 0);
}

// auto on white values: the model is in use only on the rows the whiteness test alone would flag (expected
// share alarm_rate, runs of up to a window: Chebyshev bound), and there the whitened value is the value itself.
TEST(NoiseModel, AutoKeepsWhiteValuesBitForBit) {
  const std::uint64_t seed = test::test_seed(2713);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  const double rate = 1e-3;
  NoiseModel model(NoiseModelKind::kAuto, rate, 100);
  const int n = 200000;
  long active = 0, changed = 0;
  for (int i = 0; i < n; ++i) {
    const double u = normal(rng);
    const double v = model.push(u);
    active += model.active();
    changed += !model.active() && v != u;
    if (!model.active()) EXPECT_EQ(model.std_factor(), 1.0);
  }
  const double share = static_cast<double>(active) / n;
  const double bound = rate + 4.0 * std::sqrt(rate * (2.0 * model.engine().window() - 1) / n);
  std::printf("auto on white values: in use on %.2e of them (bound %.2e)\n", share, bound);
  EXPECT_EQ(changed, 0);
  EXPECT_LE(share, bound);
  // Off by name: white never identifies.
  NoiseModel white(NoiseModelKind::kWhite, rate, 100);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(white.push(0.9), 0.9);
  EXPECT_FALSE(white.active());
}

}  // namespace
}  // namespace accelid
