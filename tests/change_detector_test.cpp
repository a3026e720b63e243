// Tests of the adaptive estimator's change detector (change_detector.hpp): the plain CUSUM on white
// innovations (no false alarm, a step found within h / (delta - k) samples), and the noise model's effect on
// AR(1)-correlated innovations (false alarms without it, at most one per 1e5 samples with it), with f from the
// whiteness test fed the same values, as the estimator does.
#include "accelid/estimate/adaptive/change_detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "accelid/estimate/whiteness_test.hpp"
#include "test_util.hpp"

namespace accelid::adaptive {
namespace {

constexpr double kThreshold = 50.0, kDrift = 0.5, kClip = 10.0;

TEST(ChangeDetector, WhiteInnovationsGiveNoAlarmAndAStepIsFoundInTime) {
  const std::uint64_t seed = test::test_seed(501);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  ChangeDetector detector(kThreshold, kDrift, kClip);
  // Mean time between false alarms ~e^{2k(h + 1.166)} / (2 k^2) = 1e22 samples: none in 1e6.
  int alarms = 0;
  for (int i = 0; i < 1000000; ++i) alarms += detector.push(normal(rng), 1.0) ? 1 : 0;
  EXPECT_EQ(alarms, 0);
  // A shift of delta = 2 stds: the sum grows by delta - k = 1.5 per sample, alarm after ~h / 1.5 = 33 samples
  // (noise: sd sqrt(33) ~ 6 samples of it); the reported shift is the mean since the sum left 0.
  detector.reset();
  int at = -1;
  for (int i = 0; i < 1000 && at < 0; ++i)
    if (detector.push(2.0 + normal(rng), 1.0)) at = i;
  EXPECT_GE(at, 20);
  EXPECT_LE(at, 50);
  EXPECT_NEAR(detector.shift(), 2.0, 5.0 / std::sqrt(20.0));
  // Downwards the same, with a negative shift.
  detector.reset();
  at = -1;
  for (int i = 0; i < 1000 && at < 0; ++i)
    if (detector.push(-2.0 + normal(rng), 1.0)) at = i;
  EXPECT_GE(at, 20);
  EXPECT_LE(at, 50);
  EXPECT_NEAR(detector.shift(), -2.0, 5.0 / std::sqrt(20.0));
}

// The coloured noise, AR(1) of 1" with tau 5 s and 20 s on 1" white at dt = 0.1 s, normalised:
// without the noise model the CUSUM fires every few thousand samples; with f from the whiteness test it stays
// at most at one false alarm per 1e5 samples (the target; none expected at the white-noise rate).
TEST(ChangeDetector, TheNoiseModelStopsFalseAlarmsOnAr1Innovations) {
  const int n = 300000;
  for (const double tau : {5.0, 20.0}) {
    const std::uint64_t seed = test::test_seed(static_cast<std::uint64_t>(600 + tau));
    ACCELID_SEED_TRACE(seed);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal;
    const double phi = std::exp(-0.1 / tau);
    WhitenessTest whiteness(5e-5, 628);
    ChangeDetector plain(kThreshold, kDrift, kClip), modelled(kThreshold, kDrift, kClip);
    double ar = normal(rng);
    int plain_alarms = 0, modelled_alarms = 0;
    double ratio_sum = 0.0;
    for (int i = 0; i < n; ++i) {
      ar = phi * ar + std::sqrt(1.0 - phi * phi) * normal(rng);
      const double v = (ar + normal(rng)) / std::sqrt(2.0);
      plain_alarms += plain.push(v, 1.0) ? 1 : 0;
      modelled_alarms += modelled.push(v, whiteness.variance_ratio()) ? 1 : 0;
      whiteness.push(v);
      ratio_sum += whiteness.variance_ratio();
    }
    // The true ratio 1 + 2 sum_k 0.5 phi^k = 1 + phi / (1 - phi).
    std::printf(
        "tau %g s: %d false alarms without the noise model, %d with it in %d samples; mean f %.1f "
        "(true %.1f)\n",
        tau, plain_alarms, modelled_alarms, n, ratio_sum / n, 1.0 + phi / (1.0 - phi));
    EXPECT_GT(plain_alarms, 10) << "the case the noise model is for";
    EXPECT_LE(modelled_alarms, n / 100000);
  }
}

}  // namespace
}  // namespace accelid::adaptive
