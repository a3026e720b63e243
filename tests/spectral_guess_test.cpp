// The spectral first guess (estimate/kernels/spectral_guess.hpp): the rate of a damped sinusoid in noise to
// a fraction of a zero-padded bin, with no guess given; no oscillation in noise alone; a window too short.
#include "accelid/estimate/kernels/spectral_guess.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace accelid {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

struct Signal {
  double rate = 1.0, xi = 0.0, amplitude = 1.0, noise = 0.0, level = 0.0, drift = 0.0, phase = 0.3;
};

std::vector<double> make(const Signal& s, std::size_t n, double dt, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    x[k] = s.level + s.drift * t + s.amplitude * std::exp(-s.xi * t) * std::sin(s.rate * t + s.phase) +
        s.noise * normal(rng);
  }
  return x;
}

// The zero-padded bin of the estimator: 2 pi / (size dt), size the power of two >= 4 n.
double padded_bin(std::size_t n, double dt) {
  std::size_t size = 1;
  while (size < 4 * n) size <<= 1;
  return kTwoPi / (static_cast<double>(size) * dt);
}

TEST(SpectralGuess, FindsTheRateOfADampedSinusoidWithoutAGuess) {
  // Rates from 5 to 40 periods in the window, damped and not, with a level and a drift (a hand's ramp).
  const double dt = 0.1;
  const std::size_t n = 3000;
  for (const double periods : {5.0, 9.3, 17.7, 40.2}) {
    for (const double xi_per_rate : {0.0, 0.01}) {
      Signal s;
      s.rate = kTwoPi * periods / (static_cast<double>(n) * dt);
      s.xi = xi_per_rate * s.rate;
      s.amplitude = 1800.0;
      s.noise = 1.0;
      s.level = 100.0;
      s.drift = 0.5;
      const unsigned seed = 11;
      const SpectralGuess g = spectral_guess(make(s, n, dt, seed), dt);
      std::printf(
          "periods %.1f, xi/rate %.2f (seed %u): rate %.6f (true %.6f), xi %.5f (true %.5f), A %.1f\n",
          periods, xi_per_rate, seed, g.rate, s.rate, g.xi, s.xi, g.amplitude);
      ASSERT_TRUE(g.ok()) << describe(g);
      // Gaussian interpolation of the Hann peak: within a tenth of a padded bin (its bias is ~1 %).
      EXPECT_LT(std::abs(g.rate - s.rate), 0.1 * padded_bin(n, dt)) << describe(g);
      EXPECT_NEAR(g.periods, periods, 0.1);
      EXPECT_GT(g.peak_ratio, 1e6);
      // The noise from third differences: its relative std is about 1.1 / sqrt(n) for the MAD.
      EXPECT_NEAR(g.noise_std, s.noise, 6.0 * 1.1 / std::sqrt(static_cast<double>(n)) * s.noise);
      if (xi_per_rate == 0.0) {
        // The Hann window's scalloping is zero at the interpolated peak only to second order: 2 %.
        EXPECT_NEAR(g.amplitude, s.amplitude, 0.02 * s.amplitude);
        EXPECT_LT(g.xi, 1e-3 * s.rate);
      } else {
        // The log ratio of the halves' amplitudes: the decay is exact for a damped sinusoid up to leakage.
        EXPECT_NEAR(g.xi, s.xi, 0.2 * s.xi);
      }
      EXPECT_NEAR(g.omega0, std::hypot(g.rate, g.xi), 1e-12);
    }
  }
}

TEST(SpectralGuess, NoiseAloneIsNoOscillation) {
  // The threshold ln(m) + 10 on m independent exponential bins: false-alarm probability e^-10 per record.
  const double dt = 0.1;
  int found = 0;
  const int runs = 20;
  for (int seed = 1; seed <= runs; ++seed) {
    Signal s;
    s.amplitude = 0.0;
    s.noise = 1.0;
    s.level = 3.0;
    const SpectralGuess g = spectral_guess(make(s, 2048, dt, static_cast<unsigned>(seed)), dt);
    if (g.status != Status::kRankDeficient) ++found;
  }
  std::printf("noise alone: %d of %d records (seeds 1-%d) called an oscillation\n", found, runs, runs);
  EXPECT_EQ(found, 0);
}

TEST(SpectralGuess, AWindowOfTooFewPeriodsAsksForMore) {
  const double dt = 0.1;
  Signal s;
  s.rate = kTwoPi * 1.5 / (1000.0 * dt);  // 1.5 periods in 1000 samples
  s.amplitude = 100.0;
  s.noise = 0.1;
  const SpectralGuess short_window = spectral_guess(make(s, 1000, dt, 3), dt);
  EXPECT_EQ(short_window.status, Status::kWarmup) << describe(short_window);
  // The same swing over a window of 6 periods is found.
  const SpectralGuess long_window = spectral_guess(make(s, 4000, dt, 3), dt);
  ASSERT_TRUE(long_window.ok()) << describe(long_window);
  EXPECT_LT(std::abs(long_window.rate - s.rate), 0.1 * padded_bin(4000, dt));
  // Fewer than 16 finite samples, and gaps, do not break it.
  std::vector<double> few(10, 1.0);
  EXPECT_EQ(spectral_guess(few, dt).status, Status::kWarmup);
  std::vector<double> gappy = make(s, 4000, dt, 4);
  for (std::size_t k = 0; k < gappy.size(); k += 7) gappy[k] = kNaN;
  const SpectralGuess g = spectral_guess(gappy, dt);
  ASSERT_TRUE(g.ok()) << describe(g);
  EXPECT_LT(std::abs(g.rate - s.rate), 0.5 * padded_bin(4000, dt));
}

TEST(SpectralGuess, OptionsAreValidated) {
  EXPECT_THROW(SpectralGuessOptions{.min_periods = 0.5}.validate(), std::invalid_argument);
  EXPECT_THROW(SpectralGuessOptions{.min_peak_ratio = -1.0}.validate(), std::invalid_argument);
  EXPECT_NO_THROW(SpectralGuessOptions{}.validate());
}

}  // namespace
}  // namespace accelid
