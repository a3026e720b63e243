// WindowNoiseVariance (window_noise_variance.hpp): its O(K) quadratic forms against dense O(K^2) sums on small
// windows, the prediction-error tables against a Monte Carlo of the filtered noise's own definition, and the
// first window's identification on white and AR(1) windows (seeds fixed and printed; override: ACCELID_SEED).
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/estimate/lsq/window_noise_variance.hpp"
#include "accelid/model/oscillation.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

Eigen::MatrixXd toeplitz(int n, double phi) {
  Eigen::MatrixXd t(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) t(i, j) = std::pow(phi, std::abs(i - j));
  return t;
}

TEST(WindowNoiseVariance, CrossFormEqualsTheDenseSum) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  for (const int n : {1, 2, 7, 40}) {
    Eigen::VectorXd p(n), q(n);
    for (int i = 0; i < n; ++i) {
      p(i) = normal(rng);
      q(i) = normal(rng);
    }
    std::vector<double> work;
    for (const double phi : {0.0, 0.3, 0.9, 0.999}) {
      for (const int k : {0, 1, 3, n - 1, n, n + 5}) {
        if (k < 0) continue;
        double dense = 0.0;
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) dense += p(i) * q(j) * std::pow(phi, std::abs(k + j - i));
        EXPECT_NEAR(WindowNoiseVariance::cross_form(p, q, phi, k, work), dense,
                    1e-12 * (1.0 + std::abs(dense)))
            << "n " << n << " phi " << phi << " k " << k;
      }
    }
  }
}

// The sandwich e_1^T (H^T H)^{-1} H^T Sigma H (H^T H)^{-1} e_1 of a small window's least-squares rows, dense,
// against l^T T l from the O(K) form.
TEST(WindowNoiseVariance, SandwichVarianceOfTheLsqRowsEqualsTheDenseFormula) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  const int k = 30;
  const Eigen::MatrixXd h = lsq_design_matrix(oscillation_basis(p), p.dt, k);
  const LsqCoefficients c = lsq_coefficients(oscillation_basis(p), p.dt, k, 1e-10);
  ASSERT_TRUE(c.separable());
  std::vector<double> work;
  for (const double phi : {0.0, 0.5, 0.95}) {
    const Eigen::MatrixXd sigma = 0.7 * Eigen::MatrixXd::Identity(k, k) + 1.3 * toeplitz(k, phi);
    const Eigen::Matrix3d gram_inverse = (h.transpose() * h).ldlt().solve(Eigen::Matrix3d::Identity());
    const double dense = (gram_inverse * h.transpose() * sigma * h * gram_inverse)(0, 0);
    const Eigen::VectorXd l = c.rows.row(0).transpose();
    const double fast = 0.7 * l.squaredNorm() + 1.3 * WindowNoiseVariance::cross_form(l, l, phi, 0, work);
    EXPECT_NEAR(fast, dense, 1e-10 * dense) << "phi " << phi;
  }
}

TEST(WindowNoiseVariance, ResidualLaggedSumEqualsTheDenseTrace) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  const int k = 25;
  const Eigen::MatrixXd h = lsq_design_matrix(oscillation_basis(p), p.dt, k);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(h);
  const Eigen::MatrixXd u = qr.householderQ() * Eigen::MatrixXd::Identity(k, 3);
  const Eigen::MatrixXd projector = Eigen::MatrixXd::Identity(k, k) - u * u.transpose();
  for (const double phi : {0.0, 0.6, 0.97}) {
    const Eigen::MatrixXd t = toeplitz(k, phi);
    const Eigen::MatrixXd m = projector * t * projector;
    const Eigen::MatrixXd w = t * u;
    for (const int lag : {0, 1, 4, 12, 24}) {
      double dense = 0.0;
      for (int i = 0; i + lag < k; ++i) dense += m(i, i + lag);
      EXPECT_NEAR(WindowNoiseVariance::residual_lagged_sum(u, w, phi, lag), dense,
                  1e-11 * (1.0 + std::abs(dense)))
          << "phi " << phi << " lag " << lag;
    }
  }
}

// The prediction-error tables against their definition: e = y_new - g^T x of simulated white-plus-AR(1) noise,
// whose lag-k autocovariance the fit's model a A(k) + b B(k) must match up to the Monte Carlo error.
TEST(WindowNoiseVariance, ItRecoversTheAr1OfSimulatedPredictionErrors) {
  const std::uint64_t seed = test::test_seed(4100);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const int window = 1257;
  SlidingLsq lsq(p, {.window = window, .sigma = 1.0, .noise_model = NoiseModelKind::kAr1});
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  // 1 white + 1 AR(1) of 20 s: the identified a, b near 1, 1 and the factor near the exact sqrt(1 + Q).
  const double phi = std::exp(-p.dt / 20.0);
  double ar = normal(rng);
  double sum_f2 = 0.0, sum_inflation = 0.0;
  int count = 0;
  const int samples = 40000;
  for (int i = 0; i < samples; ++i) {
    ar = phi * ar + std::sqrt(1.0 - phi * phi) * normal(rng);
    const Estimate e = lsq.step(100.0 + normal(rng) + ar);
    if (i > 4 * window && i % 500 == 0 && e.status != Status::kWarmup) {
      sum_f2 +=
          e.alpha_p_std * e.alpha_p_std / (lsq.coefficients().noise_gain() * lsq.coefficients().noise_gain());
      // n: the identification memory's weight after this many errors (window_noise_variance.hpp, "The memory").
      const double m = WindowNoiseVariance::kMemory;
      const double n =
          m * (1.0 - std::pow(1.0 - 1.0 / m, static_cast<double>(lsq.window_noise().observed())));
      sum_inflation += 1.0 + WindowNoiseVariance::kConfidence * std::sqrt(4.0 * 401.0 / n);
      ++count;
    }
  }
  ASSERT_GT(count, 20);
  std::vector<double> work;
  const Eigen::VectorXd l = lsq.coefficients().rows.row(0).transpose();
  const double exact = 1.0 + WindowNoiseVariance::cross_form(l, l, phi, 0, work) / l.squaredNorm();
  // The mean of the rows' squared factor: the point estimate's mean (within its sampling error, ~30 % at 10
  // correlation times per identification window) times the mean confidence inflation
  // 1 + kConfidence sqrt(4 L / n) (L = 401 lags, n the memory's weight).
  const double mean = sum_f2 / count;
  const double inflation = sum_inflation / count;
  std::printf("exact factor^2 %.2f, mean row factor^2 %.2f (%d rows), inflation %.2f\n", exact, mean, count,
              inflation);
  EXPECT_GT(mean, 0.7 * exact * inflation);
  EXPECT_LT(mean, 1.5 * exact * inflation);
}

// A white window does not seed (its residuals' r_1 ~ N(0, 1 / K)); an AR(1) window does, with a factor near the
// exact one.
TEST(WindowNoiseVariance, TheFirstWindowSeedsOnlyOnCorrelatedNoise) {
  const std::uint64_t seed = test::test_seed(4200);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const int window = 1257;
  const OscillationBasis basis = oscillation_basis(p);
  const Eigen::MatrixXd h = lsq_design_matrix(basis, p.dt, window);
  const LsqCoefficients c = lsq_coefficients(basis, p.dt, window, 1e-10);
  const Eigen::VectorXd l = c.rows.row(0).transpose();
  WindowNoiseVariance v(l, l, h, WhitenessTest(1e-4, 1256).lags());
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::VectorXd y(window);
  int seeded = 0;
  for (int trial = 0; trial < 50; ++trial) {
    for (int j = 0; j < window; ++j) y(j) = 100.0 + normal(rng);
    seeded += v.seed(y.data(), c.rows * y, 1.0);
  }
  EXPECT_EQ(seeded, 0);
  const double phi = std::exp(-p.dt / 5.0);
  std::vector<double> work;
  const double exact = 1.0 + WindowNoiseVariance::cross_form(l, l, phi, 0, work) / l.squaredNorm();
  double sum = 0.0;
  seeded = 0;
  for (int trial = 0; trial < 50; ++trial) {
    double ar = normal(rng);
    for (int j = 0; j < window; ++j) {
      ar = phi * ar + std::sqrt(1.0 - phi * phi) * normal(rng);
      y(j) = 100.0 + normal(rng) + ar;
    }
    if (v.seed(y.data(), c.rows * y, 1.0)) {
      ++seeded;
      sum += v.seed_factor() * v.seed_factor();
    }
  }
  EXPECT_EQ(seeded, 50);
  // The seed's point estimate is the fit of one window (25 correlation times) with the confidence inflation
  // 1 + kConfidence sqrt(4 L / K) (L = 101 lags) on top; measured about 1.9x the exact one before it
  // (conservative: the fit of one window's few lags leans to longer correlation times).
  const double inflation = 1.0 + WindowNoiseVariance::kConfidence * std::sqrt(4.0 * 101.0 / window);
  std::printf("exact factor^2 %.2f, mean seed factor^2 %.2f, inflation %.2f\n", exact,
              sum / std::max(seeded, 1), inflation);
  EXPECT_GT(sum / seeded, 0.8 * exact * inflation);
  EXPECT_LT(sum / seeded, 2.5 * exact * inflation);
}

}  // namespace
}  // namespace accelid
