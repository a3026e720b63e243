#include "accelid/estimate/adaptive/adaptive_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace accelid::adaptive {
namespace {

// Columns of the sensitivity S = d(a, a')/dx carried through the RK4 stages (plain arrays: this is the
// innermost loop of the filter and of every fit, and it stays cheap in unoptimised builds too).
constexpr int kColumns = kStateSize;

struct Field {
  double sign;
  double omega0;  // at the start of the sample interval
  double drift;
  double xi;

  // (a', a'') of equation (1) at tau after the start of the interval, w0(tau) = w0 + d tau.
  void rate(const double y[2], double tau, double dy[2]) const noexcept {
    const double w = omega0 + drift * tau;
    dy[0] = y[1];
    dy[1] = -2.0 * xi * y[1] - sign * w * w * std::sin(y[0]);
  }
  // The same, plus the variational equation S' = A S + B for the sensitivity S (2 x kColumns).
  void rate(const double y[2], double tau, const double s[2][kColumns], double dy[2],
            double ds[2][kColumns]) const noexcept {
    const double w = omega0 + drift * tau;
    const double sin_a = std::sin(y[0]);
    const double cos_a = std::cos(y[0]);
    dy[0] = y[1];
    dy[1] = -2.0 * xi * y[1] - sign * w * w * sin_a;
    // A = [[0, 1], [-s w^2 cos a, -2 xi]]
    const double a10 = -sign * w * w * cos_a;
    for (int j = 0; j < kColumns; ++j) {
      ds[0][j] = s[1][j];
      ds[1][j] = a10 * s[0][j] - 2.0 * xi * s[1][j];
    }
    // B: the explicit dependence of a'' on w0, d (through w = w0 + d tau) and xi.
    const double d_accel_d_w = -2.0 * sign * w * sin_a;
    ds[1][kOmega0] += d_accel_d_w;
    ds[1][kDrift] += d_accel_d_w * tau;
    ds[1][kXi] += -2.0 * y[1];
  }
};

// out = base + factor * delta, for the stage arguments.
void stage(const double base[2], double factor, const double delta[2], double out[2]) noexcept {
  out[0] = base[0] + factor * delta[0];
  out[1] = base[1] + factor * delta[1];
}
void stage(const double base[2][kColumns], double factor, const double delta[2][kColumns],
           double out[2][kColumns]) noexcept {
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < kColumns; ++j) out[i][j] = base[i][j] + factor * delta[i][j];
  }
}

}  // namespace

int substeps_for(double omega0, double dt, double max_phase) {
  require_parameter(std::isfinite(omega0) && omega0 > 0.0, "omega0", omega0, "must be > 0 rad/s");
  require_parameter(std::isfinite(dt) && dt > 0.0, "dt", dt, "must be > 0 s");
  require_parameter(max_phase > 0.0 && max_phase <= kMaxSubstepPhase, "max_substep_phase", max_phase,
                    "must be in (0, 0.1] rad (its RK4 bias, adaptive_model.hpp)");
  const double needed = std::ceil(omega0 * dt / max_phase);
  // Capped so that a wildly wrong first guess cannot ask for an absurd amount of work per sample.
  constexpr double kMaxSubsteps = 1024.0;
  return static_cast<int>(std::clamp(needed, 1.0, kMaxSubsteps));
}

OscillatorPropagator::OscillatorPropagator(Equilibrium equilibrium, double dt, int substeps)
    : sign_(equilibrium == Equilibrium::kStable ? 1.0 : -1.0),
      dt_(dt),
      substeps_(substeps),
      h_(dt / static_cast<double>(substeps)) {
  require_parameter(std::isfinite(dt) && dt > 0.0, "dt", dt, "must be > 0 s");
  require_parameter(substeps >= 1, "substeps", substeps, "must be >= 1");
}

State OscillatorPropagator::propagate(const State& x) const noexcept {
  const Field field{sign_, x(kOmega0), x(kDrift), x(kXi)};
  double y[2] = {x(kAngle), x(kRate)};
  double k1[2], k2[2], k3[2], k4[2], tmp[2];
  for (int step = 0; step < substeps_; ++step) {
    const double tau = h_ * static_cast<double>(step);
    field.rate(y, tau, k1);
    stage(y, 0.5 * h_, k1, tmp);
    field.rate(tmp, tau + 0.5 * h_, k2);
    stage(y, 0.5 * h_, k2, tmp);
    field.rate(tmp, tau + 0.5 * h_, k3);
    stage(y, h_, k3, tmp);
    field.rate(tmp, tau + h_, k4);
    for (int i = 0; i < 2; ++i) y[i] += (h_ / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  State out = x;
  out(kAngle) = y[0];
  out(kRate) = y[1];
  out(kOmega0) = x(kOmega0) + x(kDrift) * dt_;
  return out;
}

State OscillatorPropagator::propagate(const State& x, Jacobian& transition) const noexcept {
  const Field field{sign_, x(kOmega0), x(kDrift), x(kXi)};
  double y[2] = {x(kAngle), x(kRate)};
  double s[2][kColumns] = {};
  s[0][kAngle] = 1.0;
  s[1][kRate] = 1.0;
  double k1[2], k2[2], k3[2], k4[2], tmp[2];
  double k1s[2][kColumns], k2s[2][kColumns], k3s[2][kColumns], k4s[2][kColumns], tmp_s[2][kColumns];
  for (int step = 0; step < substeps_; ++step) {
    // The same four stages as propagate(x), each carrying its sensitivity: this is the exact derivative
    // of the RK4 map (differentiating y + h/2 k1 gives S + h/2 K1, and so on).
    const double tau = h_ * static_cast<double>(step);
    field.rate(y, tau, s, k1, k1s);
    stage(y, 0.5 * h_, k1, tmp);
    stage(s, 0.5 * h_, k1s, tmp_s);
    field.rate(tmp, tau + 0.5 * h_, tmp_s, k2, k2s);
    stage(y, 0.5 * h_, k2, tmp);
    stage(s, 0.5 * h_, k2s, tmp_s);
    field.rate(tmp, tau + 0.5 * h_, tmp_s, k3, k3s);
    stage(y, h_, k3, tmp);
    stage(s, h_, k3s, tmp_s);
    field.rate(tmp, tau + h_, tmp_s, k4, k4s);
    for (int i = 0; i < 2; ++i) {
      y[i] += (h_ / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
      for (int j = 0; j < kColumns; ++j) {
        s[i][j] += (h_ / 6.0) * (k1s[i][j] + 2.0 * k2s[i][j] + 2.0 * k3s[i][j] + k4s[i][j]);
      }
    }
  }
  transition.setIdentity();
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < kColumns; ++j) transition(i, j) = s[i][j];
  }
  transition(kOmega0, kDrift) = dt_;
  State out = x;
  out(kAngle) = y[0];
  out(kRate) = y[1];
  out(kOmega0) = x(kOmega0) + x(kDrift) * dt_;
  return out;
}

OscillationBasis identified_basis(const State& x, Equilibrium equilibrium) noexcept {
  const double omega0 = std::abs(x(kOmega0));
  const double xi = x(kXi);
  const bool hyperbolic = equilibrium == Equilibrium::kUnstable;
  const double rate_squared = hyperbolic ? omega0 * omega0 + xi * xi : omega0 * omega0 - xi * xi;
  const double floor = 1e-12 * std::max(omega0, 1e-300);
  return {-xi, std::max(std::sqrt(std::max(rate_squared, 0.0)), floor), hyperbolic};
}

Estimate to_estimate(const State& x, const Covariance& covariance, Equilibrium equilibrium,
                     double radians_per_signal_unit, Status status) noexcept {
  const double to_signal = 1.0 / radians_per_signal_unit;
  const Vector2 amplitudes = identified_basis(x, equilibrium).amplitudes(x(kAngle), x(kRate));
  const auto std_of = [&](int i) { return std::sqrt(std::max(covariance(i, i), 0.0)); };
  Estimate e;
  e.alpha_p = x(kOffset) * to_signal;
  e.alpha_c = amplitudes(0) * to_signal;
  e.alpha_s = amplitudes(1) * to_signal;
  e.alpha_p_std = std_of(kOffset) * to_signal;
  e.omega0 = x(kOmega0);
  e.omega0_std = std_of(kOmega0);
  e.xi = x(kXi);
  e.xi_std = std_of(kXi);
  e.status = status;
  return e;
}

}  // namespace accelid::adaptive
