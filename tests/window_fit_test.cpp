// The sliding robust damped-sinusoid fit: against a dense Gauss-Newton solve of the same window (a second
// formulation: explicit K x 5 Jacobian from exp/sin/cos, Householder QR, IRLS to convergence), its alpha_P
// against the Cramer-Rao bound with w0, xi unknown, and the honesty of its std on white and AR(1) noise.
#include "accelid/estimate/window_fit/window_fit.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include "accelid/evaluate/crlb.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

using Theta = WindowFit::Theta;

// A damped sinusoid on a coarse grid: w0 0.1 rad/s, dt 0.5 s, so 2 periods are 251 samples.
OscillatorParameters coarse() { return {.omega0 = 0.1, .xi = 0.005, .dt = 0.5}; }

struct Truth {
  double p = 100.0, c = 0.0, s = 0.0;  // amplitudes at t = 0
  double mu = 0.0, xi = 0.0;
};

Truth truth_for(const OscillatorParameters& p, double amplitude) {
  Truth t;
  t.mu = p.damped_rate();
  t.xi = p.xi;
  t.c = amplitude * std::cos(0.7);
  t.s = amplitude * std::sin(0.7);
  return t;
}

double model_at(const Truth& t, double time) {
  const double e = std::exp(-t.xi * time);
  return t.p + e * (t.c * std::sin(t.mu * time) + t.s * std::cos(t.mu * time));
}

// The dense reference: IRLS Gauss-Newton to convergence on the explicit Jacobian, Householder QR, Huber weights
// at the fixed scale `scale`, time origin at the newest sample.
Theta dense_fit(const std::vector<double>& y, double dt, Theta theta, double scale, double huber_k) {
  const int k = static_cast<int>(y.size());
  for (int it = 0; it < 100; ++it) {
    Eigen::MatrixXd j(k, 5);
    Eigen::VectorXd r(k);
    for (int i = 0; i < k; ++i) {
      const double tau = -static_cast<double>(k - 1 - i) * dt;
      const double e = std::exp(-theta(4) * tau);
      const double bc = e * std::sin(theta(3) * tau), bs = e * std::cos(theta(3) * tau);
      const double res = y[i] - (theta(0) + theta(1) * bc + theta(2) * bs);
      const double w = std::abs(res) <= huber_k * scale ? 1.0 : huber_k * scale / std::abs(res);
      const double sw = std::sqrt(w);
      j.row(i) << sw, sw * bc, sw * bs, sw * tau * (theta(1) * bs - theta(2) * bc),
          -sw * tau * (theta(1) * bc + theta(2) * bs);
      r(i) = sw * res;
    }
    const Theta step = j.householderQr().solve(r);
    theta += step;
    if (step.cwiseAbs().maxCoeff() < 1e-13 * theta.cwiseAbs().maxCoeff()) break;
  }
  return theta;
}

TEST(WindowFit, RejectsBadOptions) {
  const auto message = [](WindowFitOptions o) {
    try {
      WindowFit f(coarse(), o);
    } catch (const std::invalid_argument& e) { return std::string(e.what()); }
    return std::string();
  };
  EXPECT_EQ(message({.window = 5}).rfind("window", 0), 0u);
  EXPECT_EQ(message({.iterations = 0}).rfind("iterations", 0), 0u);
  EXPECT_EQ(message({.huber_k = 0.0}).rfind("huber_k", 0), 0u);
  EXPECT_EQ(message({.hac_lag_periods = -1.0}).rfind("hac_lag_periods", 0), 0u);
  EXPECT_EQ(message({.window_periods = 0.05}).rfind("window_periods", 0), 0u);
  OscillatorParameters unstable = coarse();
  unstable.equilibrium = Equilibrium::kUnstable;
  EXPECT_THROW(WindowFit(unstable, {}), std::invalid_argument);
}

// The accuracy tests below read the rows from the first full window on: they run without the bounded step's
// deferral (sweep_budget 0), whose rows equal these bit for bit once it has caught up
// (tests/window_fit_bounded_step_test.cpp).
WindowFitOptions unbudgeted(WindowFitOptions o = {}) {
  o.sweep_budget = 0;
  return o;
}

TEST(WindowFit, WarmupThenTracksTheDenseSolve) {
  const std::uint64_t seed = test::test_seed(11);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const OscillatorParameters p = coarse();
  // First guesses 5 % off in w0 and 50 % in xi.
  OscillatorParameters guess = p;
  guess.omega0 *= 1.05;
  guess.xi *= 1.5;
  WindowFit fit(guess, unbudgeted());
  const int k = fit.window();
  const Truth truth = truth_for(p, 1800.0);
  std::vector<double> y;
  const int n = k + 400;
  for (int i = 0; i < n; ++i) {
    y.push_back(model_at(truth, i * p.dt) + noise(rng));
    const Estimate e = fit.step(y.back());
    if (i < k - 1) {
      ASSERT_EQ(e.status, Status::kWarmup) << i;
      continue;
    }
    ASSERT_NE(e.status, Status::kWarmup) << i;
    if (i % 100 != 0 && i != n - 1) continue;
    // The converged fit of the same window, from the streaming fit, at the streaming fit's scale.
    const std::vector<double> window(y.end() - k, y.end());
    const Theta dense = dense_fit(window, p.dt, fit.theta(), fit.scale(), 1.345);
    // One warm-started step per sample keeps the fit within about one sample's move of the optimum: a
    // sample enters (and one leaves) with weight ~1/K, which moves the optimum by ~std / sqrt(K). Bound: 2 of
    // them (0.13 std at K = 251; measured up to 0.06; with 3 steps per sample the error is below 0.05 std).
    const double tolerance = 2.0 / std::sqrt(static_cast<double>(k));
    EXPECT_NEAR(fit.theta()(0), dense(0), tolerance * e.alpha_p_std) << i;
    EXPECT_NEAR(e.omega0, std::hypot(dense(3), dense(4)), tolerance * e.omega0_std) << i;
    EXPECT_NEAR(e.xi, dense(4), tolerance * e.xi_std) << i;
    EXPECT_EQ(e.status, Status::kOk) << i;
    EXPECT_GT(e.alpha_p_std, 0.0);
  }
  EXPECT_EQ(fit.acquisitions(), 1);
}

// alpha_P of the last window of white-noise records against the bound with w0, xi unknown. The Huber loss
// costs 1 / 0.95 in variance on Gaussian noise; the sample variance of R runs lies within
// chi^2_R(1 -/+ 0.999) / R of its mean.
TEST(WindowFit, AlphaPAttainsTheCramerRaoBound) {
  const std::uint64_t seed = test::test_seed(12);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const OscillatorParameters p = coarse();
  const Truth truth = truth_for(p, 1800.0);
  constexpr int kRuns = 200;
  WindowFit fit(p, unbudgeted());
  const int k = fit.window();
  const int n = k + 100;
  double ssq = 0.0, z2 = 0.0;
  for (int run = 0; run < kRuns; ++run) {
    fit.reset();
    Estimate e;
    for (int i = 0; i < n; ++i) e = fit.step(model_at(truth, i * p.dt) + noise(rng));
    ASSERT_EQ(e.status, Status::kOk);
    ssq += (e.alpha_p - truth.p) * (e.alpha_p - truth.p);
    z2 += std::pow((e.alpha_p - truth.p) / e.alpha_p_std, 2);
  }
  // The bound for the last window (amplitudes referred to its first sample).
  const double t0 = (n - k) * p.dt;
  const double e0 = std::exp(-truth.xi * t0);
  const double c0 = e0 * (truth.c * std::cos(truth.mu * t0) - truth.s * std::sin(truth.mu * t0));
  const double s0 = e0 * (truth.c * std::sin(truth.mu * t0) + truth.s * std::cos(truth.mu * t0));
  const double crlb =
      crlb_first_parameter(damped_sinusoid_jacobian(oscillation_basis(p), p.dt, k, c0, s0), 1.0);
  const double ratio = ssq / kRuns / (crlb * crlb / 0.95);
  const double low = test::chi_square_quantile(kRuns, -test::kZ) / kRuns;
  const double high = test::chi_square_quantile(kRuns, test::kZ) / kRuns;
  std::printf(
      "window-fit: var(alpha_P) / (CRLB^2 / 0.95) = %.3f (bounds %.3f..%.3f), var(z) = %.3f, CRLB %.4f\n",
      ratio, low, high, z2 / kRuns, crlb);
  EXPECT_GE(ratio, low);
  EXPECT_LE(ratio, high);
}

// var(z) of alpha_P, z = error / alpha_p_std, over the ok rows of records (rows 1 window apart, so nearly
// independent), on white noise and on white + AR(1) noise (the simulator's ar1_sigma, ar1_tau). The std is
// honest when var(z) is near 1; the sandwich's white floor keeps it <= 1 on white noise.
double variance_of_z(const Scenario& scenario, const WindowFitOptions& options, int records,
                     std::uint64_t seed, int* rows) {
  double sum = 0.0;
  int count = 0;
  for (int r = 0; r < records; ++r) {
    const SimulatedRecord rec = simulate(scenario, seed + r);
    WindowFit fit(scenario.assumed_parameters(), options);
    const int k = fit.window();
    for (std::size_t i = 0; i < rec.alpha.size(); ++i) {
      const Estimate e = fit.step(rec.alpha[i]);
      if (e.status != Status::kOk || (i + 1) % static_cast<std::size_t>(k) != 0) continue;
      const double z = (e.alpha_p - rec.alpha_p_true[i]) / e.alpha_p_std;
      sum += z * z;
      ++count;
    }
  }
  *rows = count;
  return sum / count;
}

TEST(WindowFit, StdIsHonestOnWhiteAndAr1Noise) {
  const std::uint64_t seed = test::test_seed(13);
  ACCELID_SEED_TRACE(seed);
  Scenario s = default_scenario();
  s.dt = 0.5;
  s.duration = 3000.0;
  int rows = 0;
  // White noise: var(z) of n rows has a std of about sqrt(2 / n) (0.15 at n = 92); bounds 1 -/+ 4 of them
  // below and the white floor's conservatism above it.
  const double white = variance_of_z(s, unbudgeted(), 4, seed, &rows);
  std::printf("window-fit white: var(z) = %.3f over %d rows\n", white, rows);
  const double spread = std::sqrt(2.0 / rows);
  EXPECT_GE(white, 1.0 - 4.0 * spread - 0.2);
  EXPECT_LE(white, 1.0 + 4.0 * spread);
  // AR(1), 1" with tau = 5 s on 1" white: the white-noise sandwich is sqrt(10.5) too small (the long-run
  // variance of this noise is 10.5 times its variance at dt = 0.5 s). The Newey-West sandwich with its
  // design-bias factor recovers most of it: for a flat spectrum over the fitted bands it is unbiased, here
  // (the spectrum falls by 20 % between 0 and mu) E[V] / truth = 0.74 (exact, from the traces), so var(z) is
  // about 1.35 times the noise factor of the averaged inflation; measured 2.26. Bound: 1.35 + 3 spreads of
  // var(z) over these rows (sqrt(2 / n) of it) and the averaging's noise, and <= 1/4 of the white sandwich's.
  s.ar1_sigma = 1.0;
  s.ar1_tau = 5.0;
  const double ar1 = variance_of_z(s, unbudgeted(), 4, seed + 100, &rows);
  const double ar1_white = variance_of_z(s, unbudgeted({.hac_lag_periods = 0.0}), 4, seed + 100, &rows);
  std::printf("window-fit AR(1) tau 5 s: var(z) = %.3f (white-noise sandwich: %.3f) over %d rows\n", ar1,
              ar1_white, rows);
  EXPECT_GE(ar1_white, 10.0);
  EXPECT_GE(ar1, 0.5);
  EXPECT_LE(ar1, 3.5);
  EXPECT_LE(ar1, 0.25 * ar1_white);
}

// The rows within rounding of themselves: the tracking step's sums are not evaluated in one fixed order (shared
// passes, a rank-one Gram-Schmidt update, the basis recurrence), so the rows are defined to rounding only.
// A perturbation of every sample by one rounding (a relative 2^-52) must move alpha_P by <= 1e-8 of its std and
// alpha_p_std by <= 1e-8 relative, with every status unchanged, on default, hard and adverse records with the
// defaults: the fit amplifies rounding by far less than the 1e8 this allows (docs/performance.md gives the
// measured difference to an earlier summation order, about 1e-10 of a std).
TEST(WindowFit, RowsAreStableUnderRounding) {
  const std::uint64_t seed = test::test_seed(29);
  ACCELID_SEED_TRACE(seed);
  const Scenario scenarios[] = {default_scenario(), hard_scenario(), adverse_scenario()};
  for (const Scenario& s : scenarios) {
    const SimulatedRecord record = simulate(s, seed);
    WindowFit a(s.assumed_parameters(), {});
    WindowFit b(s.assumed_parameters(), {});
    const double relative = std::ldexp(1.0, -52);
    long compared = 0;
    double worst_p = 0.0, worst_std = 0.0;
    for (std::size_t i = 0; i < record.size(); ++i) {
      const double y = record.alpha[i];
      const Estimate ea = a.step(y);
      const Estimate eb = b.step(y * (1.0 + relative));
      ASSERT_EQ(ea.status, eb.status) << s.name << " row " << i;
      if (!std::isfinite(ea.alpha_p_std) || !(ea.alpha_p_std > 0.0)) continue;
      worst_p = std::max(worst_p, std::abs(ea.alpha_p - eb.alpha_p) / ea.alpha_p_std);
      worst_std = std::max(worst_std, std::abs(ea.alpha_p_std - eb.alpha_p_std) / ea.alpha_p_std);
      ++compared;
    }
    std::printf("window-fit %s: %ld rows, max |d alpha_p| / std = %.2e, max |d std| / std = %.2e\n",
                s.name.c_str(), compared, worst_p, worst_std);
    EXPECT_GT(compared, static_cast<long>(record.size() / 2)) << s.name;
    EXPECT_LE(worst_p, 1e-8) << s.name;
    EXPECT_LE(worst_std, 1e-8) << s.name;
  }
}

}  // namespace
}  // namespace accelid
