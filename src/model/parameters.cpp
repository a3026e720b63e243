#include "accelid/model/parameters.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

namespace accelid {

double radians_per_unit(AngleUnit unit) noexcept {
  switch (unit) {
    case AngleUnit::kRad: return 1.0;
    case AngleUnit::kDeg: return std::numbers::pi / 180.0;
    case AngleUnit::kArcsec: return std::numbers::pi / 648000.0;
  }
  return 1.0;
}

AngleUnit parse_angle_unit(std::string_view text, std::string_view what) {
  if (text == "rad") return AngleUnit::kRad;
  if (text == "deg") return AngleUnit::kDeg;
  if (text == "arcsec") return AngleUnit::kArcsec;
  throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                              "' is not a unit of angle: use rad, deg or arcsec");
}

Equilibrium parse_equilibrium(std::string_view text, std::string_view what) {
  if (text == "stable") return Equilibrium::kStable;
  if (text == "unstable") return Equilibrium::kUnstable;
  throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                              "' is not an equilibrium: use stable or unstable");
}

std::string_view to_string(AngleUnit unit) noexcept {
  switch (unit) {
    case AngleUnit::kRad: return "rad";
    case AngleUnit::kDeg: return "deg";
    case AngleUnit::kArcsec: return "arcsec";
  }
  return "rad";
}

std::string_view to_string(Equilibrium equilibrium) noexcept {
  return equilibrium == Equilibrium::kStable ? "stable" : "unstable";
}

void require_parameter(bool ok, std::string_view name, double value, std::string_view requirement) {
  if (ok) return;
  // The shortest text that reads back as the value: what the user typed (0.1), not 0.10000000000000001.
  char text[32];
  char* end = std::to_chars(text, text + sizeof text, value).ptr;
  throw std::invalid_argument(std::string(name) + " = " + std::string(text, end) +
                              " is out of range: " + std::string(requirement));
}

void OscillatorParameters::validate() const {
  require_parameter(std::isfinite(omega0) && omega0 > 0.0, "omega0", omega0, "must be > 0 rad/s");
  require_parameter(std::isfinite(xi) && xi >= 0.0, "xi", xi, "must be >= 0 1/s");
  require_parameter(std::isfinite(dt) && dt > 0.0, "dt", dt, "must be > 0 s");
  if (equilibrium == Equilibrium::kStable) {
    // An over-damped element does not oscillate: alpha_C/alpha_S and every estimator here lose meaning.
    require_parameter(xi < omega0, "xi", xi,
                      "must be < omega0 near the stable equilibrium (the element must oscillate)");
  }
}

double OscillatorParameters::damped_rate() const noexcept {
  return equilibrium == Equilibrium::kStable ? std::sqrt(omega0 * omega0 - xi * xi)
                                             : std::sqrt(omega0 * omega0 + xi * xi);
}

double OscillatorParameters::period() const noexcept {
  return equilibrium == Equilibrium::kStable ? 2.0 * std::numbers::pi / damped_rate()
                                             : std::numeric_limits<double>::infinity();
}

double OscillatorParameters::samples_per_period() const noexcept { return period() / dt; }

double OscillatorParameters::window_period() const noexcept {
  return equilibrium == Equilibrium::kStable ? period() : 2.0 * std::numbers::pi / omega0;
}

int window_from_periods(const OscillatorParameters& params, double periods, int min_samples,
                        std::string_view name) {
  require_parameter(std::isfinite(periods) && periods > 0.0, name, periods, "must be > 0 periods");
  const double samples = periods * (params.window_period() / params.dt);
  // Range check before the cast: a huge or NaN double must not become an int.
  const std::string requirement =
      "must give a window of >= " + std::to_string(min_samples) + " samples (and < 2e9)";
  require_parameter(std::isfinite(samples) && samples >= min_samples - 0.5 && samples < 2.0e9, name, periods,
                    requirement);
  return static_cast<int>(std::lround(samples));
}

}  // namespace accelid
