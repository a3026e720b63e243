// accelid/estimate/lsq/lsq_analysis.hpp: what a sliding-LSQ window costs and what it passes (docs/theory.md 3.2-3.4).
//
// Everything here is off-line analysis of the constant coefficients of lsq_coefficients.hpp (it allocates;
// nothing is meant for the per-sample path):
//   * the Cramer-Rao bound of alpha_P for the window, sigma ||l_P|| = sigma sqrt(g11), g11 = [(H^T H)^{-1}]_11,
//     and its inflation over the whole-period value sigma / sqrt(K): sqrt(K g11) >= 1, with equality exactly
//     when l_P = 1/K, i.e. for whole periods and xi = 0 (Cauchy-Schwarz, since sum_j l_P,j = 1);
//   * the transfer function of each output filter, H_P(s) = sum_j l_P,j e^{s tau_j} (tau_j = (j - K + 1) dt
//     <= 0: our current-time origin; the magnitude does not depend on the origin). On the imaginary axis,
//     s = i W, it is the frequency response of docs/theory.md 3.4. For a signal A e^{lambda_t t} sin(W t + phi)
//     the alpha_P estimate is off by Im(A_n e^{i phi_n} H_P(lambda_t + i W)), A_n and phi_n being the amplitude
//     and phase at the newest sample, so the worst case over phase is A_n |H_P(lambda_t + i W)|. With the
//     model's own s = lambda + i mu, H_P = 0 (the oscillation is annihilated) and H_P(0) = 1;
//   * window length from seconds (K = round(T / dt)) or from whole damped periods
//     (K = round(m 2 pi / (w dt))), and the window length in periods, K w dt / (2 pi);
//   * the amplitude conventions. Our estimators report (alpha_C, alpha_S) at the newest sample (types.hpp).
//     Because b(tau + d) = M(d) b(tau) for the 2 x 2 shift matrix
//         M(d) = e^{lambda d} [[cos mu d, sin mu d], [-sin mu d, cos mu d]]       (trigonometric)
//         M(d) = e^{lambda d} [[cosh nu d, sinh nu d], [sinh nu d, cosh nu d]]    (hyperbolic),
//     amplitudes referred to an origin o become M(d)^T (alpha_C, alpha_S) when referred to o + d. docs/theory.md
//     3.2's window-local convention (t'_j = j dt, j = 1..K, origin one step before the oldest sample) is
//     d = -K dt; the absolute time axis (origin t = 0, newest sample at t_n) is d = -t_n. The latter grows as
//     e^{xi t_n} and overflows for xi t_n > ~700: inherent to that convention, not a rounding problem.
//
// Reference: "Algorithmic methods of high-precision determination of linear accelerations" (LS method with
// constant coefficients), docs/theory.md 3.2 (phase convention), 3.3 (CRB, inflation table) and 3.4 (mismatch
// bias, frequency response); Kay, Fundamentals of Statistical Signal Processing: Estimation Theory, ch. 3-4
// (the CRLB of the linear Gaussian model is sigma^2 (H^T H)^{-1}).
#pragma once

#include <complex>

#include "accelid/estimate/lsq/lsq_coefficients.hpp"

namespace accelid {

/// Which output filter (row of L) a function looks at.
enum class LsqOutput : int { kAlphaP = 0, kAlphaC = 1, kAlphaS = 2 };

/// sigma ||l_P||: the standard deviation of alpha_P_hat for white noise of std `sigma` (= the CRLB).
double lsq_crlb(const LsqCoefficients& coefficients, double sigma);
/// sqrt(K g11) = sqrt(K) ||l_P||: how much the bound exceeds sigma / sqrt(K); >= 1, 1 for whole periods (xi = 0).
double lsq_inflation(const LsqCoefficients& coefficients);

/// Transfer function sum_j l_j e^{s tau_j} of output `output` at the complex rate `s` (1/s), tau_j <= 0.
std::complex<double> lsq_response(const LsqCoefficients& coefficients, double dt, std::complex<double> s,
                                  LsqOutput output = LsqOutput::kAlphaP);
/// Frequency response H(i W) at the angular frequency `omega` (rad/s): docs/theory.md 3.4's H_P(W) for kAlphaP.
inline std::complex<double> lsq_frequency_response(const LsqCoefficients& coefficients, double dt,
                                                   double omega, LsqOutput output = LsqOutput::kAlphaP) {
  return lsq_response(coefficients, dt, {0.0, omega}, output);
}

/// Window length K dt / T in damped periods T = 2 pi / w (0 near the unstable equilibrium: no period).
double lsq_window_periods(const OscillatorParameters& params, int window) noexcept;
/// True when the window is shorter than one damped period (stable equilibrium only): the CRLB inflates
/// quickly below one period (docs/theory.md 3.3) and the estimate is sensitive to model mismatch.
bool lsq_window_shorter_than_period(const OscillatorParameters& params, int window) noexcept;
/// K = round(seconds / dt); throws std::invalid_argument naming "window_s" unless K >= 3.
int lsq_window_from_seconds(const OscillatorParameters& params, double seconds);
/// K = round(periods T / dt); stable equilibrium only; throws std::invalid_argument naming "window_periods"
/// unless periods > 0 and K >= 3.
int lsq_window_from_periods(const OscillatorParameters& params, double periods);

/// The shift matrix M(d) with b(tau + d) = M(d) b(tau), b = (b_C, b_S) of model/oscillation.hpp.
Matrix2 basis_shift(const OscillationBasis& basis, double d) noexcept;
/// (alpha_C, alpha_S) referred to origin o, re-expressed for origin o + d: M(d)^T (alpha_C, alpha_S).
Vector2 shift_amplitude_origin(const OscillationBasis& basis, const Vector2& amplitudes, double d) noexcept;
/// Current-time amplitudes (newest sample) -> docs/theory.md 3.2's window-start convention (t'_j = j dt, j = 1..K).
Vector2 amplitudes_at_window_start(const OscillationBasis& basis, double dt, int window,
                                   const Vector2& current) noexcept;
/// Current-time amplitudes at the absolute time `t_now` (s) -> amplitudes referred to t = 0.
Vector2 amplitudes_at_absolute_origin(const OscillationBasis& basis, double t_now,
                                      const Vector2& current) noexcept;

/// Everything `accelid coefficients` prints about one window besides the coefficients themselves.
struct LsqWindowSummary {
  int window = 0;  ///< K, samples
  double seconds = 0.0;  ///< K dt, s
  double periods = 0.0;  ///< K dt / T (0 near the unstable equilibrium)
  bool shorter_than_period = false;  ///< the warning of lsq_window_shorter_than_period
  int rank = 0;  ///< numerical rank of H; < 3: alpha_P not separable
  double condition = 0.0;  ///< |R_11 / R_33| of the equilibrated, pivoted QR
  double noise_gain = 0.0;  ///< ||l_P|| (times sigma: the CRLB)
  double inflation = 0.0;  ///< sqrt(K) ||l_P||
  double sum_l_p = 0.0;  ///< sum_j l_P,j (1 when full rank: the DC gain H_P(0))
};
LsqWindowSummary summarise_lsq_window(const OscillatorParameters& params,
                                      const LsqCoefficients& coefficients);

}  // namespace accelid
