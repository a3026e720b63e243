// accelid/evaluate/crlb.hpp: the Cramer-Rao bounds every evaluated method is compared with (docs/theory.md 3.3).
//
// Reference window: `window_periods` damped periods of the TRUE parameters at t = 0 (2 periods = 1257 samples
// for the default element at 10 Hz), white Gaussian noise of std sigma = scenario.sigma (signal units).
//   * known:   w0 and xi known exactly, three unknowns (alpha_P, alpha_C, alpha_S). The model is linear, so the
//              bound is that of the least-squares window, sigma ||l_P|| = sigma sqrt([(H^T H)^{-1}]_11), from
//              lsq_coefficients with the true parameters (Kay, vol. I, sec. 4.3).
//   * unknown: the oscillation's rate and decay are estimated too, five unknowns
//              theta = (alpha_P, alpha_C, alpha_S, mu, lambda) of the damped sinusoid
//                  s(t) = alpha_P + alpha_C b_C(t) + alpha_S b_S(t),   b = e^{lambda t} (sin mu t, cos mu t)
//              (sinh/cosh near the unstable equilibrium; model/oscillation.hpp), whose Fisher matrix is
//              J^T J / sigma^2 with the K x 5 Jacobian
//                  J = [1, b_C, b_S, t e^{lambda t}(alpha_C cos mu t - alpha_S sin mu t), t (alpha_C b_C + alpha_S b_S)]
//              (cosh / sinh for the hyperbolic basis). (w0, xi) <-> (mu, lambda) is a smooth bijection, so the
//              bound on alpha_P is the same in either parametrisation (Kay, vol. I, sec. 3.8). docs/theory.md 3.3
//              gives +9 % over `known` for a 2-period window at A = 1800".
//              The amplitudes are those of the release, alpha_S = a(0), alpha_C = (a'(0) + xi a(0)) / mu with
//              a(0) = A sin(phase), a'(0) = A w0 cos(phase) (scenario.hpp). Scaling the amplitude scales the
//              last two columns only, so the bound does not depend on A (as long as A != 0); it depends on
//              the phase. The time origin does not matter either: a shift adds multiples of b_C, b_S (already
//              columns) to the last two columns.
// Both bounds use the white noise alone: coloured noise, outliers and quantisation are extra and make the
// ratio RMSE / bound exceed 1 for every method, as they should.
//
// Everything is computed by a column-pivoting QR of the column-equilibrated Jacobian, never the normal
// equations:  J D^{-1} P = Q R  =>  [(J^T J)^{-1}]_11 = ||R^{-T} P^T e_1||^2 / D_11^2.
//
// References: S. M. Kay, "Fundamentals of Statistical Signal Processing: Estimation Theory", Prentice-Hall
// 1993, ch. 3 (CRLB, sec. 3.8 reparametrisation) and 4.3 (linear model); the paper, "Algorithmic methods of
// high-precision determination of linear accelerations", as reconstructed in docs/theory.md 3.3.
#pragma once

#include <Eigen/Core>

#include "accelid/model/oscillation.hpp"
#include "accelid/simulate/scenario.hpp"
#include "accelid/types.hpp"

namespace accelid {

struct CramerRaoBounds {
  int window = 0;  ///< K of the reference window, samples
  double periods = 0.0;  ///< its length in damped periods of the true parameters
  double sigma = kNaN;  ///< white-noise std used, signal units
  double known = kNaN;  ///< std bound of alpha_P with w0, xi known, signal units
  double unknown = kNaN;  ///< std bound of alpha_P with w0, xi estimated too (NaN: amplitude 0 or rank < 5)

  /// unknown / known (docs/theory.md 3.3: about 1.09 for 2 periods).
  double inflation() const noexcept { return unknown / known; }
};

/// The two bounds for `scenario` (validated first) and a reference window of `window_periods` periods of the
/// true parameters (periods of 2 pi / w0 near the unstable equilibrium). Throws std::invalid_argument naming
/// "window_periods" unless it gives a window of >= 5 samples.
CramerRaoBounds cramer_rao_bounds(const Scenario& scenario, double window_periods = 2.0);

/// The K x 5 Jacobian J of the header comment for samples at t_j = j dt, j = 0..K-1, with the amplitudes
/// (alpha_C, alpha_S) referred to t = 0. Columns: alpha_P, alpha_C, alpha_S, mu (the rate), lambda.
Eigen::MatrixXd damped_sinusoid_jacobian(const OscillationBasis& basis, double dt, int window, double alpha_c,
                                         double alpha_s);

/// sigma sqrt([(J^T J)^{-1}]_11): the bound on the first parameter for white noise of std sigma, by pivoted QR
/// of the column-equilibrated J. NaN when J (K >= columns) is rank-deficient at a relative tolerance of 1e-10.
double crlb_first_parameter(const Eigen::MatrixXd& jacobian, double sigma);

}  // namespace accelid
