#include "accelid/estimate/lsq_coefficients.hpp"

#include <Eigen/QR>
#include <stdexcept>
#include <string>

namespace accelid {

Eigen::MatrixXd lsq_design_matrix(const OscillationBasis& basis, double dt, int window) {
  Eigen::MatrixXd h(window, 3);
  for (int j = 0; j < window; ++j) {
    const double tau = static_cast<double>(j - window + 1) * dt;
    h(j, 0) = 1.0;
    h.block<1, 2>(j, 1) = basis.at(tau).transpose();
  }
  return h;
}

LsqCoefficients lsq_coefficients(const OscillationBasis& basis, double dt, int window) {
  if (window < 3) {
    throw std::invalid_argument("window = " + std::to_string(window) +
                                " is out of range: must be >= 3 samples (3 unknowns)");
  }
  if (!(dt > 0.0)) throw std::invalid_argument("dt must be > 0 s");
  const Eigen::MatrixXd h = lsq_design_matrix(basis, dt, window);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(h);
  LsqCoefficients out;
  out.rank = static_cast<int>(qr.rank());
  const auto& r = qr.matrixR();
  out.condition = std::abs(r(0, 0) / r(2, 2));
  out.rows = CoefficientMatrix::Zero(3, window);
  if (out.rank < 3) return out;
  // Thin Q^T (3 x K), then R^{-1} Q^T by a triangular solve, then undo the column permutation.
  const Eigen::MatrixXd q_thin = qr.householderQ() * Eigen::MatrixXd::Identity(window, 3);
  const Eigen::MatrixXd r_inv_qt =
      r.topLeftCorner(3, 3).triangularView<Eigen::Upper>().solve(q_thin.transpose());
  out.rows = qr.colsPermutation() * r_inv_qt;
  return out;
}

}  // namespace accelid
