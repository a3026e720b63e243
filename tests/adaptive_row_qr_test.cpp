// Tests of the row-by-row QR least squares (adaptive_row_qr.hpp) against Eigen's pivoted Householder QR.
#include "accelid/estimate/adaptive/adaptive_row_qr.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <random>

#include "test_util.hpp"

namespace accelid {
namespace {

// A tall, well-conditioned random system with columns of very different scales (as in the fits:
// d a / d a0 ~ 1 next to d a / d w0 ~ A t).
struct System {
  Eigen::MatrixXd j;
  Eigen::VectorXd r;
};

System random_system(std::uint64_t seed, int rows) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  System s{Eigen::MatrixXd(rows, 5), Eigen::VectorXd(rows)};
  const Eigen::Matrix<double, 1, 5> column_scale(1.0, 1e-3, 1e2, 1e-6, 10.0);
  for (int i = 0; i < rows; ++i) {
    for (int k = 0; k < 5; ++k) s.j(i, k) = normal(rng) * column_scale(k);
    s.r(i) = normal(rng);
  }
  return s;
}

RowQr<5> factorise(const System& s) {
  RowQr<5> qr;
  for (int i = 0; i < s.j.rows(); ++i) qr.add_row(s.j.row(i), s.r(i));
  return qr;
}

// Both are backward-stable QR solutions of a system with condition ~1e8 (column scales 1e-6 .. 1e2), so
// they agree to ~cond * eps = 2e-8 relative; the residual and the Gram inverse to ~1e-12 / ~1e-8.
TEST(AdaptiveRowQr, MatchesHouseholderLeastSquares) {
  const std::uint64_t seed = test::test_seed(71);
  ACCELID_SEED_TRACE(seed);
  const System s = random_system(seed, 400);
  const RowQr<5> qr = factorise(s);
  ASSERT_TRUE(qr.full_rank());
  EXPECT_EQ(qr.rows(), 400);
  const Eigen::VectorXd reference = s.j.colPivHouseholderQr().solve(s.r);
  const Eigen::Matrix<double, 5, 1> x = qr.solve();
  EXPECT_LE(test::relative_difference(x, reference), 1e-7);
  EXPECT_NEAR(qr.residual_ssq(), (s.j * reference - s.r).squaredNorm(), 1e-10 * s.r.squaredNorm());
  const Eigen::MatrixXd gram = s.j.transpose() * s.j;
  const Eigen::MatrixXd gram_inverse = gram.ldlt().solve(Eigen::MatrixXd::Identity(5, 5));
  EXPECT_LE(test::relative_difference(qr.inverse_gram(), gram_inverse), 1e-6);
  EXPECT_LE(test::relative_difference(qr.column_norms(), s.j.colwise().norm().transpose().eval()), 1e-12);
}

// A zero column is a parameter held fixed: the leading-block solution is the least-squares solution of
// the other columns, and the full system reports rank deficiency.
TEST(AdaptiveRowQr, LeadingBlockHoldsTheLastParameterFixed) {
  const std::uint64_t seed = test::test_seed(72);
  ACCELID_SEED_TRACE(seed);
  System s = random_system(seed, 200);
  s.j.col(4).setZero();
  const RowQr<5> qr = factorise(s);
  EXPECT_FALSE(qr.full_rank());
  ASSERT_TRUE(qr.full_rank(4));
  const Eigen::VectorXd reference = s.j.leftCols(4).colPivHouseholderQr().solve(s.r);
  const Eigen::Matrix<double, 5, 1> x = qr.solve(4);
  EXPECT_LE(test::relative_difference(x.head(4).eval(), reference), 1e-7);
  EXPECT_EQ(x(4), 0.0);
  const Eigen::Matrix<double, 5, 5> inverse = qr.inverse_gram(4);
  EXPECT_EQ(inverse.row(4).cwiseAbs().sum(), 0.0);
  const Eigen::MatrixXd gram = s.j.leftCols(4).transpose() * s.j.leftCols(4);
  EXPECT_LE(test::relative_difference(inverse.topLeftCorner(4, 4).eval(),
                                      gram.ldlt().solve(Eigen::MatrixXd::Identity(4, 4)).eval()),
            1e-6);
}

TEST(AdaptiveRowQr, ParallelColumnsAreRankDeficient) {
  const std::uint64_t seed = test::test_seed(73);
  ACCELID_SEED_TRACE(seed);
  System s = random_system(seed, 100);
  s.j.col(2) = 3.0 * s.j.col(0);
  EXPECT_FALSE(factorise(s).full_rank());
}

// Damping rows sqrt(lambda) D e_i with rhs 0 turn the solution into the Levenberg-Marquardt step
// (J^T J + lambda D^2)^{-1} J^T r (More 1978, eq. 2.2); a second formulation through the normal equations.
TEST(AdaptiveRowQr, DampingRowsGiveTheLevenbergMarquardtStep) {
  const std::uint64_t seed = test::test_seed(74);
  ACCELID_SEED_TRACE(seed);
  const System s = random_system(seed, 300);
  RowQr<5> qr = factorise(s);
  const double lambda = 0.3;
  const Eigen::Matrix<double, 5, 1> d = qr.column_norms();
  for (int i = 0; i < 5; ++i) {
    RowQr<5>::Row row = RowQr<5>::Row::Zero();
    row(i) = std::sqrt(lambda) * d(i);
    qr.add_row(row, 0.0);
  }
  const Eigen::MatrixXd normal = s.j.transpose() * s.j + lambda * Eigen::MatrixXd(d.cwiseAbs2().asDiagonal());
  const Eigen::VectorXd reference = normal.ldlt().solve(s.j.transpose() * s.r);
  EXPECT_LE(test::relative_difference(qr.solve(), reference), 1e-9);
}

}  // namespace
}  // namespace accelid
