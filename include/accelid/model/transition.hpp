// accelid/model/transition.hpp: the two linear state models of the paper, their continuous matrices A,
// measurement rows C and discrete transition matrices Phi = e^{A dt} (docs/theory.md 2.2, 2.3; paper eqs. (3)-(6),
// (13), (15)).
//
// Approach 2, `StateModel::kOde` (docs/theory.md 2.2, ordering (a)): x = [alpha, alpha', R], z = alpha = C x,
//     A_N = [[0, 1, 0], [-w0^2, -2 xi, +w0^2], [0, 0, 0]]     (stable equilibrium, a'' + 2 xi a' + w0^2 a = 0)
//     A_S = [[0, 1, 0], [+w0^2, -2 xi, -w0^2], [0, 0, 0]]     (unstable,           a'' + 2 xi a' - w0^2 a = 0)
//     C = [1 0 0]
// with a = alpha - R the oscillation alpha_ZM.
//
// Approach 1 (docs/theory.md 2.3): x = [alpha_ZM, R, beta~], z = alpha_ZM + R = C x with the printed
// C = [1 1 0] (eq. (6)). The second gimbal angle is rescaled, beta~ = beta sqrt(w_p / w_h), and the precession
// constants are chosen from w0, xi alone (w_p w_h = w0^2). Two realisations of the damping:
//   `StateModel::kPrecession` (default), damping in tilt (d_a = 0, d_b = 2 xi): the damping torque follows
//   beta, which does not change sign between the equilibria,
//     A_N = [[0, 0, w0], [0, 0, 0], [-w0, 0, -2 xi]]      A_S = [[0, 0, w0], [0, 0, 0], [+w0, 0, -2 xi]]
//   Eliminating beta~ (alpha_ZM' = w0 beta~, beta~' = -/+ w0 alpha_ZM - 2 xi beta~) gives
//     alpha_ZM'' + 2 xi alpha_ZM' +/- w0^2 alpha_ZM = 0,
//   equation (1) linearised about either equilibrium, exactly as approach 2.
//   `StateModel::kPrecessionAzimuth`, the paper-literal damping in azimuth (d_a = 2 xi, d_b = 0): the damping
//   follows the directive term sin(alpha) and flips sign with it, as the paper remarks about its "xi w" element,
//     A_N = [[-2 xi, 0, w0], [0, 0, 0], [-w0, 0, 0]]      A_S = [[+2 xi, 0, w0], [0, 0, 0], [+w0, 0, 0]]
//   near N: alpha_ZM'' + 2 xi alpha_ZM' + w0^2 alpha_ZM = 0 (identical to approach 2); near S:
//   alpha_ZM'' - 2 xi alpha_ZM' - w0^2 alpha_ZM = 0, ANTI-damped (eigenvalues xi +/- nu, nu = sqrt(w0^2 + xi^2),
//   where equation (1) has -xi +/- nu). Near the unstable equilibrium it is not equation (1): a filter built
//   on it fits data of equation (1) only with a bias (the CLI warns when it is chosen there).
// Near the stable equilibrium all three models give the same measured motion.
//
// Closed form (both models, both equilibria, damped and undamped). Each A has a 2x2 oscillation block M
// (rows/columns {0,1} for kOde, {0,2} for kPrecession); with tau = tr(M)/2 and D = det(M), Cayley-Hamilton
// gives (docs/theory.md 2.3, "General rule")
//     D > tau^2:  e^{M t} = e^{tau t} [cos(mu t) I + sin(mu t)/mu (M - tau I)],   mu = sqrt(D - tau^2)
//     D < tau^2:  e^{M t} = e^{tau t} [cosh(nu t) I + sinh(nu t)/nu (M - tau I)], nu = sqrt(tau^2 - D)
//     D = tau^2:  e^{M t} = e^{tau t} [I + t (M - tau I)]                        (the common limit)
// and, with p = e^{M dt},
//     kOde:        Phi = [[p11, p12, 1 - p11], [p21, p22, -p21], [0, 0, 1]]      (docs/theory.md 2.2)
//     kPrecession: Phi = [[p11, 0, p12], [0, 1, 0], [p21, 0, p22]]
// For xi = 0 these are exactly the undamped trigonometric/hyperbolic matrices (the paper's (15)); no
// separate code path is needed because E = e^0 = 1 and every xi term vanishes identically.
//
// Series (13): Phi_N = sum_{n=0}^{N} (A dt)^n / n!, with N the highest power kept (the count docs/theory.md 2.2's
// truncation table uses: at w0 dt = 0.1, dt = 1 s, xi = 0.005 the max error is 6.6e-3 for N = 1, 1.6e-3 for
// N = 2, 9.1e-6 for N = 3, 8.0e-7 for N = 4, 1.9e-10 for N = 6). It exists so the paper's truncation error can
// be studied; use the closed form in production.
//
// References: paper eqs. (1), (3)-(6), (13), (15) as numbered in docs/theory.md; C. Moler, C. Van Loan, "Nineteen
// dubious ways to compute the exponential of a matrix, twenty-five years later", SIAM Review 45(1), 2003,
// sec. 3 (Taylor series) and sec. 8 (Cayley-Hamilton methods).
#pragma once

#include <string_view>

#include "accelid/model/oscillation.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

/// Which state vector the filter carries (see the file comment).
enum class StateModel {
  kOde,  ///< approach 2: x = [alpha, alpha', R], C = [1 0 0]
  kPrecession,  ///< approach 1, damping in tilt: x = [alpha_ZM, R, beta~], C = [1 1 0]; equation (1)
  kPrecessionAzimuth  ///< approach 1, the paper-literal damping in azimuth: anti-damped near S
};

/// How Phi = e^{A dt} is computed.
enum class PhiMethod {
  kClosedForm,  ///< Cayley-Hamilton closed form, exact to rounding
  kSeries  ///< truncated Taylor series (13) with `series_terms` powers
};

/// The Phi method and, for the series, its highest power N (1 <= N <= kMaxSeriesTerms).
struct PhiChoice {
  PhiMethod method = PhiMethod::kClosedForm;  ///< closed form (default) or truncated series
  int series_terms = 6;  ///< N, the highest power of (A dt) kept; used by kSeries only

  /// Throws std::invalid_argument naming "series_terms" and the valid range when kSeries has a bad N.
  void validate() const;
};

/// The largest N accepted: beyond it the series is converged to rounding for any |A dt| < 1, so a larger
/// value is a mistake, not a study.
inline constexpr int kMaxSeriesTerms = 30;

/// Index of R in the state vector (2 for kOde, 1 for kPrecession).
constexpr int r_index(StateModel model) noexcept { return model == StateModel::kOde ? 2 : 1; }

/// Parses "ode", "precession" or "precession-azimuth"; throws std::invalid_argument naming `what` and the
/// accepted words.
StateModel parse_state_model(std::string_view text, std::string_view what = "model");
/// Parses "closed" or "series:N" (N an integer in [1, kMaxSeriesTerms]); throws naming `what`.
PhiChoice parse_phi_choice(std::string_view text, std::string_view what = "phi");
std::string_view to_string(StateModel model) noexcept;

/// The 2x2 oscillation block M of A (see the file comment); its eigenvalues are those of the motion.
Matrix2 oscillation_block(StateModel model, const OscillatorParameters& p) noexcept;
/// The continuous system matrix A (3x3) near p.equilibrium.
Matrix3 continuous_matrix(StateModel model, const OscillatorParameters& p) noexcept;
/// The measurement row C: [1 0 0] (kOde) or [1 1 0] (kPrecession).
RowVector3 measurement_row(StateModel model) noexcept;

/// e^{M t} of any real 2x2 matrix by Cayley-Hamilton (trigonometric, hyperbolic or critical case).
Matrix2 exp_2x2(const Matrix2& m, double t) noexcept;
/// Phi = e^{A dt} in closed form (p.dt is the step).
Matrix3 transition_closed_form(StateModel model, const OscillatorParameters& p) noexcept;
/// Phi_N = sum_{n=0}^{N} (A dt)^n / n!, the paper's series (13) truncated after the power N = terms >= 0.
Matrix3 transition_series(StateModel model, const OscillatorParameters& p, int terms) noexcept;
/// Phi by the chosen method.
Matrix3 transition_matrix(StateModel model, const OscillatorParameters& p, const PhiChoice& choice = {});

/// The oscillation basis of the model's own eigen-structure: lambda = tr(M)/2 and rate mu (stable) or nu
/// (unstable). For kOde and kPrecession this equals oscillation_basis(p); for kPrecessionAzimuth near S
/// lambda = +xi (anti-damped).
OscillationBasis oscillation_basis(StateModel model, const OscillatorParameters& p) noexcept;

/// The oscillation state (alpha_ZM, alpha_ZM') carried by x in `model`'s coordinates:
/// kOde: (x0 - x2, x1); approach 1: (x0, M00 x0 + M01 x2).
Vector2 oscillation_state(StateModel model, const Matrix2& block, const Vector3& x) noexcept;

}  // namespace accelid
