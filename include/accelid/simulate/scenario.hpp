// accelid/simulate/scenario.hpp: every disturbance of docs/theory.md 5.2 as a named scenario parameter.
//
// The simulator integrates the exact nonlinear equation (1),
//     a'' + 2 xi a' + s w0(t)^2 sin(a) = w0^2 f(t),   s = +1 (stable) or -1 (unstable equilibrium),
// with a = alpha - alpha_P, and builds the measured angle (docs/theory.md 5.2)
//     alpha* = alpha_P(t) + R_th(t) + a + k2 a^2 + h(t) + coloured + white + outliers    (quantised)
//     alpha_P(t) = alpha_p + alpha_p_step sum_{j < step_count} (1 + tanh((t - t_j)/step_width)) / 2,
//                  t_j = step_time + j step_interval
//     R_th(t)    = thermal_drift (1 - exp(-t / thermal_tau))
//     h(t)       = harmonic_amp (1 + harmonic_mod sin(2 pi t / harmonic_mod_period))
//                  * sin(harmonic_ratio w0 t + harmonic_phase)
//     f(t)       = forcing_amp sin(forcing_ratio w0 t)
//     w0(t)      = omega0 (1 + omega0_drift t / omega0_drift_time) (1 + omega0_step [t >= omega0_step_time])
// Initial condition: a(0) = A sin(phase), a'(0) = A w0 cos(phase), A = amplitude_deg; with release_interval
// T_r > 0 the same state is set again at t = k T_r (k >= 1, w0 = w0(t) there): repeated releases.
//
// Acceleration (model/acceleration.hpp; off by default, accel_model = "none"): with accel_model = "linear"
// or "pendulum", alpha_P(t) is not built from alpha_p/alpha_p_step but from an acceleration profile a(t)
// (in accel_units) through the model's exact forward map,
//     linear:   alpha_P = accel_bias + accel_scale a + accel_k2 a^2       (", "/unit, "/unit^2)
//     pendulum: alpha_P = accel_bias + 206264.806" atan(a / accel_g)    (an ideal pick-off; accel_scale unused)
//     a(t)      = accel + accel_step (1 + tanh((t - step_time)/step_width)) / 2,  or, when accel_positions
//                 ("a1,a2,...") is given, a_k on [k position_duration, (k+1) position_duration) (the last
//                 one continues to the end): a multi-position calibration record,
// and the record gains the truth column accel_true (accel_units).
//
// Units: every angle-valued key is in arcseconds (") whatever the output `units`, except amplitude_deg
// (degrees) and k2 (per radian, applied to a in radians); times in s, frequencies in rad/s.
// The TOML keys and `accelid simulate --set KEY=VALUE` use exactly the field names below.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/model/acceleration.hpp"
#include "accelid/model/parameters.hpp"

namespace accelid {

struct Scenario {
  std::string name = "default";
  // The element and the sampling.
  double omega0 = 0.1;  ///< true w0 at t = 0, rad/s
  double xi = 0.005;  ///< true damping, 1/s
  double dt = 0.1;  ///< sampling interval, s
  double duration = 600.0;  ///< record length, s (samples at t = 0, dt, ..., < duration + dt/2)
  Equilibrium equilibrium = Equilibrium::kStable;
  AngleUnit units = AngleUnit::kArcsec;  ///< units of the written signal and truth columns
  double amplitude_deg = 0.5;  ///< release amplitude A, degrees
  double phase = 0.7;  ///< release phase, rad
  /// Release again every this many s (t = k release_interval, k >= 1): the element is set to the release
  /// state (amplitude_deg, phase) at that instant, as a hand or a clamp releases it; 0: released once, at 0
  double release_interval = 0.0;
  // What is measured.
  double alpha_p = 100.0;  ///< alpha_P, "
  double alpha_p_step = 0.0;  ///< smooth change of alpha_P, "
  double step_time = 300.0;  ///< centre of the change, s
  double step_width = 30.0;  ///< tanh width of the change, s
  double step_count = 1.0;  ///< number of equal changes (an integer >= 1)
  double step_interval = 100.0;  ///< time between the changes, s
  // Disturbances.
  double thermal_drift = 0.0;  ///< zero drift R_th final value, "
  double thermal_tau = 300.0;  ///< its time constant, s
  double harmonic_amp = 0.0;  ///< harmonic disturbance amplitude, "
  double harmonic_ratio = 0.97;  ///< its frequency / w0
  double harmonic_mod = 0.0;  ///< relative amplitude modulation
  double harmonic_mod_period = 300.0;  ///< s
  double harmonic_phase = 1.1;  ///< rad
  double forcing_amp = 0.0;  ///< base-motion forcing f amplitude, "
  double forcing_ratio = 1.0;  ///< its frequency / w0
  double omega0_drift = 0.0;  ///< relative linear drift of w0 over `omega0_drift_time`
  double omega0_drift_time = 600.0;  ///< s (so shortening `duration` does not change the drift rate)
  double omega0_step = 0.0;  ///< relative jump of w0 at `omega0_step_time` (a model change mid-record); > -1
  double omega0_step_time = 300.0;  ///< s
  double k2 = 0.0;  ///< pick-off nonlinearity, per rad
  double sigma = 1.0;  ///< white sensor noise sigma_DK, "
  double ar1_sigma = 0.0;  ///< stationary rms of the AR(1) coloured noise, "
  double ar1_tau = 5.0;  ///< its correlation time, s
  double outlier_rate = 0.0;  ///< probability per sample of an outlier
  double outlier_amp = 20.0;  ///< outlier size, " (random sign)
  double quantisation = 0.0;  ///< quantisation step of the reading, " (0: none)
  double dropout_rate = 0.0;  ///< probability per sample that the sample is missing (NaN)
  /// Sample-time jitter: std of each sample's time error, fraction of dt (normal, truncated at 4 std); the
  /// sample is taken at, and stamped with, the jittered time (a logger's clock; docs/time-stamps.md). [0, 0.1]
  double time_jitter = 0.0;
  /// Slow drift of the sampling interval: it grows linearly from dt to dt (1 + dt_drift) over `duration`
  /// (the sample times t_i = i dt (1 + dt_drift i dt / (2 duration)) + jitter). (-0.5, 0.5)
  double dt_drift = 0.0;
  // Acceleration profile and model (header comment); "none" keeps alpha_p / alpha_p_step.
  std::string accel_model = "none";  ///< none | linear | pendulum
  std::string accel_units = "mGal";  ///< m/s2 | mGal | ug | g
  double accel_scale = 1.0;  ///< linear K, " per acceleration unit; != 0
  double accel_bias = 0.0;  ///< alpha_P at a = 0, "
  double accel_k2 = 0.0;  ///< linear K2, " per unit^2
  double accel_g = 9.80665;  ///< pendulum g, m/s2; > 0
  double accel = 0.0;  ///< constant acceleration, accel_units
  double accel_step = 0.0;  ///< smooth change of a (step_time, step_width), accel_units
  std::vector<double>
      accel_positions;  ///< known inputs of a multi-position record ("a1,a2,..."); empty: none
  double position_duration = 60.0;  ///< s per position; > 0
  // What the estimators are told (the "assumed" parameters of docs/theory.md 5.4).
  double assumed_omega0 = 0.1;  ///< rad/s
  double assumed_xi = 0.005;  ///< 1/s

  /// Throws std::invalid_argument naming the key and its valid range.
  void validate() const;
  /// The parameters an estimator is given: assumed w0/xi, the true dt, equilibrium and units.
  OscillatorParameters assumed_parameters() const;
  /// The true parameters at t = 0.
  OscillatorParameters true_parameters() const;
  /// Number of samples in the record.
  std::size_t sample_count() const;

  /// Sets a numeric key (every key but the text keys below); throws std::invalid_argument for a text or an
  /// unknown key, listing the known keys. The text form of any key (TOML, --set) is
  /// formats/scenario_toml.hpp's set_scenario_key().
  void set_number(std::string_view key, double value);
  /// Sets a text key (name, equilibrium, units, accel_model, accel_units), checking the value; throws
  /// std::invalid_argument naming the key. accel_positions is a list of numbers: the field itself.
  void set_text(std::string_view key, std::string_view value);
  /// The keys there are, in declaration order.
  static const std::vector<std::string>& keys();
  /// The value of a numeric key (all keys but name, equilibrium, units, accel_model, accel_units,
  /// accel_positions); nullopt for the others.
  std::optional<double> number(std::string_view key) const noexcept;
  /// The keys whose value is text (name, equilibrium, units, accel_model, accel_units, accel_positions).
  static bool is_text_key(std::string_view key) noexcept;
  /// The value of a text key as `set` takes it (accel_positions: "a1,a2,...", or "none" when empty);
  /// nullopt for the numeric keys.
  std::optional<std::string> text(std::string_view key) const;
  /// True when accel_model is not "none".
  bool has_acceleration() const noexcept { return accel_model != "none"; }
  /// The acceleration model of accel_* (signal units arcsec). Call only when has_acceleration().
  AccelerationModel acceleration_model() const;
  /// a(t), accel_units (header comment).
  double acceleration_at(double t) const noexcept;
};

/// docs/theory.md 5.3: w0 = 0.1, xi = 0.005, dt = 0.1, 600 s, A = 0.5 deg, phase 0.7, alpha_P = 100", sigma 1".
Scenario default_scenario();
/// docs/theory.md 5.4: the hard, non-stationary scenario.
Scenario hard_scenario();
/// The default scenario with four +5" steps of alpha_P, 120 s apart from t = 150 s, each within ~1 s
/// (step_width 0.3 s): a record on which an estimator must follow several changes (docs/tracking.md).
Scenario steps_scenario();
/// A one-hour survey line (evaluate/survey.hpp builds its track, anomaly and swell): the default element with
/// the linear acceleration model in mGal, K = 0.1"/mGal, bias -98000" (alpha_P near 60" at 1 g).
Scenario survey_scenario();
/// The hard scenario under adverse conditions: a near-resonant harmonic disturbance of 40" at w0 (modulated by
/// 50 %) and AR(1) noise of 1" with a 20 s correlation time, over 1200 s, so that the element's own oscillation
/// (5 deg, xi 0.0075: 2" at the end) decays below the disturbance's level after about 800 s.
Scenario adverse_scenario();
}  // namespace accelid
