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

// The coloured memory (finite_memory.hpp, "Coloured sensor noise") against the dense quadratic form: with the
// error written as e_n = C v (v the noise values, C built from the same F and gains), its covariance is
// C Sigma C^T with Sigma = r I + q phi^|i-j| (AR(1) stationary from the start), and the prior innovation
// y_n = H e-_n + v_n has variance H F C Sigma C^T F^T H^T + 2 H F C Sigma_{:, n} + Sigma_nn.
TEST(FiniteMemory, ColouredCovarianceIsTheDenseQuadraticForm) {
  const std::uint64_t seed = test::test_seed(611);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  constexpr int kSamples = 120;
  const double r = 0.7, q = 1.3, phi = 0.93;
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

  FiniteMemory memory(1000.0, 0.1);
  memory.start(Covariance::Zero());
  memory.set_coloured_noise(phi);
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(kStateSize, kSamples);  // e = C v, columns: v_1..v_n
  Eigen::MatrixXd sigma(kSamples, kSamples);
  for (int i = 0; i < kSamples; ++i) {
    for (int j = 0; j < kSamples; ++j) sigma(i, j) = q * std::pow(phi, std::abs(i - j)) + (i == j ? r : 0.0);
  }
  const Jacobian a = Jacobian::Identity() - gain * h;
  for (int n = 0; n < kSamples; ++n) {
    memory.predict(f, Covariance::Zero(), 1.0, r);
    memory.update(gain, r);
    // Dense: the prior error F C, then e_n = A F C - K v_n.
    const Eigen::MatrixXd prior = f * c;
    const Eigen::RowVectorXd hp = h * prior;
    const double y_variance =
        (hp * sigma * hp.transpose())(0, 0) + 2.0 * (hp * sigma.col(n))(0, 0) + sigma(n, n);
    const double y_model = memory.white_innovation_variance() + q * memory.unit_innovation_variance();
    EXPECT_NEAR(y_model, y_variance, 1e-12 * y_variance) << "sample " << n;
    c = a * prior;
    c.col(n) -= gain;
    const Eigen::MatrixXd dense = c * sigma * c.transpose();
    const Covariance model = memory.covariance() + q * memory.unit_covariance();
    const double scale = dense.cwiseAbs().maxCoeff();
    EXPECT_LE((model - dense).cwiseAbs().maxCoeff(), 1e-12 * scale) << "sample " << n;
  }
  // White again: the unit part is dropped and the covariance is the white form's.
  memory.set_coloured_noise(0.0);
  EXPECT_FALSE(memory.coloured());
  EXPECT_EQ(memory.unit_covariance().cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace accelid::adaptive
