// accelid/model/parameters.hpp: the validated parameter set of the sensitive element (SE).
//
// Equation (1) of the paper: alpha_ZM'' + 2 xi alpha_ZM' + w0^2 sin(alpha_ZM) = 0, linearised near the
// stable equilibrium to a'' + 2 xi a' + w0^2 a = 0 (damped frequency w = sqrt(w0^2 - xi^2)) and near the
// unstable one to a'' + 2 xi a' - w0^2 a = 0 (hyperbolic rate nu = sqrt(w0^2 + xi^2)); docs/theory.md 2.1.
#pragma once

#include <string>
#include <string_view>

namespace accelid {

enum class Equilibrium { kStable, kUnstable };
enum class AngleUnit { kRad, kDeg, kArcsec };

/// Radians in one unit of `unit` (rad: 1, deg: pi/180, arcsec: pi/648000).
double radians_per_unit(AngleUnit unit) noexcept;
/// `arcsec` arcseconds expressed in `units` (the defaults of sigma and amplitudes are stated in arcsec).
inline double arcsec_to_units(double arcsec, AngleUnit units) noexcept {
  return arcsec * radians_per_unit(AngleUnit::kArcsec) / radians_per_unit(units);
}
/// Parses "rad", "deg" or "arcsec"; throws std::invalid_argument naming `what` and the accepted words.
AngleUnit parse_angle_unit(std::string_view text, std::string_view what = "units");
/// Parses "stable" or "unstable"; throws std::invalid_argument naming `what`.
Equilibrium parse_equilibrium(std::string_view text, std::string_view what = "equilibrium");
std::string_view to_string(AngleUnit unit) noexcept;
std::string_view to_string(Equilibrium equilibrium) noexcept;

/// Parameters of the SE and of the sampling. Construct with designated initialisers, then call
/// `validate()` (every estimator and the simulator do so in their constructors).
struct OscillatorParameters {
  double omega0 = 0.1;  ///< undamped natural frequency w0, rad/s; > 0
  double xi = 0.005;  ///< damping coefficient, 1/s; >= 0, and < w0 near the stable equilibrium
  double dt = 0.1;  ///< sampling interval delta, s; > 0
  Equilibrium equilibrium = Equilibrium::kStable;
  AngleUnit units = AngleUnit::kArcsec;  ///< units of the angle signal

  /// Throws std::invalid_argument with a message naming the parameter, its value and the valid range.
  void validate() const;

  /// The oscillation's angular rate: w = sqrt(w0^2 - xi^2) (stable) or nu = sqrt(w0^2 + xi^2) (unstable).
  double damped_rate() const noexcept;
  /// Damped period 2 pi / w, s (stable only; +inf near the unstable equilibrium).
  double period() const noexcept;
  /// Samples per damped period, 2 pi / (w dt).
  double samples_per_period() const noexcept;
  /// The time a window "in periods" counts in: the damped period near the stable equilibrium, 2 pi / w0 near
  /// the unstable one (which has no period, but w0 sets its time scale), s.
  double window_period() const noexcept;
};

/// The one rule for a window given in periods: K = round(periods * window_period() / dt). Throws
/// std::invalid_argument naming `name` unless periods > 0 and min_samples <= K < 2e9.
int window_from_periods(const OscillatorParameters& params, double periods, int min_samples = 3,
                        std::string_view name = "window_periods");

/// Throws std::invalid_argument "<name> = <value> is out of range: <requirement>" unless `ok`.
void require_parameter(bool ok, std::string_view name, double value, std::string_view requirement);

}  // namespace accelid
