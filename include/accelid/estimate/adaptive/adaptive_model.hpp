// accelid/estimate/adaptive/adaptive_model.hpp: the augmented nonlinear model shared by the adaptive estimators.
//
// Purpose. The self-calibrating estimators (adaptive_ekf.hpp, adaptive_smoother.hpp, adaptive_fit.hpp) all
// work on one augmented state, in internal units (radians, whatever the signal's units):
//     x = [a, a', R, w0, xi, d]     a = alpha - R (rad), a' (rad/s), R = alpha_P (rad), w0 (rad/s), xi (1/s),
//                                   d = dw0/dt (rad/s^2), the drift of w0
// and on the exact nonlinear equation (1) of the paper (docs/theory.md 1, 2.1, 5.2):
//     a'' + 2 xi a' + s w0(t)^2 sin(a) = 0,   s = +1 near the stable, -1 near the unstable equilibrium,
//     w0' = d,  R' = xi' = d' = 0          (the random walks of the filters are added as process noise),
//     measurement  z = alpha* = R + a + v.
// Why a drift state: docs/theory.md 5.4 drifts w0 by 3 % over a record. A random walk on w0 alone must be made so
// wide to follow that (about 3e-3 per period) that the oscillation's phase is uncertain by ~20" per period,
// and alpha_P can then no longer be told apart from the oscillation within a period: measured, the
// filter's second-half error grows from 1.0" to 2.3-3.4" in the hard scenario. With d in the state the
// drift is followed without lag and the walk on w0 stays small.
//
// Discretisation. One sampling interval dt is covered by `substeps` classical Runge-Kutta (RK4) steps of
// h = dt / substeps; inside them w0(tau) = w0 + d tau (RK4 integrates this linear part exactly). The
// state-transition Jacobian F = d x(t + dt) / d x(t) is propagated by the variational equations
// S' = A(a, a') S + B(a, a', tau), with
//     A = [[0, 1], [-s w0^2 cos a, -2 xi]],
//     B = d(a', a'')/d(w0, xi, d) = [[0, 0, 0], [-2 s w0 sin a, -2 a', -2 s w0 sin a tau]],
// integrated by the same RK4 stages ("internal differentiation"): F is then the exact derivative of the
// discrete map that is actually applied, not an approximation of it, so the EKF/RTS/Gauss-Newton steps are
// consistent with the propagation and the Jacobian test against central differences is tight.
// Accuracy: the discrete map's bias, a function of theta = w0 h. RK4 multiplies a mode e^{z} (z = lambda h,
// lambda = -xi +- i w_d) by R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 = e^z - z^5/120 - z^6/720 - ..., so its
// effective eigenvalue is log R(z) / h = lambda + (-z^5/120 + z^6/144 + O(z^7)) / h. For z = i theta (the
// undamped mode; xi << w0): the map's frequency is low by w0 theta^4 / 120 (relative theta^4 / 120) and it
// damps by an extra w0 theta^5 / 144 (tests/adaptive_model_test.cpp checks both against the measured map).
// The filter identifies the map's w0 and xi, so these are the biases of w0 and xi. The default
// w0 h <= 0.02 gives 1.3e-9 (relative) and 2.2e-11 w0: nothing. The bound kMaxSubstepPhase = 0.1 keeps them
// at 8.3e-7 and 6.9e-8 w0 (8.3e-8 rad/s and 6.9e-9 1/s at w0 = 0.1), about a hundredth of the std of w0
// (8.1e-6 rad/s) and of xi (2.8e-6 1/s) after the default record (docs/tracking.md, "Long records"); 0.5 would
// give 4.75e-4 and 2.1e-4 w0, tens of std.
//
// Real-time guarantees: everything here is fixed-size, allocation-free and noexcept; 4 * substeps
// evaluations of sin/cos per sample.
//
// Stability conditions: explicit RK4 is stable for w0 h < 2.8 (imaginary-axis limit of RK4); the accuracy
// bound above is far stricter. Near the unstable equilibrium the motion grows like e^{(nu - xi) t} and so does
// F; the estimators stay valid while the model holds (|a| well below pi).
//
// References: the paper, "Algorithmic methods of high-precision determination of linear accelerations",
// equation (1) (docs/theory.md 1); E. Hairer, S. P. Norsett, G. Wanner, "Solving Ordinary Differential Equations I",
// 2nd ed., Springer 1993, sections II.1 (RK4) and I.14 / II.6 (variational equations, internal
// differentiation).
#pragma once

#include <Eigen/Core>

#include "accelid/model/oscillation.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid::adaptive {

/// 1 / Phi^{-1}(3/4): turns the median absolute deviation of Gaussian residuals into their std (the robust
/// noise scales of the start-up fit and of the filter's noise estimate).
inline constexpr double kMadToStd = 1.482602218505602;

inline constexpr int kStateSize = 6;
/// Positions in the augmented state (internal units in brackets).
enum Index : int {
  kAngle = 0,  ///< a = alpha - alpha_P, the oscillation alpha_ZM [rad]
  kRate = 1,  ///< a' [rad/s]
  kOffset = 2,  ///< R = alpha_P, the equilibrium reading [rad]
  kOmega0 = 3,  ///< w0 [rad/s]
  kXi = 4,  ///< xi [1/s]
  kDrift = 5  ///< d = dw0/dt [rad/s^2]
};

using State = Eigen::Matrix<double, kStateSize, 1>;
using Covariance = Eigen::Matrix<double, kStateSize, kStateSize>;
using Jacobian = Eigen::Matrix<double, kStateSize, kStateSize>;
using MeasurementRow = Eigen::Matrix<double, 1, kStateSize>;

/// H of the measurement z = R + a.
inline MeasurementRow measurement_row() noexcept {
  MeasurementRow h = MeasurementRow::Zero();
  h(kAngle) = 1.0;
  h(kOffset) = 1.0;
  return h;
}

/// The largest RK4 sub-step phase w0 h accepted (header comment, "Accuracy").
inline constexpr double kMaxSubstepPhase = 0.1;

/// Sub-steps so that w0 * (dt / substeps) <= max_phase (at least 1). Throws std::invalid_argument unless
/// omega0 > 0, dt > 0 and 0 < max_phase <= kMaxSubstepPhase.
int substeps_for(double omega0, double dt, double max_phase);

/// One sampling interval of equation (1) by RK4 sub-steps, with the exact Jacobian of that discrete map.
class OscillatorPropagator {
 public:
  /// Throws std::invalid_argument unless dt > 0 and substeps >= 1.
  OscillatorPropagator(Equilibrium equilibrium, double dt, int substeps);

  /// x(t + dt) from x(t).
  State propagate(const State& x) const noexcept;
  /// x(t + dt) from x(t), and F = d x(t + dt) / d x(t) (rows of R, xi, d are the identity's; the w0 row is
  /// [0 0 0 1 0 dt]).
  State propagate(const State& x, Jacobian& transition) const noexcept;

  double dt() const noexcept { return dt_; }
  int substeps() const noexcept { return substeps_; }
  /// s of equation (1): +1 stable, -1 unstable.
  double sign() const noexcept { return sign_; }

 private:
  double sign_;
  double dt_;
  int substeps_;
  double h_;
};

/// The oscillation basis with the identified w0 and xi (lambda = -xi; the rate is floored at 1e-12 w0 so a
/// transiently over-damped estimate does not divide by zero).
OscillationBasis identified_basis(const State& x, Equilibrium equilibrium) noexcept;

/// The state as an Estimate in signal units: alpha_p = R, (alpha_C, alpha_S) at the current time
/// (types.hpp convention, with the identified w0 and xi), the standard deviations from `covariance`.
/// `radians_per_signal_unit` is accelid::radians_per_unit(units). nis is left NaN.
Estimate to_estimate(const State& x, const Covariance& covariance, Equilibrium equilibrium,
                     double radians_per_signal_unit, Status status) noexcept;

}  // namespace accelid::adaptive
