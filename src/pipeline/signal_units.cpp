#include "accelid/pipeline/signal_units.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "accelid/estimate/option_tables.hpp"
#include "accelid/pipeline/scaled_estimator.hpp"

namespace accelid {

bool is_angle_unit(std::string_view units) { return units == "rad" || units == "deg" || units == "arcsec"; }

void check_signal_units(const std::string& units, std::optional<double> signal_scale, bool sigma_given,
                        std::string_view method, const SignalUnitNames& n) {
  const auto refuse = [](const std::string& text) { throw std::invalid_argument(text); };
  if (is_angle_unit(units)) {
    if (signal_scale) {
      refuse(n.signal_scale + " is for a signal that is not an angle (" + n.units + " NAME); the scale of " +
             n.units + " " + units + " is known");
    }
    return;
  }
  if (units == "linear" && signal_scale)
    refuse(n.units + " linear is a signal of unknown scale: drop " + n.signal_scale);
  if (units != "linear" && !signal_scale) {
    refuse(n.units + " " + units + " is not an angle: give " + n.signal_scale +
           " RAD_PER_UNIT (radians per " + units + "), or " + n.units + " linear when the scale is unknown");
  }
  if (signal_scale && !(*signal_scale > 0.0 && std::isfinite(*signal_scale)))
    refuse(n.signal_scale + " must be > 0 (radians per " + units + ")");
  if (!sigma_given && method != "adaptive") {
    refuse(n.units + " " + units + ": give " + n.sigma + ", the sensor noise std in " + units +
           " (the default, 1 arcsec, is an angle)");
  }
  if (method == "adaline")
    refuse(n.units + " " + units + ": the ADALINE's weights are trained for an angle unit");
}

double linear_signal_scale(std::span<const double> alpha) {
  double sum = 0.0, sum2 = 0.0;
  long n = 0;
  for (double a : alpha) {
    if (!std::isfinite(a)) continue;
    sum += a;
    sum2 += a * a;
    ++n;
  }
  if (n < 2) return 1.0;
  const double mean = sum / static_cast<double>(n);
  const double spread = std::sqrt(std::max(0.0, sum2 / static_cast<double>(n) - mean * mean) * 2.0);
  return spread > 0.0 && std::isfinite(1e-3 / spread) ? 1e-3 / spread : 1.0;
}

void scale_signal_options(EstimatorSettings& settings, double s) {
  visit_option_tables([&](Method, auto rows) {
    auto& o = options_of(settings, rows);
    for (const auto& row : rows) {
      if (row.unit_power == 0 || row.real == nullptr) continue;
      o.*row.real *= row.unit_power == 1 ? s : s * s;
    }
  });
}

SignalScale::SignalScale(std::string units, std::optional<double> radians_per_unit)
    : units_(std::move(units)), scale_(radians_per_unit.value_or(0.0)) {}

void SignalScale::take_from(std::span<const double> alpha) {
  if (linear()) scale_ = linear_signal_scale(alpha);
}

double SignalScale::settle(RunChecks& checks) {
  if (!(scale_ > 0.0)) scale_ = 1.0;  // no rows seen (cannot be estimated anyway)
  checks.set_signal_scale(scale_);
  return scale_;
}

std::unique_ptr<Estimator> SignalScale::wrap(std::unique_ptr<Estimator> inner, RunChecks& checks) const {
  std::ostringstream text;
  if (linear()) {
    text << "units: linear, a sensor of unknown scale: read as " << scale_
         << " rad per unit, which makes the swing 1e-3 rad (sin(a) = a); alpha_P, alpha_C, alpha_S and "
            "their std are in the input's units";
  } else {
    text << "units: the signal is in " << units_ << ", " << scale_ << " rad per " << units_
         << " (--signal-scale); alpha_P, alpha_C, alpha_S and their std are in " << units_;
  }
  checks.note(text.str());
  return std::make_unique<ScaledEstimator>(std::move(inner), scale_);
}

std::function<bool(std::span<const double>, double, bool)> held_rows_prefix(
    std::shared_ptr<StartupGuess> startup, bool hold_for_startup, std::shared_ptr<SignalScale> scale) {
  const bool linear = scale && scale->linear();
  if (!(startup && hold_for_startup) && !linear) return {};
  return [startup, scale, linear](std::span<const double> alpha, double dt, bool at_end) {
    const bool done = startup ? startup->observe(alpha, dt, at_end) : alpha.size() >= 1024 || at_end;
    if (done && linear) scale->take_from(alpha);
    return done;
  };
}

}  // namespace accelid
