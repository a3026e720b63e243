#include "accelid/simulate/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace accelid {
namespace {

// One table drives set(), keys() and validation, so a key cannot be added to one and forgotten in another.
struct NumericKey {
  const char* name;
  double Scenario::*field;
};

constexpr NumericKey kNumericKeys[] = {
    {"omega0", &Scenario::omega0},
    {"xi", &Scenario::xi},
    {"dt", &Scenario::dt},
    {"duration", &Scenario::duration},
    {"amplitude_deg", &Scenario::amplitude_deg},
    {"phase", &Scenario::phase},
    {"release_interval", &Scenario::release_interval},
    {"alpha_p", &Scenario::alpha_p},
    {"alpha_p_step", &Scenario::alpha_p_step},
    {"step_time", &Scenario::step_time},
    {"step_width", &Scenario::step_width},
    {"step_count", &Scenario::step_count},
    {"step_interval", &Scenario::step_interval},
    {"thermal_drift", &Scenario::thermal_drift},
    {"thermal_tau", &Scenario::thermal_tau},
    {"harmonic_amp", &Scenario::harmonic_amp},
    {"harmonic_ratio", &Scenario::harmonic_ratio},
    {"harmonic_mod", &Scenario::harmonic_mod},
    {"harmonic_mod_period", &Scenario::harmonic_mod_period},
    {"harmonic_phase", &Scenario::harmonic_phase},
    {"forcing_amp", &Scenario::forcing_amp},
    {"forcing_ratio", &Scenario::forcing_ratio},
    {"omega0_drift", &Scenario::omega0_drift},
    {"omega0_drift_time", &Scenario::omega0_drift_time},
    {"omega0_step", &Scenario::omega0_step},
    {"omega0_step_time", &Scenario::omega0_step_time},
    {"k2", &Scenario::k2},
    {"sigma", &Scenario::sigma},
    {"ar1_sigma", &Scenario::ar1_sigma},
    {"ar1_tau", &Scenario::ar1_tau},
    {"outlier_rate", &Scenario::outlier_rate},
    {"outlier_amp", &Scenario::outlier_amp},
    {"quantisation", &Scenario::quantisation},
    {"dropout_rate", &Scenario::dropout_rate},
    {"time_jitter", &Scenario::time_jitter},
    {"dt_drift", &Scenario::dt_drift},
    {"accel_scale", &Scenario::accel_scale},
    {"accel_bias", &Scenario::accel_bias},
    {"accel_k2", &Scenario::accel_k2},
    {"accel_g", &Scenario::accel_g},
    {"accel", &Scenario::accel},
    {"accel_step", &Scenario::accel_step},
    {"position_duration", &Scenario::position_duration},
    {"assumed_omega0", &Scenario::assumed_omega0},
    {"assumed_xi", &Scenario::assumed_xi},
};

void require_finite_all(const Scenario& s) {
  for (const auto& key : kNumericKeys) {
    require_parameter(std::isfinite(s.*(key.field)), key.name, s.*(key.field), "must be a finite number");
  }
}

}  // namespace

const std::vector<std::string>& Scenario::keys() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out{"name", "equilibrium", "units"};
    for (const auto& key : kNumericKeys) out.emplace_back(key.name);
    out.insert(out.end(), {"accel_model", "accel_units", "accel_positions"});
    return out;
  }();
  return names;
}

bool Scenario::is_text_key(std::string_view key) noexcept {
  return key == "name" || key == "equilibrium" || key == "units" || key == "accel_model" ||
      key == "accel_units" || key == "accel_positions";
}

std::optional<std::string> Scenario::text(std::string_view key) const {
  if (key == "name") return name;
  if (key == "equilibrium") return std::string(to_string(equilibrium));
  if (key == "units") return std::string(to_string(units));
  if (key == "accel_model") return accel_model;
  if (key == "accel_units") return accel_units;
  if (key == "accel_positions") {
    if (accel_positions.empty()) return std::string("none");
    std::ostringstream m;
    m.precision(17);
    for (std::size_t i = 0; i < accel_positions.size(); ++i) m << (i ? "," : "") << accel_positions[i];
    return m.str();
  }
  return std::nullopt;
}

std::optional<double> Scenario::number(std::string_view key) const noexcept {
  for (const auto& k : kNumericKeys) {
    if (key == k.name) return this->*(k.field);
  }
  return std::nullopt;
}

namespace {

[[noreturn]] void throw_unknown_key(std::string_view key) {
  std::string known;
  for (const auto& k : Scenario::keys()) known += (known.empty() ? "" : ", ") + k;
  throw std::invalid_argument("unknown scenario key '" + std::string(key) + "'; known keys: " + known);
}

}  // namespace

void Scenario::set_number(std::string_view key, double value) {
  for (const auto& k : kNumericKeys) {
    if (key == k.name) {
      this->*(k.field) = value;
      return;
    }
  }
  if (is_text_key(key)) {
    throw std::invalid_argument("scenario key '" + std::string(key) + "' takes text, not a number");
  }
  throw_unknown_key(key);
}

void Scenario::set_text(std::string_view key, std::string_view value) {
  if (key == "name") {
    name = std::string(value);
  } else if (key == "equilibrium") {
    equilibrium = parse_equilibrium(value, "equilibrium");
  } else if (key == "units") {
    units = parse_angle_unit(value, "units");
  } else if (key == "accel_model") {
    if (value != "none") (void)parse_accel_model(value, "accel_model");
    accel_model = std::string(value);
  } else if (key == "accel_units") {
    (void)parse_accel_unit(value, "accel_units");
    accel_units = std::string(value);
  } else if (key == "accel_positions") {
    throw std::invalid_argument("scenario key 'accel_positions' is a list of numbers: set the field");
  } else if (number(key)) {
    throw std::invalid_argument("scenario key '" + std::string(key) + "' takes a number, not text");
  } else {
    throw_unknown_key(key);
  }
}

void Scenario::validate() const {
  require_finite_all(*this);
  true_parameters().validate();
  OscillatorParameters assumed = assumed_parameters();
  try {
    assumed.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("assumed parameters: ") + e.what());
  }
  require_parameter(duration > 0.0, "duration", duration, "must be > 0 s");
  require_parameter(duration / dt <= 1e9, "duration", duration, "must be <= 1e9 samples (duration/dt)");
  require_parameter(std::abs(amplitude_deg) < 180.0, "amplitude_deg", amplitude_deg,
                    "must be within (-180, 180) degrees");
  require_parameter(release_interval == 0.0 || release_interval >= dt, "release_interval", release_interval,
                    "must be 0 (one release) or >= dt s");
  require_parameter(step_width > 0.0, "step_width", step_width, "must be > 0 s");
  require_parameter(step_count >= 1.0 && step_count <= 1000.0 && step_count == std::floor(step_count),
                    "step_count", step_count, "must be an integer in [1, 1000]");
  require_parameter(step_interval > 0.0 && std::isfinite(step_interval), "step_interval", step_interval,
                    "must be > 0 s");
  require_parameter(thermal_tau > 0.0, "thermal_tau", thermal_tau, "must be > 0 s");
  require_parameter(harmonic_ratio >= 0.0, "harmonic_ratio", harmonic_ratio, "must be >= 0");
  require_parameter(harmonic_mod_period > 0.0, "harmonic_mod_period", harmonic_mod_period, "must be > 0 s");
  require_parameter(forcing_ratio >= 0.0, "forcing_ratio", forcing_ratio, "must be >= 0");
  require_parameter(omega0_step > -1.0, "omega0_step", omega0_step, "must be > -1 (w0 stays > 0)");
  require_parameter(omega0_drift_time > 0.0, "omega0_drift_time", omega0_drift_time, "must be > 0 s");
  require_parameter(1.0 + omega0_drift * duration / omega0_drift_time > 0.0, "omega0_drift", omega0_drift,
                    "must keep w0 > 0 over the record");
  require_parameter(sigma >= 0.0, "sigma", sigma, "must be >= 0 arcsec");
  require_parameter(ar1_sigma >= 0.0, "ar1_sigma", ar1_sigma, "must be >= 0 arcsec");
  require_parameter(ar1_tau > 0.0, "ar1_tau", ar1_tau, "must be > 0 s");
  require_parameter(outlier_rate >= 0.0 && outlier_rate <= 1.0, "outlier_rate", outlier_rate,
                    "must be in [0, 1]");
  require_parameter(quantisation >= 0.0, "quantisation", quantisation, "must be >= 0 arcsec");
  require_parameter(dropout_rate >= 0.0 && dropout_rate < 1.0, "dropout_rate", dropout_rate,
                    "must be in [0, 1)");
  require_parameter(time_jitter >= 0.0 && time_jitter <= 0.1, "time_jitter", time_jitter,
                    "must be in [0, 0.1] (std of the sample-time error, fraction of dt)");
  require_parameter(dt_drift > -0.5 && dt_drift < 0.5, "dt_drift", dt_drift,
                    "must be in (-0.5, 0.5) (relative change of the sampling interval over the record)");
  require_parameter(position_duration > 0.0, "position_duration", position_duration, "must be > 0 s");
  for (const double a : accel_positions) {
    require_parameter(std::isfinite(a), "accel_positions", a, "must hold finite numbers");
  }
  if (has_acceleration()) {
    if (accel_model == "linear") {
      require_parameter(accel_scale != 0.0, "accel_scale", accel_scale,
                        "must be != 0 arcsec per acceleration unit");
    } else {
      require_parameter(accel_k2 == 0.0, "accel_k2", accel_k2, "must be 0 for accel_model = pendulum");
    }
    require_parameter(accel_g > 0.0, "accel_g", accel_g, "must be > 0 m/s2");
  }
}

AccelerationModel Scenario::acceleration_model() const {
  AccelerationModel m;
  m.kind = parse_accel_model(accel_model, "accel_model");
  m.units = parse_accel_unit(accel_units, "accel_units");
  m.signal_units = AngleUnit::kArcsec;
  m.bias = accel_bias;
  m.g = accel_g;
  if (m.kind == AccelModelKind::kLinear) {
    m.scale_factor = accel_scale;
    m.k2 = accel_k2;
  } else {
    m.scale_factor = kNaN;  // the nominal 1 rad per rad
  }
  return m;
}

double Scenario::acceleration_at(double t) const noexcept {
  if (!accel_positions.empty()) {
    const double k = std::floor(t / position_duration + 1e-9);  // t = i dt lands a hair off the boundary
    const auto index =
        static_cast<std::size_t>(std::clamp(k, 0.0, static_cast<double>(accel_positions.size() - 1)));
    return accel_positions[index];
  }
  return accel + accel_step * 0.5 * (1.0 + std::tanh((t - step_time) / step_width));
}

OscillatorParameters Scenario::assumed_parameters() const {
  return {.omega0 = assumed_omega0, .xi = assumed_xi, .dt = dt, .equilibrium = equilibrium, .units = units};
}

OscillatorParameters Scenario::true_parameters() const {
  return {.omega0 = omega0, .xi = xi, .dt = dt, .equilibrium = equilibrium, .units = units};
}

std::size_t Scenario::sample_count() const {
  return static_cast<std::size_t>(std::floor(duration / dt + 0.5)) + 1;
}

Scenario default_scenario() { return Scenario{}; }

Scenario hard_scenario() {
  Scenario s;
  s.name = "hard";
  s.xi = 0.0075;  // true damping; the estimators are told 0.005
  s.omega0_drift = 0.03;  // +3 % over the record
  s.assumed_omega0 = 0.098;  // the algorithm's w0 is 2 % low
  s.assumed_xi = 0.005;
  s.amplitude_deg = 5.0;  // nonlinearity dw/w = -A^2/16 = -4.8e-4
  s.alpha_p_step = 10.0;  // +10" anomaly around t = 300 s
  s.thermal_drift = 5.0;
  s.thermal_tau = 300.0;
  s.harmonic_amp = 20.0;
  s.harmonic_ratio = 0.97;
  s.harmonic_mod = 0.5;
  s.forcing_amp = 1.0;
  s.forcing_ratio = 1.0;
  s.k2 = 0.005;
  s.sigma = 2.0;
  s.ar1_sigma = 1.0;
  s.ar1_tau = 5.0;
  s.outlier_rate = 0.005;
  s.outlier_amp = 20.0;
  s.quantisation = 0.5;
  return s;
}

Scenario adverse_scenario() {
  Scenario s = hard_scenario();
  s.name = "adverse";
  s.duration = 1200.0;
  s.harmonic_amp = 40.0;
  s.harmonic_ratio = 1.0;
  s.ar1_tau = 20.0;
  return s;
}

Scenario steps_scenario() {
  Scenario s;
  s.name = "steps";
  s.alpha_p_step = 5.0;
  s.step_count = 4.0;
  s.step_time = 150.0;
  s.step_interval = 120.0;
  s.step_width = 0.3;
  return s;
}

Scenario survey_scenario() {
  Scenario s;
  s.name = "survey";
  s.duration = 3600.0;
  s.accel_model = "linear";
  s.accel_units = "mGal";
  s.accel_scale = 0.1;
  s.accel_bias = -98000.0;
  return s;
}

}  // namespace accelid
