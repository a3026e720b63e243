// accelid/estimate/lsq/lsq_coefficients.hpp: the paper's constant least-squares coefficients (docs/theory.md 3.1).
//
// Over a window of K samples at local times tau_j = (j - K + 1) dt, j = 0..K-1 (column K-1 is the newest
// sample, tau = 0), the model is alpha*_j = alpha_P + alpha_C b_C(tau_j) + alpha_S b_S(tau_j) + v_j with the
// basis of model/oscillation.hpp, i.e. H = [1, b_C(tau_j), b_S(tau_j)] (K x 3). The coefficients are the rows
// of the pseudo-inverse, L = (H^T H)^{-1} H^T = [l_P; l_C; l_S] (3 x K), computed from a column-pivoting
// Householder QR of the column-equilibrated H (never the normal equations):
//     H D^{-1} P = Q R   =>   L = D^{-1} P R^{-1} Q^T,    D = diag(column norms of H).
// The equilibration makes the rank decision scale-free: the unit-norm columns are compared with each other,
// not with how large b_C, b_S happen to be for this w, xi and window (they grow into the past when xi > 0
// or near the unstable equilibrium).
// Because the span of {b_C, b_S} is invariant under a time shift, l_P does not depend on where the window
// sits (docs/theory.md 3.2); l_C, l_S give the amplitudes at the newest sample (the convention of types.hpp).
// Cramer-Rao bound for white noise of std sigma and known parameters: sigma ||l_P|| = sigma sqrt([(H^T H)^-1]_11).
//
// Reference: "Algorithmic methods of high-precision determination of linear accelerations" (the LS method
// with constant coefficients l_{P,j}, l_{C,j}, l_{S,j}); docs/theory.md 3.1-3.3. QR least squares and rank
// revealing: Golub & Van Loan, Matrix Computations, 4th ed., sections 5.3.3 and 5.4.2.
#pragma once

#include <Eigen/Core>
#include <complex>

#include "accelid/model/oscillation.hpp"

namespace accelid {

using CoefficientMatrix = Eigen::Matrix<double, 3, Eigen::Dynamic>;

/// Default relative rank threshold: H is rank deficient when |R_33 / R_11| of the pivoted QR of the
/// column-equilibrated H is below it. Why 1e-8 (about sqrt(machine epsilon)): the computed coefficients carry
/// a relative error of about eps / rcond, so below this threshold fewer than half of double's digits would be
/// correct, and a CRLB inflated by more than ~1e8 is no estimate of alpha_P anyway.
inline constexpr double kDefaultRankTolerance = 1e-8;

struct LsqCoefficients {
  CoefficientMatrix rows;  ///< 3 x K: l_P, l_C, l_S (zero where alpha_P is not separable, or silent_column's)
  int rank = 0;  ///< numerical rank of H
  double condition = 0.0;  ///< |R_11 / R_33| of the pivoted QR of the column-equilibrated H (cheap estimate)
  /// An oscillation column that is zero at every sample (1: b_C, 2: b_S), or -1. At w dt an odd multiple of pi,
  /// sin(w tau_j) = 0 at every sample: alpha_C does not enter the samples, so it is not identifiable but not
  /// needed either. It is reported as 0 and alpha_P and alpha_S are fitted without it (rank 2, separable).
  /// Even multiples of pi alias the cosine onto the offset instead: rank 2 with no silent column.
  int silent_column = -1;

  bool full_rank() const noexcept { return rank == 3; }
  /// alpha_P can be told from the oscillation: rank 3, or rank 2 with a silent column.
  bool separable() const noexcept { return rank == 3 || (rank == 2 && silent_column > 0); }
  /// Number of samples K in the window.
  int window() const noexcept { return static_cast<int>(rows.cols()); }
  /// ||l_P||: the noise gain; times sigma it is the CRLB of alpha_P for the window.
  double noise_gain() const { return rows.row(0).norm(); }
  /// (H^T H)^{-1} = L L^T: the covariance of (alpha_P, alpha_C, alpha_S) for unit white noise.
  Matrix3 unit_covariance() const { return rows * rows.transpose(); }
};

/// Scales the columns of `h` (K x 3, columns [1, b_C, b_S]) to unit norm in place and returns the scales D
/// (original H = scaled H * diag(D)). An oscillation column whose norm is at most `rank_tolerance` times
/// ||(b_C, b_S)|| is zero to rounding (e.g. sin(w tau_j) for w dt = pi) and is set to exactly 0 instead of
/// being blown up to a unit column of rounding noise, so the rank test sees it. A zero column gets scale 1.
/// Allocation-free (used on the per-sample gap path of sliding_lsq.hpp).
Vector3 equilibrate_lsq_columns(Eigen::Ref<Eigen::MatrixXd> h, double rank_tolerance) noexcept;

/// The H matrix of the window (K x 3), local time origin at the newest sample.
Eigen::MatrixXd lsq_design_matrix(const OscillationBasis& basis, double dt, int window);

/// Coefficients for a window of `window` >= 3 samples; throws std::invalid_argument for window < 3, a window
/// over which the basis overflows (unstable equilibrium, (nu + xi) K dt > ~700), a non-positive dt or a
/// rank_tolerance outside (0, 1). Rank deficiency is reported in `rank` (not thrown).
LsqCoefficients lsq_coefficients(const OscillationBasis& basis, double dt, int window,
                                 double rank_tolerance = kDefaultRankTolerance);
inline LsqCoefficients lsq_coefficients(const OscillatorParameters& p, int window,
                                        double rank_tolerance = kDefaultRankTolerance) {
  return lsq_coefficients(oscillation_basis(p), p.dt, window, rank_tolerance);
}

}  // namespace accelid
