// Tests of the augmented nonlinear model of the adaptive estimators (adaptive_model.hpp): the RK4
// propagation against closed forms and invariants, and its Jacobian against central differences.
#include "accelid/estimate/adaptive/adaptive_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "test_util.hpp"

namespace accelid {
namespace {

using adaptive::Jacobian;
using adaptive::OscillatorPropagator;
using adaptive::State;

State make_state(double a, double a_dot, double offset, double omega0, double xi, double drift) {
  State x;
  x << a, a_dot, offset, omega0, xi, drift;
  return x;
}

// Central differences of the discrete map, column by column. Step h_j = 1e-5 * scale_j, where scale_j is
// the length over which the map is nonlinear in x_j (1 rad for a, w0 rad/s for a', w0 for w0 and xi, w0/T
// for the drift). Error budget, relative to the column: truncation (h/scale)^2 |f'''|/6 ~ 1e-10, round-off
// eps |f| / h ~ 2e-16 / 1e-5 = 2e-11; hence the tolerance 1e-7 below leaves a factor of 1000 for the
// constants of the Taylor remainder (the map's third derivatives are of order one in these scales).
Jacobian central_differences(const OscillatorPropagator& propagator, const State& x, const State& scale) {
  Jacobian numeric;
  for (int j = 0; j < adaptive::kStateSize; ++j) {
    const double h = 1e-5 * scale(j);
    State plus = x;
    State minus = x;
    plus(j) += h;
    minus(j) -= h;
    numeric.col(j) = (propagator.propagate(plus) - propagator.propagate(minus)) / (2.0 * h);
  }
  return numeric;
}

void expect_jacobian_matches(Equilibrium equilibrium, double dt, int substeps, const State& x) {
  const OscillatorPropagator propagator(equilibrium, dt, substeps);
  Jacobian analytic;
  const State next = propagator.propagate(x, analytic);
  // The Jacobian-carrying overload must propagate exactly as the plain one does.
  EXPECT_EQ(next, propagator.propagate(x));
  const double omega0 = x(adaptive::kOmega0);
  State scale;
  scale << 1.0, omega0, 1.0, omega0, omega0, omega0 * omega0 / (2.0 * std::numbers::pi);
  const Jacobian numeric = central_differences(propagator, x, scale);
  constexpr double kTolerance = 1e-7;  // derived above central_differences
  double worst = 0.0;
  for (int j = 0; j < adaptive::kStateSize; ++j) {
    SCOPED_TRACE("column " + std::to_string(j));
    const double column_scale = std::max(numeric.col(j).cwiseAbs().maxCoeff(), 1e-300);
    const double error = (analytic.col(j) - numeric.col(j)).cwiseAbs().maxCoeff() / column_scale;
    worst = std::max(worst, error);
    EXPECT_LE(error, kTolerance) << "analytic\n"
                                 << analytic.col(j).transpose() << "\nnumeric\n"
                                 << numeric.col(j).transpose();
  }
  std::printf("largest relative Jacobian error %.2e\n", worst);
}

TEST(AdaptiveModel, JacobianMatchesCentralDifferencesSmallAmplitude) {
  // Default scenario: w0 = 0.1 rad/s, dt = 0.1 s, A = 0.5 deg.
  expect_jacobian_matches(Equilibrium::kStable, 0.1, 1, make_state(0.0087, 0.0003, 4.8e-4, 0.1, 0.005, 0.0));
}

TEST(AdaptiveModel, JacobianMatchesCentralDifferencesLargeAmplitudeWithDrift) {
  // 70 degrees, the pendulum's 11 rad/s at 1 kHz, several sub-steps, a drifting w0.
  expect_jacobian_matches(Equilibrium::kStable, 1e-3, 3, make_state(1.22, -4.0, 0.01, 11.0, 0.3, 0.05));
  expect_jacobian_matches(Equilibrium::kStable, 0.1, 4, make_state(-0.6, 0.02, 0.0, 0.1, 0.0075, 5e-6));
}

TEST(AdaptiveModel, JacobianMatchesCentralDifferencesUnstable) {
  expect_jacobian_matches(Equilibrium::kUnstable, 0.1, 2, make_state(0.0017, 0.0002, 0.0, 0.1, 0.005, 1e-6));
}

// Small amplitudes: sin(a) = a to 1e-13 relative, so one step must equal the closed-form transition of
// docs/theory.md 2.2 (damped; trigonometric near the stable, hyperbolic near the unstable equilibrium). RK4 error per step
// at w0 dt = 0.01 is ~(w0 dt)^5 / 120 = 1e-12; the tolerance 1e-10 leaves a factor of 100.
TEST(AdaptiveModel, SmallAmplitudeStepMatchesClosedFormTransition) {
  const double omega0 = 0.1, xi = 0.005, dt = 0.1, a = 1e-6, a_dot = 3e-8;
  const double decay = std::exp(-xi * dt);
  {
    const double w = std::sqrt(omega0 * omega0 - xi * xi);
    const double p11 = decay * (std::cos(w * dt) + xi / w * std::sin(w * dt));
    const double p12 = decay * std::sin(w * dt) / w;
    const double p21 = -decay * omega0 * omega0 / w * std::sin(w * dt);
    const double p22 = decay * (std::cos(w * dt) - xi / w * std::sin(w * dt));
    const State next =
        OscillatorPropagator(Equilibrium::kStable, dt, 1).propagate(make_state(a, a_dot, 0, omega0, xi, 0));
    EXPECT_NEAR(next(adaptive::kAngle), p11 * a + p12 * a_dot, 1e-10 * a);
    EXPECT_NEAR(next(adaptive::kRate), p21 * a + p22 * a_dot, 1e-10 * omega0 * a);
  }
  {
    const double nu = std::sqrt(omega0 * omega0 + xi * xi);
    const double p11 = decay * (std::cosh(nu * dt) + xi / nu * std::sinh(nu * dt));
    const double p12 = decay * std::sinh(nu * dt) / nu;
    const double p21 = decay * omega0 * omega0 / nu * std::sinh(nu * dt);
    const double p22 = decay * (std::cosh(nu * dt) - xi / nu * std::sinh(nu * dt));
    const State next =
        OscillatorPropagator(Equilibrium::kUnstable, dt, 1).propagate(make_state(a, a_dot, 0, omega0, xi, 0));
    EXPECT_NEAR(next(adaptive::kAngle), p11 * a + p12 * a_dot, 1e-10 * a);
    EXPECT_NEAR(next(adaptive::kRate), p21 * a + p22 * a_dot, 1e-10 * omega0 * a);
  }
}

// Large amplitude, no damping: the period of (1) is 4 K(sin(A/2)) / w0 (Abramowitz & Stegun 17.3), 7.4163 s
// at A = 90 deg, w0 = 1, against 2 pi = 6.2832 s of the linearised model. The quarter-period crossings are
// located by cubic Hermite interpolation (error ~dt^4 |a''''| / 384 ~ 3e-12 s); the RK4 phase error is
// ~(w0 dt)^5 / 120 per step over 742 steps ~ 6e-10 rad; tolerance 1e-8 of the period.
TEST(AdaptiveModel, LargeAmplitudePeriodMatchesEllipticIntegral) {
  const double omega0 = 1.0, amplitude = std::numbers::pi / 2.0, dt = 0.01;
  const double expected = 4.0 * std::comp_ellint_1(std::sin(amplitude / 2.0)) / omega0;
  const OscillatorPropagator propagator(Equilibrium::kStable, dt, 1);
  State x = make_state(amplitude, 0.0, 0.0, omega0, 0.0, 0.0);
  double first_crossing = -1.0;
  double second_crossing = -1.0;
  for (int k = 0; k < 2000 && second_crossing < 0.0; ++k) {
    const State next = propagator.propagate(x);
    if ((x(0) > 0.0) != (next(0) > 0.0)) {
      // Root of the cubic Hermite interpolant of a on [t_k, t_k + dt] by bisection.
      const auto hermite = [&](double s) {
        const double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s;
        const double h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
        return h00 * x(0) + h10 * dt * x(1) + h01 * next(0) + h11 * dt * next(1);
      };
      double low = 0.0, high = 1.0;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (low + high);
        ((hermite(low) > 0.0) == (hermite(mid) > 0.0) ? low : high) = mid;
      }
      const double t = (k + 0.5 * (low + high)) * dt;
      (first_crossing < 0.0 ? first_crossing : second_crossing) = t;
    }
    x = next;
  }
  ASSERT_GT(second_crossing, 0.0);
  std::printf("period %.12f s, expected %.12f s\n", 2.0 * (second_crossing - first_crossing), expected);
  EXPECT_NEAR(2.0 * (second_crossing - first_crossing), expected, 1e-8 * expected);
  EXPECT_GT(expected, 1.18 * 2.0 * std::numbers::pi);  // the nonlinearity is far from negligible here
}

// Without damping the energy a'^2 / 2 + w0^2 (1 - cos a) is invariant. RK4 is not symplectic: the energy
// drifts by ~(w0 dt)^6 / 144 per step (the amplitude error of its stability function), 8e-15 at
// w0 dt = 0.011, so 5e-10 after 6e4 steps (measured 1.0e-9: the nonlinearity adds to it); tolerance 1e-8.
TEST(AdaptiveModel, UndampedEnergyIsConserved) {
  const double omega0 = 11.0, dt = 1e-3;
  const OscillatorPropagator propagator(Equilibrium::kStable, dt, 1);
  State x = make_state(1.0, 2.0, 0.0, omega0, 0.0, 0.0);
  const auto energy = [&](const State& s) {
    return 0.5 * s(1) * s(1) + omega0 * omega0 * (1.0 - std::cos(s(0)));
  };
  const double start = energy(x);
  for (int k = 0; k < 60000; ++k) x = propagator.propagate(x);
  std::printf("relative energy drift after 105 periods %.2e\n", energy(x) / start - 1.0);
  EXPECT_NEAR(energy(x), start, 1e-8 * start);
}

TEST(AdaptiveModel, DriftAdvancesOmega0Exactly) {
  const double dt = 0.1;
  const State x = make_state(0.01, 0.0, 0.0, 0.1, 0.005, 2e-5);
  Jacobian f;
  const State next = OscillatorPropagator(Equilibrium::kStable, dt, 2).propagate(x, f);
  EXPECT_DOUBLE_EQ(next(adaptive::kOmega0), 0.1 + 2e-5 * dt);
  EXPECT_DOUBLE_EQ(f(adaptive::kOmega0, adaptive::kDrift), dt);
  EXPECT_EQ(next(adaptive::kOffset), x(adaptive::kOffset));
  EXPECT_EQ(next(adaptive::kXi), x(adaptive::kXi));
  EXPECT_EQ(next(adaptive::kDrift), x(adaptive::kDrift));
}

// The Estimate uses the amplitude convention of types.hpp with the identified w0 and xi:
// alpha_S = a, alpha_C = (a' + xi a) / sqrt(w0^2 - xi^2), all in signal units.
TEST(AdaptiveModel, EstimateUsesCurrentTimeConventionInSignalUnits) {
  const double to_rad = radians_per_unit(AngleUnit::kArcsec);
  const State x = make_state(1800.0 * to_rad, 0.1 * 900.0 * to_rad, 100.0 * to_rad, 0.1, 0.005, 0.0);
  adaptive::Covariance p = adaptive::Covariance::Zero();
  p.diagonal() << 1e-14, 1e-16, 4.0 * to_rad * to_rad, 1e-12, 4e-12, 1e-20;
  const Estimate e = adaptive::to_estimate(x, p, Equilibrium::kStable, to_rad, Status::kOk);
  const double w = std::sqrt(0.01 - 0.000025);
  EXPECT_NEAR(e.alpha_s, 1800.0, 1e-9);
  EXPECT_NEAR(e.alpha_c, (90.0 + 0.005 * 1800.0) / w, 1e-9);
  EXPECT_NEAR(e.alpha_p, 100.0, 1e-9);
  EXPECT_NEAR(e.alpha_p_std, 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(e.omega0, 0.1);
  EXPECT_DOUBLE_EQ(e.omega0_std, 1e-6);
  EXPECT_DOUBLE_EQ(e.xi_std, 2e-6);
  EXPECT_EQ(e.status, Status::kOk);
  // The basis reproduces the state: alpha_ZM(0) = alpha_S, alpha_ZM'(0) = w alpha_C - xi alpha_S.
  const OscillationBasis basis = adaptive::identified_basis(x, Equilibrium::kStable);
  EXPECT_NEAR(basis.state(e.alpha_c, e.alpha_s)(1), 90.0, 1e-9);
}

TEST(AdaptiveModel, SubstepsFollowThePhaseBound) {
  EXPECT_EQ(adaptive::substeps_for(0.1, 0.1, 0.02), 1);
  EXPECT_EQ(adaptive::substeps_for(10.0, 0.1, 0.02), 50);
  EXPECT_THROW(adaptive::substeps_for(0.0, 0.1, 0.02), std::invalid_argument);
  EXPECT_THROW(adaptive::substeps_for(0.1, 0.1, 0.0), std::invalid_argument);
  try {
    adaptive::substeps_for(0.1, 0.1, 0.9);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_substep_phase"), std::string::npos);
  }
  EXPECT_THROW(OscillatorPropagator(Equilibrium::kStable, 0.1, 0), std::invalid_argument);
  EXPECT_THROW(adaptive::substeps_for(0.1, 0.1, 0.5), std::invalid_argument);  // beyond kMaxSubstepPhase
  EXPECT_EQ(adaptive::substeps_for(0.1, 0.1, adaptive::kMaxSubstepPhase), 1);
}

// The header's bias of the RK4 map (adaptive_model.hpp, "Accuracy"): at a = 0 the Jacobian's (a, a') block is
// the discrete map of the linearised oscillator; its eigenvalues mu = e^{(-xi_map +- i w_map) h}. The map's
// frequency is low by w0 theta^4 / 120 and it damps by an extra w0 theta^5 / 144, theta = w0 h, up to the
// next order (relative theta^2 for both).
TEST(AdaptiveModel, Rk4FrequencyAndDampingBiasMatchTheSeries) {
  for (const double theta : {0.02, 0.05, adaptive::kMaxSubstepPhase, 0.2, 0.5}) {
    const double w0 = 0.1, xi = 0.0, h = theta / w0;
    const OscillatorPropagator propagator(Equilibrium::kStable, h, 1);
    adaptive::State x;
    x << 0.0, 0.0, 0.0, w0, xi, 0.0;
    adaptive::Jacobian f;
    (void)propagator.propagate(x, f);
    const double trace = f(0, 0) + f(1, 1);
    const double det = f(0, 0) * f(1, 1) - f(0, 1) * f(1, 0);
    // mu = r e^{+- i phi}: r^2 = det, 2 r cos(phi) = trace.
    const double r = std::sqrt(det);
    const double phi = std::atan2(std::sqrt(4.0 * det - trace * trace), trace);
    const double frequency_bias = (phi / h - w0) / w0;  // relative
    const double extra_damping = -std::log(r) / h;  // 1/s
    const double expected_frequency = -std::pow(theta, 4) / 120.0;
    const double expected_damping = w0 * std::pow(theta, 5) / 144.0;
    std::printf("theta %.3f: frequency %.4g (series %.4g), damping %.4g w0 (series %.4g w0)\n", theta,
                frequency_bias, expected_frequency, extra_damping / w0, expected_damping / w0);
    // Tolerances: the next order (relative theta^2, coefficient below 1/2) and the rounding of the map
    // (~1e-16 relative in phi; ~1e-16 / theta^6 relative in the damping per step).
    EXPECT_NEAR(frequency_bias, expected_frequency,
                0.5 * theta * theta * std::abs(expected_frequency) + 1e-14);
    EXPECT_NEAR(extra_damping, expected_damping,
                (0.5 * theta * theta + 1e-15 / std::pow(theta, 6)) * expected_damping);
  }
  // At the bound the biases (w0 = 0.1) are below a tenth of the std after the default record (header):
  // 8.1e-6 rad/s and 2.8e-6 1/s.
  const double theta = adaptive::kMaxSubstepPhase, w0 = 0.1;
  EXPECT_LT(w0 * std::pow(theta, 4) / 120.0, 0.1 * 8.1e-6);
  EXPECT_LT(w0 * std::pow(theta, 5) / 144.0, 0.1 * 2.8e-6);
}

}  // namespace
}  // namespace accelid
