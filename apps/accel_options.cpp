#include "accel_options.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <utility>

#include "accelid/formats/calibration_json.hpp"

namespace accelid::cli {

void add_accel_options(CLI::App& cmd, AccelFlags& f) {
  auto* group = cmd.add_option_group("acceleration", "Acceleration columns accel, accel_std (every method)");
  group->add_option("--accel", f.file,
                    "Calibration JSON from `accelid calibrate` (model, K, bias, covariance)");
  group->add_option(
      "--accel-scale", f.scale,
      "Scale factor K: linear, signal units per acceleration unit; pendulum, signal units per rad "
      "(default: nominal)");
  group->add_option("--accel-bias", f.bias, "Bias (alpha_P at a = 0), signal units (default 0)");
  group->add_option("--accel-k2", f.k2,
                    "Linear model's second-order term K2, signal units per unit^2 (default 0)");
  group
      ->add_option("--accel-model", f.model,
                   "linear: alpha_P - bias = K a + K2 a^2 | pendulum: alpha_P - bias = "
                   "K atan(a / g)")
      ->check(CLI::IsMember({"linear", "pendulum"}));
  group
      ->add_option("--accel-units", f.units,
                   "Units of accel: m/s2 | mGal | ug | g (default: the file's, or m/s2)")
      ->check(CLI::IsMember({"m/s2", "mGal", "ug", "g"}));
  group->add_option("--accel-g", f.g, "Pendulum model's g, m/s2 (default 9.80665)");
}

std::optional<AccelerationModel> accel_model_from(const AccelFlags& f, AngleUnit signal_units) {
  const bool numbers = f.scale || f.bias || f.k2 || f.g || !f.model.empty();
  if (f.file.empty() && !numbers) {
    if (!f.units.empty())
      throw CliError(kExitUsage, "--accel-units needs --accel FILE or --accel-scale/--accel-model");
    return std::nullopt;
  }
  std::optional<AccelUnit> units;
  if (!f.units.empty()) units = parse_accel_unit(f.units, "--accel-units");
  if (!f.file.empty()) {
    if (numbers) {
      throw CliError(kExitUsage,
                     "--accel FILE gives the model: do not combine it with --accel-scale, --accel-bias, "
                     "--accel-k2, --accel-model or --accel-g");
    }
    if (!std::ifstream(f.file))
      throw CliError(kExitIo, "cannot read '" + f.file + "': " + std::strerror(errno));
    try {
      return load_calibration_json(f.file,
                                   CalibrationExpectation{.units = units, .signal_units = signal_units});
    } catch (const CalibrationUnitsError& e) {
      throw CliError(kExitUsage, e.what());
    } catch (const CalibrationFileError& e) { throw CliError(kExitBadInput, e.what()); }
  }
  AccelerationModel m;
  m.kind = f.model.empty() ? AccelModelKind::kLinear : parse_accel_model(f.model, "--accel-model");
  m.signal_units = signal_units;
  m.units = units.value_or(AccelUnit::kMetrePerSecond2);
  if (m.kind == AccelModelKind::kLinear) {
    if (!f.scale)
      throw CliError(kExitUsage,
                     "--accel-model linear needs --accel-scale K (signal units per acceleration unit)");
    if (f.g) throw CliError(kExitUsage, "--accel-g is for --accel-model pendulum");
    m.scale_factor = *f.scale;
    m.k2 = f.k2.value_or(0.0);
  } else {
    if (f.k2) throw CliError(kExitUsage, "--accel-k2 is for --accel-model linear");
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
    throw CliError(kExitUsage, message);
  }
  return m;
}

}  // namespace accelid::cli
