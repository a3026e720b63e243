// Tests of the batch nonlinear least-squares fit (adaptive_fit.hpp): recovery from wrong first guesses on
// records of the independent simulator (Dormand-Prince, not our RK4), the Cramer-Rao bound against the
// table of docs/theory.md 3.3, efficiency and covariance by Monte Carlo, outliers, gaps, rank deficiency.
#include "accelid/estimate/adaptive/adaptive_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

using adaptive::kAngle;
using adaptive::kOffset;
using adaptive::kOmega0;
using adaptive::kRate;
using adaptive::kXi;

constexpr double kArcsec = test::kArcsecRad;
using test::true_initial_state;
using test::wrong_guesses;

using test::chi_square_quantile;
using test::kZ;

// Noise-free record of the simulator: the fit must land on the truth up to the difference of the two
// integrators (DOPRI5 at rel 1e-12 vs our RK4 with w0 dt = 0.01: phase error ~1e-9 rad over the record,
// so ~1e-9 relative in w0 and xi, ~1e-9 A = 2e-6" in R). Tolerances: 1e-7 relative in w0, 1e-6 in xi,
// 1e-3" in R, i.e. a factor of 100 or more above that, and many orders below the 10 % / 50 % start.
TEST(AdaptiveFit, RecoversTruthFromWrongGuessesNoiseFree) {
  Scenario s = wrong_guesses(default_scenario());
  s.sigma = 0.0;
  const SimulatedRecord record = simulate(s, 1);
  AdaptiveFitter fitter(s.assumed_parameters());
  // The search alone must land inside the basin of the Levenberg-Marquardt stage.
  const adaptive::State start = fitter.search(record.alpha);
  EXPECT_LT(std::abs(start(kOmega0) / s.omega0 - 1.0), 0.01);
  const AdaptiveFit fit = fitter.fit(record.alpha);
  ASSERT_EQ(fit.status, Status::kOk);
  const adaptive::State truth = true_initial_state(s);
  std::printf("w0 rel error %.2e, xi rel error %.2e, R error %.2e\", rms residual %.2e\", %d LM iterations\n",
              fit.x0(kOmega0) / truth(kOmega0) - 1.0, fit.x0(kXi) / truth(kXi) - 1.0,
              (fit.x0(kOffset) - truth(kOffset)) / kArcsec, fit.noise_std / kArcsec, fit.iterations);
  EXPECT_NEAR(fit.x0(kOmega0), truth(kOmega0), 1e-7 * truth(kOmega0));
  EXPECT_NEAR(fit.x0(kXi), truth(kXi), 1e-6 * truth(kXi));
  EXPECT_NEAR(fit.x0(kOffset), truth(kOffset), 1e-3 * kArcsec);
  EXPECT_NEAR(fit.x0(kAngle), truth(kAngle), 1e-3 * kArcsec);
  EXPECT_NEAR(fit.x0(adaptive::kDrift), 0.0, 1e-9 * s.omega0 * s.omega0);
}

// 40 degrees: the linearised period is 3 % short (K(sin 20 deg) = 1.6200 vs pi/2), far outside the
// linear model; the search's elliptic-integral correction and the sin of the model must absorb it.
// Same tolerances and reasons as above.
TEST(AdaptiveFit, RecoversLargeAmplitudeNoiseFree) {
  Scenario s = wrong_guesses(default_scenario());
  s.sigma = 0.0;
  s.amplitude_deg = 40.0;
  s.duration = 300.0;
  const SimulatedRecord record = simulate(s, 1);
  AdaptiveFitter fitter(s.assumed_parameters());
  const AdaptiveFit fit = fitter.fit(record.alpha);
  ASSERT_EQ(fit.status, Status::kOk);
  const adaptive::State truth = true_initial_state(s);
  std::printf("w0 rel error %.2e, xi rel error %.2e, R error %.2e\"\n",
              fit.x0(kOmega0) / truth(kOmega0) - 1.0, fit.x0(kXi) / truth(kXi) - 1.0,
              (fit.x0(kOffset) - truth(kOffset)) / kArcsec);
  EXPECT_NEAR(fit.x0(kOmega0), truth(kOmega0), 1e-7 * truth(kOmega0));
  EXPECT_NEAR(fit.x0(kXi), truth(kXi), 1e-6 * truth(kXi));
  EXPECT_NEAR(fit.x0(kOffset), truth(kOffset), 1e-2 * kArcsec);
}

// docs/theory.md 3.3 (5-parameter Fisher matrix of the linear damped-sinusoid model, A = 1800", sigma = 1"):
// CRB(alpha_P) = 0.0308" for 2 periods, 0.0861" for 1 period, 3.20" for 0.48 period. Our bound uses the
// nonlinear model's sensitivities; at 0.5 deg the difference is O(A^2/16) ~ 5e-6 in the frequency, but the
// table's numbers are rounded to 3 digits and its window lengths to the sample: 3 % tolerance, 5 % for the
// 0.48-period row, where the bound changes by ~1.6 % per sample of window (it falls from 3.2" to 0.086" as
// the window doubles: d ln CRB / d ln K ~ -5).
TEST(AdaptiveFit, CramerRaoBoundReproducesModelTable) {
  const Scenario s = default_scenario();
  const AdaptiveFitter fitter(s.true_parameters());
  const adaptive::State truth = true_initial_state(s);
  const double period_samples = 2.0 * std::numbers::pi / (s.true_parameters().damped_rate() * s.dt);
  const struct {
    double periods;
    double expected;
    double tolerance;
  } rows[] = {{2.0, 0.0308, 0.03}, {1.0, 0.0861, 0.03}, {0.48, 3.20, 0.05}};
  for (const auto& row : rows) {
    const long samples = std::lround(row.periods * period_samples);
    const double bound =
        std::sqrt(fitter.cramer_rao_bound(truth, samples, kArcsec, false)(kOffset, kOffset)) / kArcsec;
    std::printf("%.2f periods (%ld samples): CRB(alpha_P) = %.4f\" (docs/theory.md 3.3: %.4f\")\n",
                row.periods, samples, bound, row.expected);
    EXPECT_NEAR(bound, row.expected, row.tolerance * row.expected);
  }
  // Estimating the drift too costs little over 2 periods.
  const long two = std::lround(2.0 * period_samples);
  EXPECT_LT(std::sqrt(fitter.cramer_rao_bound(truth, two, kArcsec, true)(kOffset, kOffset)) / kArcsec,
            1.2 * 0.0308);
}

// Monte Carlo over M seeded 2-period records (sigma = 1"), fitted from the wrong first guesses:
//  * efficiency: sum_i (R_i - R)^2 / CRB ~ chi^2_M if the fit is unbiased and efficient; asserted inside the
//    two-sided 99.9 % chi-square interval (Wilson-Hilferty) for M runs: [0.39, 1.89] x M at M = 24;
//  * the fit's own covariance: its mean std of R within 5 % of the CRB (it is sigma_hat^2 (J^T J)^{-1} at the
//    estimate; sigma_hat has relative std 1/sqrt(2 (n - 6)) = 2 % per run, the Jacobian differs by O(error)).
TEST(AdaptiveFit, MonteCarloEfficientAndConsistent) {
  const std::uint64_t seed = test::test_seed(700);
  ACCELID_SEED_TRACE(seed);
  Scenario s = wrong_guesses(default_scenario());
  s.duration = 125.6;  // 2 periods
  const int runs = 24;
  AdaptiveFitter fitter(s.assumed_parameters());
  const adaptive::State truth = true_initial_state(s);
  const long samples = static_cast<long>(s.sample_count());
  const adaptive::Covariance bound =
      AdaptiveFitter(s.true_parameters()).cramer_rao_bound(truth, samples, kArcsec, true);
  double normalised_ssq = 0.0;
  double mean_std = 0.0;
  for (int run = 0; run < runs; ++run) {
    const SimulatedRecord record = simulate(s, seed + static_cast<std::uint64_t>(run));
    const AdaptiveFit fit = fitter.fit(record.alpha);
    ASSERT_EQ(fit.status, Status::kOk) << "run " << run;
    const double error = fit.x0(kOffset) - truth(kOffset);
    normalised_ssq += error * error / bound(kOffset, kOffset);
    mean_std += std::sqrt(fit.covariance(kOffset, kOffset)) / runs;
    EXPECT_LT(std::abs(fit.x0(kOmega0) / s.omega0 - 1.0), 1e-3) << "run " << run;  // converged
  }
  const double crb = std::sqrt(bound(kOffset, kOffset));
  std::printf("RMSE(R)/CRB = %.3f over %d runs, mean fit std / CRB = %.3f, CRB = %.4f\"\n",
              std::sqrt(normalised_ssq / runs), runs, mean_std / crb, crb / kArcsec);
  EXPECT_GT(normalised_ssq, chi_square_quantile(runs, -kZ));
  EXPECT_LT(normalised_ssq, chi_square_quantile(runs, kZ));
  EXPECT_NEAR(mean_std / crb, 1.0, 0.05);
}

// 1 % outliers of 40 sigma and 3 % gaps (NaN): the gate must remove exactly the outliers (a 40-sigma value
// is never inside a 5-sigma gate; a Gaussian sample outside it has probability 6e-7 per sample), and the
// estimate must agree with the clean record's within a small fraction of its std: only 4 % of the samples
// differ, so the difference is ~ sqrt(0.04) = 0.2 std; asserted at 1 std.
TEST(AdaptiveFit, RejectsOutliersAndSkipsGaps) {
  const std::uint64_t seed = test::test_seed(701);
  ACCELID_SEED_TRACE(seed);
  Scenario s = wrong_guesses(default_scenario());
  s.duration = 250.0;
  const SimulatedRecord record = simulate(s, seed);
  std::vector<double> damaged = record.alpha;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  long outliers = 0;
  for (double& value : damaged) {
    const double u = uniform(rng);
    if (u < 0.01) {
      value += (uniform(rng) < 0.5 ? -40.0 : 40.0) * s.sigma;
      ++outliers;
    } else if (u < 0.04) {
      value = kNaN;
    }
  }
  AdaptiveFitter fitter(s.assumed_parameters());
  const AdaptiveFit clean = fitter.fit(record.alpha);
  const AdaptiveFit fit = fitter.fit(damaged);
  ASSERT_EQ(fit.status, Status::kOk);
  EXPECT_EQ(fit.rejected_samples, outliers);
  EXPECT_EQ(clean.rejected_samples, 0);
  const double std_r = std::sqrt(clean.covariance(kOffset, kOffset));
  std::printf("%ld outliers rejected; R differs from the clean fit by %.2f std\n", fit.rejected_samples,
              std::abs(fit.x0(kOffset) - clean.x0(kOffset)) / std_r);
  EXPECT_LT(std::abs(fit.x0(kOffset) - clean.x0(kOffset)), std_r);
  EXPECT_NEAR(fit.noise_std / kArcsec, s.sigma, 0.05 * s.sigma);
}

// A record without an oscillation is reported, not fitted: the fit's identification check (std(w0) < 1 % of
// w0, adaptive_fit.cpp) turns the spurious fit of noise (std(w0)/w0 = 0.14 here) into kRankDeficient.
TEST(AdaptiveFit, ReportsWhatCannotBeFitted) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  AdaptiveFitter fitter(p);
  // Too few samples for six parameters.
  const std::vector<double> few = {1.0, 2.0, 3.0, kNaN, kNaN, kNaN, kNaN, kNaN};
  EXPECT_EQ(fitter.fit(few).status, Status::kWarmup);
  // No oscillation, only white noise around a constant: whatever "oscillation" the search finds is at the
  // noise level, so w0 and xi are not identified.
  std::mt19937_64 rng(test::test_seed(702));
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> flat(2000);
  for (double& value : flat) value = 100.0 + noise(rng);
  const AdaptiveFit fit = fitter.fit(flat);
  std::printf("flat record: std(w0)/w0 = %.3g\n",
              std::sqrt(fit.covariance(kOmega0, kOmega0)) / fit.x0(kOmega0));
  EXPECT_EQ(fit.status, Status::kRankDeficient);
}

TEST(AdaptiveFit, RejectsBadOptionsNamingThem) {
  const OscillatorParameters p{};
  const auto message = [&](AdaptiveFitOptions o) -> std::string {
    try {
      AdaptiveFitter fitter(p, o);
    } catch (const std::invalid_argument& e) { return e.what(); }
    return {};
  };
  EXPECT_NE(message({.search_periods = 0.1}).find("search_periods"), std::string::npos);
  EXPECT_NE(message({.search_min_ratio = 2.0}).find("search_min_ratio"), std::string::npos);
  EXPECT_NE(message({.search_step = 0.5}).find("search_step"), std::string::npos);
  EXPECT_NE(message({.max_iterations = 0}).find("max_iterations"), std::string::npos);
  EXPECT_NE(message({.outlier_gate = 1.0}).find("outlier_gate"), std::string::npos);
  EXPECT_EQ(message({}), "");
  EXPECT_THROW(AdaptiveFitter(OscillatorParameters{.omega0 = -1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace accelid

namespace accelid {
namespace {

// Near the unstable equilibrium (docs/theory.md 5.5, optional S test): a'' + 2 xi a' - w0^2 sin(a) = 0, released
// 0.5 deg from R_S and growing like e^{(nu - xi) t} to ~20 deg in 40 s, where sin(a) departs from a and
// separates w0 from xi. (While the motion stays linear only the growth rate nu - xi is well determined:
// 0.1 deg -> 3 deg in 35 s gives std(w0)/w0 = 4 %, which the fit reports as kRankDeficient.) The search runs
// on the hyperbolic basis (sinh, cosh); the fit must recover w0, xi and R from 10 % / 50 % wrong guesses to
// within 4 of its own stds.
TEST(AdaptiveFit, RecoversTheUnstableEquilibrium) {
  const std::uint64_t seed = test::test_seed(703);
  ACCELID_SEED_TRACE(seed);
  Scenario s = wrong_guesses(default_scenario());
  s.equilibrium = Equilibrium::kUnstable;
  s.amplitude_deg = 0.5;
  s.phase = 1.2;
  s.duration = 40.0;
  const SimulatedRecord record = simulate(s, seed);
  AdaptiveFitter fitter(s.assumed_parameters());
  const AdaptiveFit fit = fitter.fit(record.alpha);
  ASSERT_EQ(fit.status, Status::kOk);
  const adaptive::State truth = true_initial_state(s);
  const auto z = [&](int i) { return (fit.x0(i) - truth(i)) / std::sqrt(fit.covariance(i, i)); };
  std::printf("unstable: normalised errors w0 %.2f, xi %.2f, R %.2f; std(R) = %.3f\"\n", z(kOmega0), z(kXi),
              z(kOffset), std::sqrt(fit.covariance(kOffset, kOffset)) / kArcsec);
  EXPECT_LT(std::abs(z(kOmega0)), 4.0);
  EXPECT_LT(std::abs(z(kXi)), 4.0);
  EXPECT_LT(std::abs(z(kOffset)), 4.0);
}

}  // namespace
}  // namespace accelid
