#include "accelid/pipeline/estimator_recipe.hpp"

#include <cmath>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/formats/weights_json.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/pipeline/checked_estimator.hpp"

namespace accelid {
namespace {

/// kalman and lsq without a given sigma: 1" in the signal units (docs/theory.md 2.5's example).
constexpr double kDefaultSigmaArcsec = 1.0;

std::string method_text(const EstimatorRecipe& r) {
  return r.names.method + std::string(to_string(r.method)) + r.names.method_end;
}

OscillatorParameters nominal_parameters(const EstimatorRecipe& r, std::optional<double> omega0,
                                        std::optional<double> xi, double dt) {
  if (!omega0 || !xi) {
    throw std::invalid_argument(method_text(r) + " needs " + r.names.omega0 + " and " + r.names.xi +
                                " (the element's w0, rad/s, and xi, 1/s)");
  }
  OscillatorParameters p{
      .omega0 = *omega0, .xi = *xi, .dt = dt, .equilibrium = r.equilibrium, .units = r.angle_units()};
  p.validate();
  return p;
}

int window_of(const EstimatorRecipe& r, const OscillatorParameters& p) {
  const int given = (r.window ? 1 : 0) + (r.window_s ? 1 : 0) + (r.window_periods ? 1 : 0);
  if (given > 1) {
    throw std::invalid_argument("give only one of " + r.names.window + ", " + r.names.window_s + ", " +
                                r.names.window_periods);
  }
  if (r.window_s) return lsq_window_from_seconds(p, *r.window_s);
  if (r.window_periods) return lsq_window_from_periods(p, *r.window_periods);
  if (r.window) return *r.window;
  return lsq_window_from_periods(p, 2.0);
}

double sigma_or_one_arcsec(const EstimatorRecipe& r, const OscillatorParameters& p) {
  return r.sigma ? *r.sigma : arcsec_to_units(kDefaultSigmaArcsec, p.units);
}

void set_memory(const EstimatorRecipe& r, AdaptiveEkf::Options& o) {
  const RecipeNames& n = r.names;
  if (r.memory_periods && r.memory_s)
    throw std::invalid_argument("give only one of " + n.memory_periods + ", " + n.memory_s);
  o.memory_whole = o.memory_whole || r.memory == "whole";
  if (o.memory_whole && (r.memory_periods || r.memory_s)) {
    throw std::invalid_argument("--memory whole has no length: drop " + n.memory_periods + " / " +
                                n.memory_s);
  }
  if (r.memory_periods) {
    if (!(*r.memory_periods > 0.0 && std::isfinite(*r.memory_periods)))
      throw std::invalid_argument(n.memory_periods + " must be > 0 (damped periods of the first guess)");
    o.memory_periods = *r.memory_periods;
  }
  if (r.memory_s) {
    if (!(*r.memory_s > 0.0 && std::isfinite(*r.memory_s)))
      throw std::invalid_argument(n.memory_s + " must be > 0 s");
    o.memory_s = *r.memory_s;
  }
}

std::unique_ptr<Estimator> make_adaline(const EstimatorRecipe& r, double dt, RunChecks& checks) {
  const AdalineWeightsFile file =
      load_weights_json(r.weights, WeightsExpectation{.window = r.window.value_or(0), .dt = dt});
  EstimatorSettings settings = r.settings;
  Adaline::Options& o = settings.adaline;
  o.window = file.window();
  o.sigma = r.sigma ? *r.sigma : file.training.sigma_dk;
  if (r.units != to_string(file.nominal.units)) {
    throw std::invalid_argument(r.names.units + " " + r.units + " differs from the weights file's units (" +
                                std::string(to_string(file.nominal.units)) + ")");
  }
  settings.adaline_weights = file.weights;
  return make_checked_estimator(r.method, file.nominal, settings, checks);
}

/// The estimator of `r`, whose settings are in the units of the estimator's angle; `radians_per_unit` is the
/// signal's scale (for the first guess).
std::unique_ptr<Estimator> make_in_units(const EstimatorRecipe& r, double dt, RunChecks& checks,
                                         StartupGuess* startup, double radians_per_unit) {
  std::optional<double> omega0 = r.omega0, xi = r.xi;
  if (startup) std::tie(omega0, xi) = startup->first_guess(checks, radians_per_unit);
  if (r.method == Method::kAdaline) return make_adaline(r, dt, checks);
  const OscillatorParameters p = nominal_parameters(r, omega0, xi, dt);
  if (r.method == Method::kKalman && r.settings.kalman.model == StateModel::kPrecessionAzimuth &&
      p.equilibrium == Equilibrium::kUnstable) {
    checks.warn("model",
                "--model precession-azimuth near the unstable equilibrium is anti-damped "
                "(alpha'' - 2 xi alpha' - w0^2 alpha = 0), not equation (1); --model precession "
                "(damping in tilt) or ode fit equation (1)");
  }
  EstimatorSettings settings = recipe_settings(r, p);
  if (r.method == Method::kAdaptive) {
    AdaptiveEkf::Options& o = settings.adaptive;
    if (startup) o.startup_periods = startup->window_periods(o.startup_periods);
    if (r.startup_s) o.startup_periods = startup_periods_from_seconds(*r.startup_s, p);
  }
  return make_checked_estimator(r.method, p, settings, checks, r.smooth);
}

/// `r` with every setting in signal units in radians, for a signal of `radians_per_unit` (scaled_estimator.hpp).
EstimatorRecipe in_radians(const EstimatorRecipe& r, double radians_per_unit) {
  EstimatorRecipe out = r;
  out.units = "rad";
  if (out.sigma) *out.sigma *= radians_per_unit;
  scale_signal_options(out.settings, radians_per_unit);
  return out;
}

/// A message about the window (validate()'s "window = ...") names the form that gave it.
std::string with_window_form(const EstimatorRecipe& r, const std::string& message) {
  if (message.rfind("window = ", 0) != 0 || !(r.window_s || r.window_periods)) return message;
  return (r.window_s ? r.names.window_s + " " + format_number(*r.window_s)
                     : r.names.window_periods + " " + format_number(*r.window_periods)) +
      " gives " + message;
}

}  // namespace

EstimatorSettings recipe_settings(const EstimatorRecipe& r, const OscillatorParameters& p) {
  EstimatorSettings settings = r.settings;
  switch (r.method) {
    case Method::kKalman: settings.kalman.sigma = sigma_or_one_arcsec(r, p); break;
    case Method::kLsq:
      settings.lsq.window = window_of(r, p);
      settings.lsq.sigma = sigma_or_one_arcsec(r, p);
      break;
    case Method::kAdaptive:
      settings.adaptive.noise_std = r.sigma ? *r.sigma : 0.0;
      set_memory(r, settings.adaptive);
      break;
    case Method::kWindowFit: settings.window_fit.window = window_of(r, p); break;
    case Method::kAdaline: break;
  }
  return settings;
}

EstimatorRecipe EstimatorRecipe::from_settings(Method method, const EstimatorSettings& settings) {
  EstimatorRecipe r;
  r.method = method;
  r.settings = settings;
  switch (method) {
    case Method::kKalman: r.sigma = settings.kalman.sigma; break;
    case Method::kLsq:
      r.sigma = settings.lsq.sigma;
      r.window = settings.lsq.window;
      break;
    case Method::kAdaline: r.sigma = settings.adaline.sigma; break;
    case Method::kAdaptive: r.sigma = settings.adaptive.noise_std; break;
    case Method::kWindowFit: r.window = settings.window_fit.window; break;
  }
  return r;
}

AngleUnit EstimatorRecipe::angle_units() const {
  return is_angle_unit(units) ? parse_angle_unit(units, names.units) : AngleUnit::kRad;
}

std::function<bool(std::span<const double>, double, bool)> RecipeRun::held_rows(bool follow) const {
  return held_rows_prefix(startup, !(follow && omega0_given), scale);
}

RecipeRun prepare_estimator(const EstimatorRecipe& recipe, RunChecks::Listener listener) {
  RecipeRun run;
  const Method m = recipe.method;
  run.omega0_given = recipe.omega0.has_value();
  run.checks = std::make_shared<RunChecks>(
      run_check_settings(m, recipe.units == "linear" ? "(input units)" : recipe.units), std::move(listener));
  if (m == Method::kAdaptive || (m == Method::kWindowFit && !(recipe.omega0 && recipe.xi))) {
    run.startup =
        std::make_shared<StartupGuess>(recipe.omega0, recipe.xi, recipe.startup_s, std::string(to_string(m)));
  }
  if (!is_angle_unit(recipe.units))
    run.scale = std::make_shared<SignalScale>(recipe.units, recipe.signal_scale);
  run.factory = [recipe, checks = run.checks, startup = run.startup,
                 scale = run.scale](double dt) -> std::unique_ptr<Estimator> {
    try {
      if (!scale) {
        return make_in_units(recipe, dt, *checks, startup.get(), radians_per_unit(recipe.angle_units()));
      }
      const double radians = scale->settle(*checks);
      return scale->wrap(make_in_units(in_radians(recipe, radians), dt, *checks, startup.get(), radians),
                         *checks);
    } catch (const std::invalid_argument& e) {
      std::string message = with_window_form(recipe, e.what());
      if (message == e.what()) throw;
      throw std::invalid_argument(message);
    }
  };
  return run;
}

}  // namespace accelid
