#include "accelid/estimate/lsq/lsq_analysis.hpp"

#include <cmath>
#include <numbers>

namespace accelid {

double lsq_crlb(const LsqCoefficients& coefficients, double sigma) {
  return sigma * coefficients.noise_gain();
}

double lsq_inflation(const LsqCoefficients& coefficients) {
  return std::sqrt(static_cast<double>(coefficients.window())) * coefficients.noise_gain();
}

std::complex<double> lsq_response(const LsqCoefficients& coefficients, double dt, std::complex<double> s,
                                  LsqOutput output) {
  const int row = static_cast<int>(output);
  const int window = coefficients.window();
  std::complex<double> sum{0.0, 0.0};
  for (int j = 0; j < window; ++j) {
    // Each exponential is evaluated directly (no recurrence), so the response is accurate for long windows.
    const double tau = static_cast<double>(j - window + 1) * dt;
    sum += coefficients.rows(row, j) * std::exp(s * tau);
  }
  return sum;
}

double lsq_window_periods(const OscillatorParameters& params, int window) noexcept {
  if (params.equilibrium == Equilibrium::kUnstable) return 0.0;
  return static_cast<double>(window) * params.dt / params.period();
}

bool lsq_window_shorter_than_period(const OscillatorParameters& params, int window) noexcept {
  // Half a sample of tolerance: the whole number of samples nearest to one period (what --window-periods 1
  // gives) is one period, not a window "shorter than a period".
  return params.equilibrium == Equilibrium::kStable && lsq_window_periods(params, window) < 1.0 &&
      window + 0.5 < params.samples_per_period();
}

namespace {

int checked_window(double samples, std::string_view name, double value) {
  // Range check before the cast: a huge or NaN double must not become an int.
  require_parameter(std::isfinite(samples) && samples >= 2.5 && samples < 2.0e9, name, value,
                    "must give a window of >= 3 samples (and < 2e9)");
  return static_cast<int>(std::lround(samples));
}

}  // namespace

int lsq_window_from_seconds(const OscillatorParameters& params, double seconds) {
  params.validate();
  return checked_window(seconds / params.dt, "window_s", seconds);
}

int lsq_window_from_periods(const OscillatorParameters& params, double periods) {
  params.validate();
  require_parameter(params.equilibrium == Equilibrium::kStable, "window_periods", periods,
                    "needs the stable equilibrium (no period near the unstable one)");
  return window_from_periods(params, periods);
}

Matrix2 basis_shift(const OscillationBasis& basis, double d) noexcept {
  const double envelope = std::exp(basis.lambda * d);
  const double x = basis.rate * d;
  Matrix2 m;
  if (basis.hyperbolic) {
    m << std::cosh(x), std::sinh(x), std::sinh(x), std::cosh(x);
  } else {
    m << std::cos(x), std::sin(x), -std::sin(x), std::cos(x);
  }
  return envelope * m;
}

Vector2 shift_amplitude_origin(const OscillationBasis& basis, const Vector2& amplitudes, double d) noexcept {
  // alpha_ZM(o + d + tau) = a^T b(tau + d) = a^T M(d) b(tau), so the new amplitudes are M(d)^T a.
  return basis_shift(basis, d).transpose() * amplitudes;
}

Vector2 amplitudes_at_window_start(const OscillationBasis& basis, double dt, int window,
                                   const Vector2& current) noexcept {
  return shift_amplitude_origin(basis, current, -static_cast<double>(window) * dt);
}

Vector2 amplitudes_at_absolute_origin(const OscillationBasis& basis, double t_now,
                                      const Vector2& current) noexcept {
  return shift_amplitude_origin(basis, current, -t_now);
}

LsqWindowSummary summarise_lsq_window(const OscillatorParameters& params,
                                      const LsqCoefficients& coefficients) {
  LsqWindowSummary out;
  out.window = coefficients.window();
  out.seconds = static_cast<double>(out.window) * params.dt;
  out.periods = lsq_window_periods(params, out.window);
  out.shorter_than_period = lsq_window_shorter_than_period(params, out.window);
  out.rank = coefficients.rank;
  out.condition = coefficients.condition;
  out.noise_gain = coefficients.noise_gain();
  out.inflation = lsq_inflation(coefficients);
  out.sum_l_p = coefficients.rows.row(0).sum();
  return out;
}

}  // namespace accelid
