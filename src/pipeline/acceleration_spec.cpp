#include "accelid/pipeline/acceleration_spec.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <utility>

#include "accelid/formats/calibration_json.hpp"
#include "accelid/formats/output_file.hpp"

namespace accelid {

std::optional<AccelerationModel> acceleration_model_from(const AccelerationSpec& f, AngleUnit signal_units) {
  const bool numbers = f.scale || f.bias || f.k2 || f.g || !f.model.empty();
  if (f.file.empty() && !numbers) {
    if (!f.units.empty())
      throw std::invalid_argument("--accel-units needs --accel FILE or --accel-scale/--accel-model");
    return std::nullopt;
  }
  std::optional<AccelUnit> units;
  if (!f.units.empty()) units = parse_accel_unit(f.units, "--accel-units");
  if (!f.file.empty()) {
    if (numbers) {
      throw std::invalid_argument(
          "--accel FILE gives the model: do not combine it with --accel-scale, --accel-bias, "
          "--accel-k2, --accel-model or --accel-g");
    }
    if (!std::ifstream(f.file))
      throw FileAccessError("cannot read '" + f.file + "': " + std::strerror(errno));
    try {
      return load_calibration_json(f.file,
                                   CalibrationExpectation{.units = units, .signal_units = signal_units});
    } catch (const CalibrationUnitsError& e) { throw std::invalid_argument(e.what()); }
  }
  AccelerationModel m;
  m.kind = f.model.empty() ? AccelModelKind::kLinear : parse_accel_model(f.model, "--accel-model");
  m.signal_units = signal_units;
  m.units = units.value_or(AccelUnit::kMetrePerSecond2);
  if (m.kind == AccelModelKind::kLinear) {
    if (!f.scale)
      throw std::invalid_argument(
          "--accel-model linear needs --accel-scale K (signal units per acceleration unit)");
    if (f.g) throw std::invalid_argument("--accel-g is for --accel-model pendulum");
    m.scale_factor = *f.scale;
    m.k2 = f.k2.value_or(0.0);
  } else {
    if (f.k2) throw std::invalid_argument("--accel-k2 is for --accel-model linear");
    m.scale_factor = f.scale.value_or(kNaN);
    m.g = f.g.value_or(kStandardGravity);
  }
  m.bias = f.bias.value_or(0.0);
  try {
    m.validate();
  } catch (const std::invalid_argument& e) {
    // The model names its fields; the user knows the flags.
    std::string message = e.what();
    for (const auto& [field, flag] :
         {std::pair{"scale_factor", "--accel-scale"}, std::pair{"bias", "--accel-bias"},
          std::pair{"k2", "--accel-k2"}, std::pair{"g", "--accel-g"}}) {
      if (message.rfind(std::string(field) + " ", 0) == 0)
        message = flag + message.substr(std::strlen(field));
    }
    throw std::invalid_argument(message);
  }
  return m;
}

}  // namespace accelid
