// accelid/estimate/lsq_coefficients.hpp: the paper's constant least-squares coefficients (MODEL.md 3.1).
//
// Over a window of K samples at local times tau_j = (j - K + 1) dt, j = 0..K-1 (column K-1 is the newest
// sample, tau = 0), the model is alpha*_j = alpha_P + alpha_C b_C(tau_j) + alpha_S b_S(tau_j) + v_j with the
// basis of model/oscillation.hpp, i.e. H = [1, b_C(tau_j), b_S(tau_j)] (K x 3). The coefficients are the rows
// of the pseudo-inverse, L = (H^T H)^{-1} H^T = [l_P; l_C; l_S] (3 x K), computed from a column-pivoting
// Householder QR of H (never the normal equations): H P = Q R  =>  L = P R^{-1} Q^T.
// Because the span of {b_C, b_S} is invariant under a time shift, l_P does not depend on where the window
// sits (MODEL.md 3.2); l_C, l_S give the amplitudes at the newest sample (the convention of types.hpp).
// Cramer-Rao bound for white noise of std sigma and known parameters: sigma ||l_P|| = sigma sqrt([(H^T H)^-1]_11).
#pragma once

#include <Eigen/Core>
#include <complex>

#include "accelid/model/oscillation.hpp"

namespace accelid {

using CoefficientMatrix = Eigen::Matrix<double, 3, Eigen::Dynamic>;

struct LsqCoefficients {
  CoefficientMatrix rows;  ///< 3 x K: l_P, l_C, l_S (zero where rank-deficient)
  int rank = 0;            ///< numerical rank of H (3 when alpha_P is separable)
  double condition = 0.0;  ///< |R_11 / R_33| of the pivoted QR (a cheap condition estimate)

  bool full_rank() const noexcept { return rank == 3; }
  /// ||l_P||: the noise gain; times sigma it is the CRLB of alpha_P for the window.
  double noise_gain() const { return rows.row(0).norm(); }
};

/// The H matrix of the window (K x 3), local time origin at the newest sample.
Eigen::MatrixXd lsq_design_matrix(const OscillationBasis& basis, double dt, int window);

/// Coefficients for a window of `window` >= 3 samples; throws std::invalid_argument for window < 3 or a
/// non-positive dt. Rank deficiency is reported in `rank` (not thrown).
LsqCoefficients lsq_coefficients(const OscillationBasis& basis, double dt, int window);
inline LsqCoefficients lsq_coefficients(const OscillatorParameters& p, int window) {
  return lsq_coefficients(oscillation_basis(p), p.dt, window);
}

}  // namespace accelid
