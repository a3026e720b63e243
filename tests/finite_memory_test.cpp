// Tests of the adaptive filter's finite memory (finite_memory.hpp) and its covariance kernels
// (covariance_kernels.hpp): the kernels against the dense formulas, the memory's walk against its closed
// forms (4 r / N^2; after a change a memory of change_memory N growing by one sample per sample; the
// pending inflation added once), the steady gain of the scalar level filter against K = 2 / N, and the
// running mean NIS against its geometric closed form.
#include "accelid/estimate/adaptive/finite_memory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "accelid/estimate/adaptive/covariance_kernels.hpp"
#include "test_util.hpp"

namespace accelid::adaptive {
namespace {

// A covariance with a random factor (positive definite), and an F with the filter's structure: the rows of a
// and a' full, the w0 row [0 0 0 1 0 dt], the others the identity's.
Covariance random_covariance(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Jacobian factor;
  for (int i = 0; i < kStateSize * kStateSize; ++i) factor.data()[i] = normal(rng);
  return factor * factor.transpose() + Covariance::Identity();
}
Jacobian structured_transition(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Jacobian f = Jacobian::Identity();
  for (int j = 0; j < kStateSize; ++j) {
    f(kAngle, j) = normal(rng);
    f(kRate, j) = normal(rng);
  }
  f(kOmega0, kDrift) = 0.1;
  return f;
}

TEST(CovarianceKernels, EqualTheDenseFormulas) {
  const std::uint64_t seed = test::test_seed(601);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const Covariance p = random_covariance(rng);
    const Covariance q = random_covariance(rng);
    const Jacobian f = structured_transition(rng);
    Covariance predicted;
    predict_covariance(f, p, q, predicted);
    const Covariance dense = f * p * f.transpose() + q;
    // Rounding of sums of 6 products of O(|F|^2 |P|) terms.
    const double scale = dense.cwiseAbs().maxCoeff();
    EXPECT_LE((predicted - dense).cwiseAbs().maxCoeff(), 1e-13 * scale) << "trial " << trial;

    State gain;
    for (int i = 0; i < kStateSize; ++i) gain(i) = normal(rng);
    const double r = 0.5;
    Covariance joseph = p;
    joseph_update(gain, r, joseph);
    const MeasurementRow h = measurement_row();
    const Jacobian a = Jacobian::Identity() - gain * h;
    const Covariance dense_joseph = a * p * a.transpose() + r * gain * gain.transpose();
    EXPECT_LE((joseph - dense_joseph).cwiseAbs().maxCoeff(), 1e-13 * dense_joseph.cwiseAbs().maxCoeff())
        << "trial " << trial;
    EXPECT_EQ(joseph, joseph.transpose());
  }
}

TEST(FiniteMemory, WalkAfterAChangeAndInflationFollowTheirClosedForms) {
  constexpr double kMemory = 400.0, kChange = 0.1, kR = 2.0;
  FiniteMemory memory(kMemory, kChange);
  memory.start(Covariance::Identity());
  const Jacobian f = Jacobian::Identity();
  const Covariance q = Covariance::Zero();
  // Steady state: the whole memory, q_R = 4 r / N^2 per nominal sample, ratio times that for a longer step.
  EXPECT_DOUBLE_EQ(memory.effective_memory(), kMemory);
  EXPECT_DOUBLE_EQ(memory.predict(f, q, 1.0, kR), 4.0 * kR / (kMemory * kMemory));
  EXPECT_DOUBLE_EQ(memory.predict(f, q, 2.5, kR), 2.5 * 4.0 * kR / (kMemory * kMemory));
  // The memory's own covariance gets no walk.
  EXPECT_DOUBLE_EQ(memory.covariance()(kOffset, kOffset), 1.0);
  // A change: the inflation once, to both, and a memory of 0.1 N growing by one per sample.
  memory.restart(9.0);
  EXPECT_DOUBLE_EQ(memory.effective_memory(), kChange * kMemory);
  const double n0 = kChange * kMemory;
  EXPECT_DOUBLE_EQ(memory.predict(f, q, 1.0, kR), 4.0 * kR / (n0 * n0) + 9.0);
  EXPECT_DOUBLE_EQ(memory.covariance()(kOffset, kOffset), 10.0);
  for (int k = 1; k < 500; ++k) {
    const double n = std::min(kMemory, n0 + k);
    ASSERT_DOUBLE_EQ(memory.effective_memory(), n) << "sample " << k;
    ASSERT_DOUBLE_EQ(memory.predict(f, q, 1.0, kR), 4.0 * kR / (n * n)) << "sample " << k;
  }
  EXPECT_DOUBLE_EQ(memory.covariance()(kOffset, kOffset), 10.0);
}

TEST(FiniteMemory, TheLevelFiltersSteadyGainIsTwoOverTheMemory) {
  // The scalar level filter with the memory's walk: P- = P + 4 r / N^2, K = P- / (P- + r), P = (1 - K) P-.
  // Its steady gain solves K^2 = a (1 - K), a = 4 / N^2: K = (sqrt(a^2 + 4 a) - a) / 2 = 2 / N + O(N^-2).
  for (const double n : {50.0, 400.0, 1257.0}) {
    FiniteMemory memory(n, 1.0);
    const double r = 1.0;
    double p = 1e6;
    double gain = 0.0;
    for (int k = 0; k < 40 * static_cast<int>(n); ++k) {
      p += memory.offset_variance(r);
      gain = p / (p + r);
      p *= 1.0 - gain;
    }
    const double a = 4.0 / (n * n);
    EXPECT_NEAR(gain, 0.5 * (std::sqrt(a * a + 4.0 * a) - a), 1e-12) << "N " << n;
    EXPECT_NEAR(gain * n / 2.0, 1.0, 2.0 / n) << "N " << n;
  }
}

TEST(FiniteMemory, InnovationScaleIsTheRunningMeanNisFlooredAtOne) {
  constexpr double kMemory = 100.0;
  FiniteMemory memory(kMemory, 0.5);
  memory.start(Covariance::Identity());
  // A constant NIS of 3: scale_k = 3 - 2 (1 - 1/N)^k.
  for (int k = 1; k <= 300; ++k) {
    memory.observe(3.0, 5.0);
    ASSERT_NEAR(memory.innovation_scale(), 3.0 - 2.0 * std::pow(1.0 - 1.0 / kMemory, k), 1e-12) << k;
  }
  EXPECT_NEAR(memory.excess(), memory.innovation_scale() - 1.0, 1e-15);
  // Clipped at the gate: one NIS of 1e6 counts as 25.
  const double before = memory.innovation_scale();
  memory.observe(1e6, 5.0);
  EXPECT_NEAR(memory.innovation_scale(), before + (25.0 - before) / kMemory, 1e-12);
  // Small NIS cannot take it below 1.
  for (int k = 0; k < 2000; ++k) memory.observe(0.0, 5.0);
  EXPECT_DOUBLE_EQ(memory.innovation_scale(), 1.0);
  EXPECT_DOUBLE_EQ(memory.excess(), 0.0);
}

}  // namespace
}  // namespace accelid::adaptive

namespace accelid::adaptive {
namespace {

// The coloured memory (finite_memory.hpp, "Coloured sensor noise") against the dense quadratic form, for every
// candidate phi: with the error written as e_n = C v (v the noise values, C built from the same F and gains),
// its covariance is C Sigma C^T with Sigma = r I + q phi^|i-j| (AR(1) stationary from the start), the prior
// innovation y_n = H e-_n + v_n has variance H F C Sigma C^T F^T H^T + 2 H F C Sigma_{:, n} + Sigma_nn, and the
// discounted lag sum g_n = sum_{m < n} beta^(n - m) y_m has E[y_n g_n] = sum_m beta^(n - m) cov(y_n, y_m).
TEST(FiniteMemory, ColouredCandidatesAreTheDenseQuadraticForm) {
  const std::uint64_t seed = test::test_seed(611);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  constexpr int kSamples = 120;
  constexpr double kMemory = 200.0;
  const double r = 0.7, q = 1.3;
  Jacobian f = Jacobian::Identity();
  f(kAngle, kAngle) = std::cos(0.2);
  f(kAngle, kRate) = std::sin(0.2);
  f(kRate, kAngle) = -std::sin(0.2);
  f(kRate, kRate) = std::cos(0.2);
  f(kOmega0, kDrift) = 0.1;
  State gain;
  for (int i = 0; i < kStateSize; ++i) gain(i) = 0.1 * normal(rng);
  gain(kOffset) = 0.05;
  const MeasurementRow h = measurement_row();
  const double beta = std::exp(-1.0 / (FiniteMemory::kLagTime * kMemory));
  const Jacobian a = Jacobian::Identity() - gain * h;

  for (int k = 0; k < FiniteMemory::kCandidates; ++k) {
    FiniteMemory memory(kMemory, 0.1);
    memory.set_coloured(true);
    memory.start(Covariance::Zero());
    const double phi = memory.candidate_phi(k);
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(kStateSize, kSamples);  // e = C v, columns: v_1..v_n
    Eigen::MatrixXd y_rows = Eigen::MatrixXd::Zero(kSamples, kSamples);  // y_m = Y_m v
    Eigen::MatrixXd sigma(kSamples, kSamples), sigma_white(kSamples, kSamples);
    for (int i = 0; i < kSamples; ++i) {
      for (int j = 0; j < kSamples; ++j) {
        sigma(i, j) = std::pow(phi, std::abs(i - j));
        sigma_white(i, j) = i == j ? r : 0.0;
      }
    }
    for (int n = 0; n < kSamples; ++n) {
      memory.predict(f, Covariance::Zero(), 1.0, r);
      memory.update(gain, r, 0.0);
      // Dense: the prior error F C, y_n = H F C v + v_n, then e_n = A F C - K v_n.
      const Eigen::MatrixXd prior = f * c;
      Eigen::RowVectorXd y = h * prior;
      y(n) += 1.0;
      y_rows.row(n) = y;
      const double unit_y = (y * sigma * y.transpose())(0, 0);
      const double white_y = (y * sigma_white * y.transpose())(0, 0);
      EXPECT_NEAR(memory.unit_innovation_variance(k), unit_y, 1e-12 * unit_y)
          << "candidate " << k << ", sample " << n;
      EXPECT_NEAR(memory.white_innovation_variance(), white_y, 1e-12 * white_y) << "sample " << n;
      double unit_lag = 0.0, white_lag = 0.0;
      for (int m = 0; m < n; ++m) {
        const double w = std::pow(beta, n - m);
        unit_lag += w * (y * sigma * y_rows.row(m).transpose())(0, 0);
        white_lag += w * (y * sigma_white * y_rows.row(m).transpose())(0, 0);
      }
      const double lag_scale = 1e-11 * std::max(1.0, std::abs(unit_lag));
      EXPECT_NEAR(memory.unit_lag_sum(k), unit_lag, lag_scale) << "candidate " << k << ", sample " << n;
      EXPECT_NEAR(memory.white_lag_sum(), white_lag, 1e-11 * std::max(1.0, std::abs(white_lag)));
      c = a * prior;
      c.col(n) -= gain;
      const Eigen::MatrixXd dense = c * (sigma_white + q * sigma) * c.transpose();
      const Covariance model = memory.covariance() + q * memory.unit_covariance(k);
      const double scale = dense.cwiseAbs().maxCoeff();
      EXPECT_LE((model - dense).cwiseAbs().maxCoeff(), 1e-12 * scale)
          << "candidate " << k << ", sample " << n;
    }
  }
}

// White (set_coloured(false)): no candidate is carried, the identification is empty, and the white covariance
// equals that of a coloured memory fed the same gains (the coloured part never touches it).
TEST(FiniteMemory, WhiteMemoryCarriesNoCandidates) {
  FiniteMemory white(200.0, 0.1), coloured(200.0, 0.1);
  coloured.set_coloured(true);
  white.start(Covariance::Identity());
  coloured.start(Covariance::Identity());
  State gain = State::Constant(0.01);
  for (int n = 0; n < 50; ++n) {
    white.predict(Jacobian::Identity(), Covariance::Zero(), 1.0, 1.0);
    coloured.predict(Jacobian::Identity(), Covariance::Zero(), 1.0, 1.0);
    white.update(gain, 1.0, 0.5);
    coloured.update(gain, 1.0, 0.5);
  }
  EXPECT_FALSE(white.coloured());
  EXPECT_TRUE(std::isnan(white.coloured_fit().offset_variance));
  EXPECT_EQ(white.unit_covariance(0).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(white.covariance(), coloured.covariance());
  EXPECT_TRUE(std::isfinite(coloured.coloured_fit().offset_variance));
}

}  // namespace
}  // namespace accelid::adaptive
