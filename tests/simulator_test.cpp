#include "accelid/simulate/simulator.hpp"

#include <gtest/gtest.h>

#include <boost/math/special_functions/ellint_1.hpp>
#include <cmath>
#include <numbers>
#include <numeric>

#include "test_util.hpp"

namespace accelid {
namespace {

constexpr double kArcsec = std::numbers::pi / 648000.0;

// A quiet scenario: only the oscillation, no noise, in radians so the comparison is direct.
Scenario quiet(double amplitude_deg) {
  Scenario s;
  s.units = AngleUnit::kRad;
  s.alpha_p = 0.0;
  s.sigma = 0.0;
  s.amplitude_deg = amplitude_deg;
  return s;
}

// Closed-form damped solution of the linearised (1): a = e^{-xi t}(a0 cos wt + (a0' + xi a0)/w sin wt).
TEST(Simulator, SmallAmplitudeMatchesClosedFormDampedSolution) {
  // A = 2e-5 deg: the sin(a) nonlinearity shifts the frequency by A^2/16 ~ 7.6e-12 relative, i.e. a phase
  // error of < 5e-10 rad over 600 s (60 rad of phase), below the 1e-9 asked.
  Scenario s = quiet(2e-5);
  const SimulatedRecord r = simulate(s, 1);
  const double amplitude = s.amplitude_deg * std::numbers::pi / 180.0;
  const double a0 = amplitude * std::sin(s.phase), v0 = amplitude * s.omega0 * std::cos(s.phase);
  const double w = std::sqrt(s.omega0 * s.omega0 - s.xi * s.xi);
  double worst = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double t = r.t[i];
    const double exact =
        std::exp(-s.xi * t) * (a0 * std::cos(w * t) + (v0 + s.xi * a0) / w * std::sin(w * t));
    worst = std::max(worst, std::abs(r.alpha_zm_true[i] - exact) / amplitude);
    ASSERT_DOUBLE_EQ(r.alpha[i],
                     r.alpha_zm_true[i]);  // no noise, alpha_P = 0: the reading is the oscillation
  }
  EXPECT_LE(worst, 1e-9);
  EXPECT_EQ(r.size(), 6001u);
}

// Released from rest at A (phase = pi/2), the exact period of a'' + w0^2 sin a = 0 is 4 K(sin(A/2)) / w0.
TEST(Simulator, LargeAmplitudePeriodMatchesEllipticIntegral) {
  Scenario s = quiet(60.0);
  s.xi = 0.0;
  s.assumed_xi = 0.0;
  s.omega0 = 1.0;
  s.assumed_omega0 = 1.0;
  s.phase = std::numbers::pi / 2.0;
  s.dt = 0.01;
  s.duration = 80.0;
  const SimulatedRecord r = simulate(s, 1);
  const double amplitude = std::numbers::pi / 3.0;
  const double exact = 4.0 * boost::math::ellint_1(std::sin(amplitude / 2.0)) / s.omega0;

  // Downward zero crossings, located by cubic Lagrange interpolation through the 4 samples around them.
  // At a crossing a'' = -w0^2 sin(0) = 0, so a is locally linear plus a cubic; the interpolation error is
  // ~ dt^4 |a''''| / 24 ~ 4e-10 rad, i.e. ~4e-10 s on a slope of ~1 rad/s: far below 1e-8 of T ~ 6.7 s.
  std::vector<double> crossings;
  for (std::size_t i = 1; i + 2 < r.size(); ++i) {
    if (r.alpha_zm_true[i] > 0.0 && r.alpha_zm_true[i + 1] <= 0.0) {
      const double t0 = r.t[i - 1];
      const std::array<double, 4> y{r.alpha_zm_true[i - 1], r.alpha_zm_true[i], r.alpha_zm_true[i + 1],
                                    r.alpha_zm_true[i + 2]};
      auto lagrange = [&](double x) {  // x in units of dt from t0
        double sum = 0.0;
        for (int j = 0; j < 4; ++j) {
          double term = y[j];
          for (int m = 0; m < 4; ++m)
            if (m != j) term *= (x - m) / static_cast<double>(j - m);
          sum += term;
        }
        return sum;
      };
      double lo = 1.0, hi = 2.0;  // bisection to machine precision
      for (int k = 0; k < 60; ++k) {
        const double mid = 0.5 * (lo + hi);
        (lagrange(mid) > 0.0 ? lo : hi) = mid;
      }
      crossings.push_back(t0 + 0.5 * (lo + hi) * s.dt);
    }
  }
  ASSERT_GE(crossings.size(), 10u);
  const double measured = (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
  EXPECT_LE(std::abs(measured / exact - 1.0), 1e-8) << "measured " << measured << " exact " << exact;
  // and the swing keeps its amplitude (no damping): the maximum equals A.
  const double peak = *std::max_element(r.alpha_zm_true.begin(), r.alpha_zm_true.end());
  EXPECT_NEAR(peak, amplitude, 1e-3 * amplitude);  // sampled peak: within dt^2 w^2 / 2 of A
}

// Near the unstable equilibrium: a'' + 2 xi a' - w0^2 a = 0, a = e^{-xi t}(a0 cosh nu t + (a0'+xi a0)/nu sinh nu t).
TEST(Simulator, UnstableGrowthMatchesHyperbolicSolution) {
  Scenario s = quiet(1e-6);  // grows by e^{(nu - xi) 50} ~ 116 in 50 s: still ~1e-4 deg, nonlinearity < 1e-12
  s.equilibrium = Equilibrium::kUnstable;
  s.duration = 50.0;
  const SimulatedRecord r = simulate(s, 1);
  const double amplitude = s.amplitude_deg * std::numbers::pi / 180.0;
  const double a0 = amplitude * std::sin(s.phase), v0 = amplitude * s.omega0 * std::cos(s.phase);
  const double nu = std::sqrt(s.omega0 * s.omega0 + s.xi * s.xi);
  double worst = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double t = r.t[i];
    const double exact =
        std::exp(-s.xi * t) * (a0 * std::cosh(nu * t) + (v0 + s.xi * a0) / nu * std::sinh(nu * t));
    worst = std::max(worst, std::abs(r.alpha_zm_true[i] / exact - 1.0));
  }
  EXPECT_LE(worst, 1e-9);
}

TEST(Simulator, AmplitudeConventionRoundTrips) {
  // At t = 0: a = A sin(phase), a' = A w0 cos(phase) (scenario.hpp), and alpha_S = a, alpha_C = (a' + xi a)/w.
  Scenario s = quiet(0.5);
  const SimulatedRecord r = simulate(s, 1);
  const double amplitude = s.amplitude_deg * std::numbers::pi / 180.0;
  const double w = std::sqrt(s.omega0 * s.omega0 - s.xi * s.xi);
  EXPECT_NEAR(r.alpha_s_true[0], amplitude * std::sin(s.phase), 1e-15);
  EXPECT_NEAR(r.alpha_c_true[0], (amplitude * s.omega0 * std::cos(s.phase) + s.xi * r.alpha_s_true[0]) / w,
              1e-15);
}

// White noise: sample mean within 5 sd of 0 (sd = sigma/sqrt(N)); sample variance within 5 sd of sigma^2
// (sd of the variance estimate = sigma^2 sqrt(2/(N-1)) for Gaussian noise). Five sigma: a false alarm
// once in ~1.7 million runs.
TEST(Simulator, WhiteNoiseMeanAndVariance) {
  const std::uint64_t seed = test::test_seed(7);
  ACCELID_SEED_TRACE(seed);
  Scenario s = quiet(0.0);
  s.units = AngleUnit::kArcsec;
  s.sigma = 2.0;
  s.duration = 4000.0;  // 40001 samples
  const SimulatedRecord r = simulate(s, seed);
  const double n = static_cast<double>(r.size());
  const double mean = std::accumulate(r.noise_true.begin(), r.noise_true.end(), 0.0) / n;
  double var = 0.0;
  for (double x : r.noise_true) var += (x - mean) * (x - mean);
  var /= n - 1.0;
  EXPECT_LE(std::abs(mean), 5.0 * s.sigma / std::sqrt(n));
  EXPECT_LE(std::abs(var - s.sigma * s.sigma), 5.0 * s.sigma * s.sigma * std::sqrt(2.0 / (n - 1.0)));
}

// AR(1): x_{i+1} = phi x_i + e, phi = exp(-dt/tau). Lag-1 correlation r1 of N samples has sd ~ sqrt((1-phi^2)/N);
// the stationary variance has sd ~ sigma^2 sqrt(2 (1+phi^2)/((1-phi^2) N)) (Bartlett). 5-sd bounds.
TEST(Simulator, ColouredNoiseLagOneCorrelation) {
  const std::uint64_t seed = test::test_seed(11);
  ACCELID_SEED_TRACE(seed);
  Scenario s = quiet(0.0);
  s.units = AngleUnit::kArcsec;
  s.sigma = 0.0;
  s.ar1_sigma = 1.0;
  s.ar1_tau = 0.5;  // phi = e^{-0.2} = 0.819
  s.duration = 20000.0;
  const SimulatedRecord r = simulate(s, seed);
  const double n = static_cast<double>(r.size());
  const double phi = std::exp(-s.dt / s.ar1_tau);
  double c0 = 0.0, c1 = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    c0 += r.noise_true[i] * r.noise_true[i];
    if (i + 1 < r.size()) c1 += r.noise_true[i] * r.noise_true[i + 1];
  }
  const double r1 = c1 / c0;
  EXPECT_LE(std::abs(r1 - phi), 5.0 * std::sqrt((1.0 - phi * phi) / n));
  const double var = c0 / n;
  EXPECT_LE(std::abs(var - 1.0), 5.0 * std::sqrt(2.0 * (1.0 + phi * phi) / ((1.0 - phi * phi) * n)));
}

TEST(Simulator, SameSeedSameRecordDifferentSeedDifferentRecord) {
  const Scenario s = hard_scenario();
  const SimulatedRecord a = simulate(s, 42), b = simulate(s, 42), c = simulate(s, 43);
  EXPECT_EQ(a.alpha, b.alpha);
  EXPECT_NE(a.alpha, c.alpha);
  EXPECT_EQ(a.alpha_zm_true, c.alpha_zm_true);  // the seed changes the noise, not the physics
}

// Outliers: the count is Binomial(N, p); within 5 sd of N p. Dropouts likewise, and each is a NaN.
TEST(Simulator, OutliersDropoutsAndQuantisation) {
  const std::uint64_t seed = test::test_seed(5);
  ACCELID_SEED_TRACE(seed);
  Scenario s = quiet(0.5);
  s.units = AngleUnit::kArcsec;
  s.outlier_rate = 0.01;
  s.outlier_amp = 50.0;
  s.dropout_rate = 0.02;
  s.quantisation = 0.5;
  s.duration = 2000.0;
  const SimulatedRecord r = simulate(s, seed);
  const double n = static_cast<double>(r.size());
  std::size_t outliers = 0, dropouts = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (std::abs(r.noise_true[i]) > 25.0) ++outliers;  // sigma = 0: only quantisation (<= 0.25") otherwise
    if (std::isnan(r.alpha[i])) {
      ++dropouts;
      continue;
    }
    EXPECT_NEAR(std::remainder(r.alpha[i], 0.5), 0.0, 1e-9);
  }
  EXPECT_LE(std::abs(static_cast<double>(outliers) - n * 0.01), 5.0 * std::sqrt(n * 0.01 * 0.99));
  EXPECT_LE(std::abs(static_cast<double>(dropouts) - n * 0.02), 5.0 * std::sqrt(n * 0.02 * 0.98));
}

TEST(Simulator, UnitsScaleEveryAngleColumn) {
  Scenario s = default_scenario();
  const SimulatedRecord arcsec = simulate(s, 3);
  s.units = AngleUnit::kDeg;
  const SimulatedRecord deg = simulate(s, 3);
  for (std::size_t i = 0; i < arcsec.size(); i += 97) {
    EXPECT_NEAR(deg.alpha[i] * 3600.0, arcsec.alpha[i], 1e-9 * std::abs(arcsec.alpha[i]));
    EXPECT_NEAR(deg.alpha_p_true[i] * 3600.0, arcsec.alpha_p_true[i], 1e-12 * 100.0);
  }
}

TEST(Simulator, HardScenarioHasTheDisturbancesOfModelMd54) {
  const Scenario s = hard_scenario();
  EXPECT_EQ(s.assumed_omega0, 0.098);
  EXPECT_EQ(s.xi, 0.0075);
  EXPECT_EQ(s.amplitude_deg, 5.0);
  const SimulatedRecord r = simulate(s, 1);
  // The equilibrium reading rises by the 10" step plus the thermal drift 5 (1 - e^{-2}) by the end.
  EXPECT_NEAR(r.alpha_p_true.back() - r.alpha_p_true.front(), 10.0 + 5.0 * (1.0 - std::exp(-2.0)), 1e-3);
  EXPECT_NEAR(r.omega0_true.back() / r.omega0_true.front(), 1.03, 1e-12);
}

}  // namespace
}  // namespace accelid
