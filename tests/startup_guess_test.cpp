// The start-up's first guess (pipeline/startup_guess.hpp): once the data show the swing, the start is the
// data's whatever --omega0 says (the same first guess from every --omega0, a warning only for a far one), and
// the start-up window holds startup_periods periods of the swing the data show, which a large swing makes
// slower than w0 (the period of equation (1) is 4 K(sin(A / 2)) / w0).
#include "accelid/pipeline/startup_guess.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <vector>

#include "accelid/simulate/simulator.hpp"

namespace accelid {
namespace {

struct Started {
  std::pair<double, double> guess;
  std::vector<std::string> warning_keys;
  double window_periods = 0.0;
  SpectralGuess found;
};

// The pipeline's use: prefixes handed over as rows arrive until observe() decides, then first_guess().
Started start(const SimulatedRecord& record, double dt, std::optional<double> omega0, double xi = 0.005) {
  StartupGuess startup(omega0, xi, std::nullopt);
  const std::span<const double> alpha(record.alpha);
  std::size_t n = 1;
  while (!startup.observe(alpha.first(n), dt, n == alpha.size())) n = std::min(alpha.size(), 2 * n);
  RunChecks checks(RunCheckSettings{.method = "adaptive", .units = "arcsec", .adaptive = true});
  Started s;
  s.guess = startup.first_guess(checks, radians_per_unit(AngleUnit::kArcsec));
  s.warning_keys = checks.warning_keys();
  s.window_periods = startup.window_periods(2.0);
  s.found = startup.found();
  return s;
}

TEST(StartupGuess, EveryGivenOmega0StartsFromTheData) {
  const Scenario scenario = default_scenario();  // w0 0.1 rad/s, 0.5 deg, 600 s
  const unsigned seed = 11;
  std::printf("seed = %u\n", seed);
  const SimulatedRecord record = simulate(scenario, seed);
  const Started none = start(record, scenario.dt, std::nullopt);
  ASSERT_TRUE(none.found.ok());
  // The periodogram's w0 on >= 4 periods: within 1 % of the truth (a fraction of a bin; spectral_guess_test).
  EXPECT_NEAR(none.guess.first, scenario.omega0, 0.01 * scenario.omega0);
  for (const double factor : {0.5, 0.9, 1.0, 1.1, 2.0}) {
    const Started given = start(record, scenario.dt, factor * scenario.omega0);
    EXPECT_EQ(given.guess, none.guess) << factor;  // bit for bit: the same start
    EXPECT_EQ(given.window_periods, none.window_periods) << factor;
    const bool far = factor < 1.0 / StartupGuess::kFarRatio || factor > StartupGuess::kFarRatio;
    EXPECT_EQ(std::count(given.warning_keys.begin(), given.warning_keys.end(), "first-guess"), far ? 1 : 0)
        << factor;
  }
}

TEST(StartupGuess, TheWindowHoldsPeriodsOfTheSwingTheDataShow) {
  Scenario scenario = default_scenario();
  scenario.xi = 5e-4;  // a slow decay: the amplitude stays near its release value over the held rows
  scenario.phase = 0.5 * std::numbers::pi;  // released at rest: the swing's amplitude is amplitude_deg
  const unsigned seed = 12;
  std::printf("seed = %u\n", seed);
  for (const double amplitude_deg : {0.5, 45.0, 90.0}) {
    scenario.amplitude_deg = amplitude_deg;
    const Started s = start(simulate(scenario, seed), scenario.dt, std::nullopt, scenario.xi);
    ASSERT_TRUE(s.found.ok()) << amplitude_deg;
    // The window the estimator builds (startup_periods periods of the first guess's damped rate), in s,
    // against 2 periods of the swing, 2 x 4 K(sin(A / 2)) / w0 (equation (1)), at the amplitude A of the held
    // rows: between the release amplitude and the one at their end (decay e^{-xi t}).
    const auto [w0, xi] = s.guess;
    const double window_s = s.window_periods * 2.0 * std::numbers::pi / std::sqrt(w0 * w0 - xi * xi);
    const double a0 = amplitude_deg * std::numbers::pi / 180.0;
    const double a1 = a0 * std::exp(-scenario.xi * static_cast<double>(s.found.samples) * scenario.dt);
    const auto two_periods = [&](double a) {
      return 2.0 * 4.0 * std::comp_ellint_1(std::sin(0.5 * a)) / scenario.omega0;
    };
    std::printf("A = %g deg: window %.2f s, 2 periods of the swing %.2f-%.2f s (of w0: %.2f s)\n",
                amplitude_deg, window_s, two_periods(a1), two_periods(a0), two_periods(0.0));
    // The band widened by the periodogram's rate error (a fraction of a bin: 1e-3 here).
    EXPECT_GE(window_s, two_periods(a1) * (1.0 - 1e-3)) << amplitude_deg;
    EXPECT_LE(window_s, two_periods(a0) * (1.0 + 1e-3)) << amplitude_deg;
  }
}

}  // namespace
}  // namespace accelid
