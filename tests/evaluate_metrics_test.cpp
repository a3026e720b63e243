#include "accelid/evaluate/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "accelid/evaluate/crlb.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

// ---- ErrorStats on tiny inputs, against values computed by hand ----------------------------------------

TEST(EvaluateMetrics, ErrorStatsMatchHandComputedValues) {
  const std::vector<double> estimate{1.0, 2.0, kNaN, 4.0};
  const std::vector<double> truth{0.5, 2.5, 3.0, 3.0};
  // errors 0.5, -0.5, (missing), 1.0
  const ErrorStats s = error_stats(estimate, truth);
  EXPECT_EQ(s.count, 3);
  EXPECT_EQ(s.missing, 1);
  EXPECT_DOUBLE_EQ(s.bias(), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.rmse(), std::sqrt((0.25 + 0.25 + 1.0) / 3.0));
  EXPECT_DOUBLE_EQ(s.max(), 1.0);
  // A sub-range: only the first two errors.
  const ErrorStats head = error_stats(estimate, truth, 0, 2);
  EXPECT_EQ(head.count, 2);
  EXPECT_DOUBLE_EQ(head.bias(), 0.0);
  EXPECT_DOUBLE_EQ(head.rmse(), 0.5);
}

TEST(EvaluateMetrics, EmptyStatsAreNaNAndMergeEqualsPooling) {
  const ErrorStats empty;
  EXPECT_TRUE(std::isnan(empty.bias()));
  EXPECT_TRUE(std::isnan(empty.rmse()));
  EXPECT_TRUE(std::isnan(empty.max()));
  const std::vector<double> estimate{1.0, -2.0, 0.25, 8.0, kNaN, 3.0};
  const std::vector<double> truth(estimate.size(), 0.5);
  ErrorStats merged = error_stats(estimate, truth, 0, 3);
  merged.merge(error_stats(estimate, truth, 3, estimate.size()));
  const ErrorStats pooled = error_stats(estimate, truth);
  // Dyadic values: every sum is exact, so pooling in two parts is bit-identical to one pass.
  EXPECT_EQ(merged.count, pooled.count);
  EXPECT_EQ(merged.missing, pooled.missing);
  EXPECT_EQ(merged.sum, pooled.sum);
  EXPECT_EQ(merged.sum_squares, pooled.sum_squares);
  EXPECT_EQ(merged.max_abs, 7.5);
}

// ---- settling time on tiny curves ----------------------------------------------------------------------

TEST(EvaluateMetrics, SettlingTimeIsTheStartOfTheFinalRunBelowThreshold) {
  const std::vector<double> t{0, 1, 2, 3, 4, 5};
  const std::vector<double> curve{5.0, 3.0, 0.5, 2.0, 0.5, 0.4};
  // Last sample above 1 is t = 3, so the curve stays below from t = 4 on.
  EXPECT_DOUBLE_EQ(settling_time(t, curve, 1.0, 0.0, 5.0), 4.0);
  EXPECT_DOUBLE_EQ(settling_time(t, curve, 1.0, 1.5, 5.0), 2.5);
  // Within [0, 2] the final run below 1 starts at t = 2.
  EXPECT_DOUBLE_EQ(settling_time(t, curve, 1.0, 0.0, 2.0), 2.0);
  // Never above the threshold: settled from the start.
  EXPECT_DOUBLE_EQ(settling_time(t, curve, 10.0, 0.0, 5.0), 0.0);
  // Above the threshold at the end of the interval: never settles.
  EXPECT_TRUE(std::isnan(settling_time(t, curve, 1.0, 0.0, 3.0)));
  // An interval without samples.
  EXPECT_TRUE(std::isnan(settling_time(t, curve, 1.0, 5.5, 9.0)));
  // NaN (no estimate yet) counts as not settled.
  const std::vector<double> warmup{kNaN, kNaN, 0.1, 0.1, kNaN, 0.1};
  EXPECT_DOUBLE_EQ(settling_time(t, warmup, 1.0, 0.0, 5.0), 5.0);
  EXPECT_DOUBLE_EQ(settling_time(t, warmup, 1.0, 0.0, 3.0), 2.0);
}

// ---- Cramer-Rao bounds ---------------------------------------------------------------------------------

/// A scenario whose 2-period window is exactly K = 1000 samples with xi = 0 (docs/theory.md 3.1 "whole periods").
Scenario whole_period_scenario() {
  Scenario s;
  s.dt = 0.1;
  s.omega0 = 2.0 * std::numbers::pi / 50.0;  // period 50 s: 2 periods = 1000 samples
  s.xi = 0.0;
  s.assumed_omega0 = s.omega0;
  s.assumed_xi = 0.0;
  s.sigma = 2.0;
  return s;
}

TEST(EvaluateCrlb, KnownBoundIsSigmaOverSqrtKForWholePeriods) {
  const Scenario s = whole_period_scenario();
  const CramerRaoBounds c = cramer_rao_bounds(s, 2.0);
  ASSERT_EQ(c.window, 1000);
  EXPECT_NEAR(c.periods, 2.0, 1e-12);
  // docs/theory.md 3.1: l_P = 1/K for whole periods and xi = 0, so the bound is sigma / sqrt(K).
  EXPECT_NEAR(c.known / (s.sigma / std::sqrt(1000.0)), 1.0, 1e-10);
  // Adding two parameters cannot make the bound smaller (the Schur complement only removes information).
  EXPECT_GE(c.unknown, c.known * (1.0 - 1e-12));
}

TEST(EvaluateCrlb, ThreeColumnBoundEqualsTheLsqCoefficientBound) {
  // Second formulation: the pivoted QR of the first three Jacobian columns (origin at the window start)
  // against lsq_coefficients (origin at the newest sample, a different QR of a different matrix).
  for (const double xi : {0.0, 0.005, 0.02}) {
    Scenario s;
    s.xi = xi;
    const OscillatorParameters p = s.true_parameters();
    for (const int window : {40, 94, 1257}) {
      const Eigen::MatrixXd j = damped_sinusoid_jacobian(oscillation_basis(p), p.dt, window, 10.0, 20.0);
      const double from_jacobian = crlb_first_parameter(j.leftCols(3), 1.0);
      const double from_lsq = lsq_crlb(lsq_coefficients(p, window), 1.0);
      EXPECT_NEAR(from_jacobian / from_lsq, 1.0, 1e-9) << "xi = " << xi << ", K = " << window;
    }
  }
}

/// The damped sinusoid of crlb.hpp, for numerical derivatives.
double model_value(const OscillationBasis& basis, double t, const Eigen::Matrix<double, 5, 1>& theta) {
  OscillationBasis b = basis;
  b.rate = theta(3);
  b.lambda = theta(4);
  const Vector2 v = b.at(t);
  return theta(0) + theta(1) * v(0) + theta(2) * v(1);
}

TEST(EvaluateCrlb, JacobianMatchesCentralDifferences) {
  // Central differences with step h: truncation error h^2 |f'''| / 6, rounding error ~ eps |f| / h.
  // Here t <= 20 s, |f| <~ 1e3, and the columns' scales are 1 (alpha_P, alpha_C, alpha_S) and ~ t A ~ 1.5e4
  // (rate, decay). For the rate and decay, h = 1e-6 and |f'''| ~ t^3 A ~ 6e6 give 1e-6 truncation and
  // 2e-7 rounding; alpha_P, alpha_C, alpha_S enter linearly (no truncation) with h >= 3e-3, so rounding is
  // below 1e-10. Everything is under 1e-6 of the column scale, the tolerance used (a wrong sign or factor of
  // the analytic column shows up at order 1).
  for (const bool hyperbolic : {false, true}) {
    const OscillationBasis basis{
        .lambda = -0.005, .rate = hyperbolic ? 0.1001 : 0.0999, .hyperbolic = hyperbolic};
    const double dt = 0.5, alpha_c = 700.0, alpha_s = -300.0;
    const int window = 40;
    const Eigen::MatrixXd j = damped_sinusoid_jacobian(basis, dt, window, alpha_c, alpha_s);
    Eigen::Matrix<double, 5, 1> theta;
    theta << 100.0, alpha_c, alpha_s, basis.rate, basis.lambda;
    for (int k = 0; k < 5; ++k) {
      const double h = 1e-5 * std::max(std::abs(theta(k)), 1e-2);
      Eigen::Matrix<double, 5, 1> plus = theta, minus = theta;
      plus(k) += h;
      minus(k) -= h;
      const double scale = j.col(k).cwiseAbs().maxCoeff();
      for (int i = 0; i < window; ++i) {
        const double t = i * dt;
        const double numeric = (model_value(basis, t, plus) - model_value(basis, t, minus)) / (2.0 * h);
        EXPECT_NEAR(j(i, k), numeric, 1e-6 * scale)
            << "hyperbolic " << hyperbolic << ", column " << k << ", t " << t;
      }
    }
  }
}

TEST(EvaluateCrlb, UnknownParameterBoundDoesNotDependOnTheAmplitude) {
  // Scaling A scales only the last two columns, which the equilibration removes (crlb.hpp).
  Scenario a;
  Scenario b = a;
  b.amplitude_deg = 10.0 * a.amplitude_deg;
  const CramerRaoBounds ca = cramer_rao_bounds(a), cb = cramer_rao_bounds(b);
  EXPECT_NEAR(cb.unknown / ca.unknown, 1.0, 1e-9);
  EXPECT_EQ(ca.known, cb.known);
  EXPECT_GT(ca.inflation(), 1.0);
  // Without an oscillation w0 and xi are not identifiable: no bound.
  Scenario still = a;
  still.amplitude_deg = 0.0;
  EXPECT_TRUE(std::isnan(cramer_rao_bounds(still).unknown));
}

TEST(EvaluateCrlb, ShortWindowsInflateTheUnknownBoundMore) {
  // docs/theory.md 3.3: the price of estimating w0 and xi grows quickly below two periods.
  const Scenario s;
  const double two = cramer_rao_bounds(s, 2.0).inflation();
  const double one = cramer_rao_bounds(s, 1.0).inflation();
  const double half = cramer_rao_bounds(s, 0.48).inflation();
  EXPECT_LT(two, one);
  EXPECT_LT(one, half);
}

TEST(EvaluateCrlb, BadWindowIsNamed) {
  try {
    (void)cramer_rao_bounds(Scenario{}, -1.0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("window_periods"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace accelid
