// accelid/estimate/adaptive/adaptive_row_qr.hpp: least squares by a QR factorisation built one row at a time.
//
// Purpose. The batch fits of the adaptive estimator (adaptive_fit.hpp) solve linear least-squares problems
// min_x ||J x - r||^2 with a handful of columns (3 for the damped-sinusoid search, 5 for Gauss-Newton /
// Levenberg-Marquardt) and thousands of rows that are generated while integrating the model. Storing J is
// unnecessary: each row is rotated into the triangular factor as it arrives (Givens rotations), so
//     Q^T [J | r] = [[U, d], [0, e]],   x = U^{-1} d,   ||J x - r||^2 = ||e||^2 = residual_ssq().
// This is the QR route (never the normal equations) with O(N^2) fixed storage, no
// allocation, and the numerical behaviour of Householder QR (orthogonal transformations only).
// Covariance of the solution for white residuals of std sigma: sigma^2 (J^T J)^{-1} = sigma^2 U^{-1} U^{-T},
// obtained by triangular solves.
// Levenberg-Marquardt damping lambda ||D x||^2 is "adding the rows sqrt(lambda) D_i e_i with rhs 0" to a copy.
//
// Real-time guarantees: fixed-size, noexcept, no allocation; add_row costs about 3 N^2 flops and N sqrt.
// Stability: orthogonal updates are backward stable (Golub & Van Loan 4th ed., 5.1.8-5.1.10, 5.2.5); rank is
// judged from |U_ii| / ||J e_i|| (scale-free; no pivoting, which is adequate for the 3-5 column systems here,
// whose columns are never nearly parallel in a well-posed fit).
// Reference: G. H. Golub, C. F. Van Loan, "Matrix Computations", 4th ed., 2013, sections 5.1.8 (Givens),
// 5.3 (least squares by QR), 6.5.1 (updating by rows); J. J. More, "The Levenberg-Marquardt algorithm:
// implementation and theory", Lecture Notes in Mathematics 630, 1978 (damping rows).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace accelid {

template <int N>
class RowQr {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  using Row = Eigen::Matrix<double, 1, N>;
  using Matrix = Eigen::Matrix<double, N, N>;

  RowQr() noexcept { reset(); }

  void reset() noexcept {
    u_.setZero();
    d_.setZero();
    residual_ssq_ = 0.0;
    rows_ = 0;
  }

  /// Rotates the row (j, r), i.e. the equation j x = r, into the factorisation.
  void add_row(const Row& j, double r) noexcept {
    // Plain arrays: this is the innermost loop of every fit (thousands of rows per iteration), and the
    // column-major U is walked along its rows.
    double row[N];
    for (int i = 0; i < N; ++i) row[i] = j(i);
    double* u = u_.data();
    for (int i = 0; i < N; ++i) {
      if (row[i] == 0.0) continue;
      // Givens rotation in the plane (i, new row) that zeroes row[i] against U(i, i).
      double& diagonal = u[i + N * i];
      const double radius = std::sqrt(diagonal * diagonal + row[i] * row[i]);
      const double c = diagonal / radius;
      const double s = row[i] / radius;
      diagonal = radius;
      for (int k = i + 1; k < N; ++k) {
        double& upper = u[i + N * k];
        const double old_upper = upper;
        upper = c * old_upper + s * row[k];
        row[k] = c * row[k] - s * old_upper;
      }
      const double old_d = d_(i);
      d_(i) = c * old_d + s * r;
      r = c * r - s * old_d;
    }
    residual_ssq_ += r * r;
    ++rows_;
  }

  /// Number of rows added.
  long rows() const noexcept { return rows_; }
  /// The triangular factor U (upper).
  const Matrix& u() const noexcept { return u_; }
  /// Q^T r, the first N entries.
  const Vector& rhs() const noexcept { return d_; }
  /// ||J x_ls - r||^2 at the least-squares solution.
  double residual_ssq() const noexcept { return residual_ssq_; }
  /// Column norms of J (equal to those of U, since Q is orthogonal).
  Vector column_norms() const noexcept { return u_.colwise().norm().transpose(); }

  /// True when every |U_ii| > tolerance * ||J e_i||, i < m. |U_ii| / ||J e_i|| is the sine of the angle
  /// between column i and the span of the columns before it, so the test does not depend on column scaling.
  /// `m` <= N restricts everything to the leading m columns (the QR of J's first m columns is U's leading
  /// block), which is how a parameter is held fixed: its column is zero and it is left out.
  bool full_rank(int m = N, double tolerance = kDefaultRankTolerance) const noexcept {
    const Vector norms = column_norms();
    for (int i = 0; i < m; ++i) {
      if (!(std::abs(u_(i, i)) > tolerance * norms(i))) return false;
    }
    return true;
  }
  /// The least-squares solution for the leading m columns (the others 0); call only when full_rank(m).
  Vector solve(int m = N) const noexcept {
    Vector x = Vector::Zero();
    x.head(m) = d_.head(m);
    u_.topLeftCorner(m, m).template triangularView<Eigen::Upper>().solveInPlace(x.head(m));
    return x;
  }
  /// (J^T J)^{-1} = U^{-1} U^{-T} of the leading m columns (zero elsewhere), by triangular solves; call only
  /// when full_rank(m).
  Matrix inverse_gram(int m = N) const noexcept {
    Matrix u_inv = Matrix::Identity();
    u_.topLeftCorner(m, m).template triangularView<Eigen::Upper>().solveInPlace(u_inv.topLeftCorner(m, m));
    Matrix out = Matrix::Zero();
    out.topLeftCorner(m, m) = u_inv.topLeftCorner(m, m) * u_inv.topLeftCorner(m, m).transpose();
    return out;
  }

  /// A sine of 1e-8 inflates that parameter's variance by 1e16: no information left in double precision,
  /// while it is still far above the round-off of the rotations (about 1e-16 relative).
  static constexpr double kDefaultRankTolerance = 1e-8;

 private:
  Matrix u_;
  Vector d_;
  double residual_ssq_ = 0.0;
  long rows_ = 0;
};

}  // namespace accelid
