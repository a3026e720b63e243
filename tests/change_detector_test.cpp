// Tests of the adaptive estimator's change detector (change_detector.hpp): the plain CUSUM on white
// innovations (no false alarm, a step found within h / (delta - k) samples), the long-run variance ratio's
// effect on AR(1)-correlated innovations (false alarms without it, at most one per 1e5 samples with it), with
// f from the whiteness test and with f the detector identifies itself, that identification kept free of a
// change's transient (a second step is found as fast as the first), and the adaptive estimator's false
// detections on constant-alpha_P records with AR(1) noise, and the running-mean-NIS gate on its f.
#include "accelid/estimate/adaptive/change_detector.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/whiteness_test.hpp"
#include "accelid/simulate/scenario.hpp"
#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"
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

// The AR(1) innovations (as above) with f identified by the detector from the values it is fed: at
// most one false alarm per 1e5 samples, against hundreds of the plain CUSUM. White values: f stays 1 (the
// lower confidence bound stays below it), so the detector is the plain CUSUM, with no alarm.
TEST(ChangeDetector, ItsOwnIdentificationStopsFalseAlarmsOnAr1AndLeavesWhiteAlone) {
  const int n = 300000;
  for (const double tau : {0.0, 5.0, 20.0}) {
    const std::uint64_t seed = test::test_seed(static_cast<std::uint64_t>(700 + tau));
    ACCELID_SEED_TRACE(seed);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal;
    const double phi = tau > 0.0 ? std::exp(-0.1 / tau) : 0.0;
    ChangeDetector plain(kThreshold, kDrift, kClip), identified(kThreshold, kDrift, kClip);
    double ar = normal(rng);
    int plain_alarms = 0, alarms = 0, raised = 0;
    double ratio_sum = 0.0;
    for (int i = 0; i < n; ++i) {
      ar = phi * ar + std::sqrt(1.0 - phi * phi) * normal(rng);
      const double v = tau > 0.0 ? (ar + normal(rng)) / std::sqrt(2.0) : normal(rng);
      plain_alarms += plain.push(v, 1.0) ? 1 : 0;
      alarms += identified.push(v) ? 1 : 0;
      raised += identified.variance_ratio() > 1.0 ? 1 : 0;
      ratio_sum += identified.variance_ratio();
    }
    std::printf(
        "tau %g s: %d false alarms of the plain CUSUM, %d with the identified f in %d samples; mean f used "
        "%.1f, "
        "f_B at the end %.1f (true f %.1f)\n",
        tau, plain_alarms, alarms, n, ratio_sum / n, identified.identified_ratio(), 1.0 + phi / (1.0 - phi));
    EXPECT_LE(alarms, n / 100000);
    if (tau > 0.0) {
      EXPECT_GT(plain_alarms, 10) << "the case the identification is for";
      EXPECT_GT(ratio_sum / n, 5.0);
    } else {
      EXPECT_EQ(alarms, 0);
      // P(lower bound > 1) ~ P(z > 3) per row on white values, and rows are strongly correlated: a few %.
      EXPECT_LE(raised, n / 20);
    }
  }
}

// A change's transient must not reach the identification, else the next change is hidden. AR(1) innovations
// (tau 5 s); at sample 60000 and again at 120000 a step of 2.5 sqrt(f) stds of v that lasts until the alarm
// and then decays by 0.8 per sample (the filter settling). The CUSUM of w grows by ~2.5 - k = 2 per sample, so
// each is signalled after ~h / 2 = 25 samples (within 60: the correlated noise moves it by a few); the
// identified f after the first step stays within 10 % of that of a detector fed the same noise without steps.
TEST(ChangeDetector, AChangesTransientIsNotIdentifiedAndTheNextChangeIsFound) {
  const std::uint64_t seed = test::test_seed(801);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  const double phi = std::exp(-0.1 / 5.0);
  ChangeDetector stepped(kThreshold, kDrift, kClip), reference(kThreshold, kDrift, kClip);
  double ar = normal(rng);
  double level = 0.0, decay = 1.0;
  int step_at = -1, alarms = 0;
  std::vector<int> delays;
  double ratio_before = 0.0;
  for (int i = 0; i < 180000; ++i) {
    ar = phi * ar + std::sqrt(1.0 - phi * phi) * normal(rng);
    const double noise = (ar + normal(rng)) / std::sqrt(2.0);
    if (i == 60000 || i == 120000) {
      if (i == 60000) ratio_before = stepped.variance_ratio();
      level = 2.5 * std::sqrt(stepped.variance_ratio());
      decay = 1.0;
      step_at = i;
    }
    reference.push(noise);
    if (stepped.push(noise + level * decay)) {
      ++alarms;
      if (step_at >= 0) delays.push_back(i - step_at);
      step_at = -1;
      decay = 0.8;  // from now on the level decays: level * 0.8^j
    }
    if (decay < 1.0) level *= decay;
    if (i == 119999) {
      std::printf("f used before the first step %.1f, before the second %.1f (without steps %.1f)\n",
                  ratio_before, stepped.variance_ratio(), reference.variance_ratio());
      EXPECT_GT(ratio_before, 5.0);
      EXPECT_NEAR(stepped.variance_ratio(), reference.variance_ratio(), 0.1 * reference.variance_ratio());
    }
  }
  ASSERT_EQ(delays.size(), 2U) << alarms << " alarms";
  std::printf("steps signalled after %d and %d samples (%d alarms)\n", delays[0], delays[1], alarms);
  for (const int d : delays) {
    EXPECT_GE(d, 10);
    EXPECT_LE(d, 60);
  }
  EXPECT_EQ(alarms, 2);
}

// The estimator as `accelid estimate --method adaptive` runs it (defaults, only the first guesses given) on
// constant-alpha_P default records (600 s at 10 Hz) with AR(1) noise of 1" rms (tau 5 s and 20 s) on the 1"
// white noise: at most one false detection per 1e5 samples (the bound from the sample count, 20 records
// each; measured 0.14 and 0.28 per 1e5 on seeds 1-120, 36 per 1e5 with the plain CUSUM).
TEST(ChangeDetector, AdaptiveEkfOnAr1RecordsAtMostOneFalseDetectionPer1e5Samples) {
  const std::uint64_t seed = test::test_seed(1);
  ACCELID_SEED_TRACE(seed);
  for (const double tau : {5.0, 20.0}) {
    Scenario s = default_scenario();
    s.ar1_sigma = 1.0;
    s.ar1_tau = tau;
    long detections = 0, samples = 0;
    for (int r = 0; r < 20; ++r) {
      const SimulatedRecord record = simulate(s, seed + static_cast<std::uint64_t>(r));
      AdaptiveEkf ekf(s.assumed_parameters(), AdaptiveEkf::Options{});
      test::run(ekf, record.alpha);
      detections += ekf.changes_detected();
      samples += static_cast<long>(record.alpha.size());
    }
    std::printf("tau %g s: %ld false detections in %ld samples (%.2f per 1e5)\n", tau, detections, samples,
                1e5 * static_cast<double>(detections) / static_cast<double>(samples));
    EXPECT_LE(detections, samples / 100000);
  }
}

// AdaptiveEkf::kCorrelationGate, the running mean NIS below which the detector applies the identified f: on
// constant-alpha_P default records with 1" AR(1) sensor noise (5, 20, 40 s) it stays below the gate after the
// start-up (f applied: the sensor noise's correlation is what it corrects for), on the hard scenario's records
// (model error the filter absorbs: a resonant harmonic, drifting w0, forcing) it reaches the gate. A gate below
// the first or above the second fails.
TEST(ChangeDetector, AdaptiveEkfCorrelationGateSeparatesNoiseFromModelError) {
  const std::uint64_t seed = test::test_seed(1);
  ACCELID_SEED_TRACE(seed);
  const auto largest_scale = [](const Scenario& s, std::uint64_t record_seed) {
    const SimulatedRecord record = simulate(s, record_seed);
    AdaptiveEkf ekf(s.assumed_parameters(), AdaptiveEkf::Options{});
    double largest = 0.0;
    for (std::size_t i = 0; i < record.size(); ++i) {
      ekf.step(record.alpha[i]);
      if (static_cast<double>(i) * s.dt >= 200.0) largest = std::max(largest, ekf.innovation_scale());
    }
    return largest;
  };
  for (const double tau : {5.0, 20.0, 40.0}) {
    Scenario s = default_scenario();
    s.ar1_sigma = 1.0;
    s.ar1_tau = tau;
    for (std::uint64_t r = 0; r < 3; ++r) {
      const double largest = largest_scale(s, seed + r);
      std::printf("AR(1) tau %g s, seed %llu: largest running mean NIS %.3f\n", tau,
                  static_cast<unsigned long long>(seed + r), largest);
      EXPECT_LT(largest, AdaptiveEkf::kCorrelationGate);
    }
  }
  for (std::uint64_t r = 0; r < 3; ++r) {
    const double largest = largest_scale(hard_scenario(), seed + r);
    std::printf("hard, seed %llu: largest running mean NIS %.3f\n", static_cast<unsigned long long>(seed + r),
                largest);
    EXPECT_GE(largest, AdaptiveEkf::kCorrelationGate);
  }
}

}  // namespace
}  // namespace accelid::adaptive
