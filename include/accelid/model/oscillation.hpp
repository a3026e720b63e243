// accelid/model/oscillation.hpp: the basis of the linearised oscillation and the amplitude convention.
//
// Near either equilibrium the linearised alpha_ZM obeys a 2-D linear ODE whose eigenvalues are
// lambda +/- i mu (stable: trigonometric) or lambda +/- nu (unstable: hyperbolic). For equation (1)
// lambda = -xi, mu = w = sqrt(w0^2 - xi^2), nu = sqrt(w0^2 + xi^2) (docs/theory.md 2.1). With the time origin at
// the current sample (types.hpp), alpha_ZM(tau) = alpha_C b_C(tau) + alpha_S b_S(tau) with
//     b_C(tau) = e^{lambda tau} sin(mu tau)   [sinh(nu tau)]
//     b_S(tau) = e^{lambda tau} cos(mu tau)   [cosh(nu tau)]
// and, from the state (a, a') at tau = 0: alpha_S = a, alpha_C = (a' - lambda a) / rate.
#pragma once

#include <cmath>

#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

struct OscillationBasis {
  double lambda = 0.0;  ///< real part of the eigenvalues, 1/s
  double rate = 0.0;  ///< mu (trigonometric) or nu (hyperbolic), rad/s or 1/s; > 0
  bool hyperbolic = false;  ///< true near the unstable equilibrium

  /// (b_C(tau), b_S(tau)).
  Vector2 at(double tau) const noexcept {
    const double envelope = std::exp(lambda * tau);
    if (hyperbolic) return {envelope * std::sinh(rate * tau), envelope * std::cosh(rate * tau)};
    return {envelope * std::sin(rate * tau), envelope * std::cos(rate * tau)};
  }
  /// (alpha_C, alpha_S) from the oscillation state (a, a') at the current time.
  Vector2 amplitudes(double a, double a_dot) const noexcept { return {(a_dot - lambda * a) / rate, a}; }
  /// (a, a') from (alpha_C, alpha_S), the inverse of `amplitudes`.
  Vector2 state(double alpha_c, double alpha_s) const noexcept {
    return {alpha_s, rate * alpha_c + lambda * alpha_s};
  }
};

/// The basis of equation (1) linearised about `p.equilibrium` (lambda = -xi).
inline OscillationBasis oscillation_basis(const OscillatorParameters& p) noexcept {
  return {-p.xi, p.damped_rate(), p.equilibrium == Equilibrium::kUnstable};
}

}  // namespace accelid
