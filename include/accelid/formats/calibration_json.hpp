// accelid/formats/calibration_json.hpp: the calibration file of `accelid calibrate` (JSON, format
// "accelid-acceleration-calibration", version 1; docs/acceleration.md has every field).
//
// Top level: format, version, status ("ok" | "positions_flagged" | "fit_rejected"), model ("linear" |
// "pendulum"), units (acceleration), signal_units (angle), g (m/s2), second_order, scale_factor,
// scale_factor_std, bias, bias_std, k2, k2_std, covariance {order: [bias, scale_factor, k2], matrix 3 x 3},
// fit {chi2, dof, p_value, chi2_threshold, flag_threshold, false_alarm, flagged}, settings {method, omega0,
// xi, dt, equilibrium, sigma (null: the method's default), settle, min_periods, source} and positions
// [{index, first_line, last_line, t_start, t_end, samples, known, alpha_p, alpha_p_std, status, fitted,
// residual, normalised_residual, flagged}]. The reader needs the top-level model fields; the std fields
// must agree with the covariance's diagonal (a hand-edited file that changed one and not the other is
// refused). Linear: alpha_P - bias = scale_factor * a + k2 * a^2; pendulum: alpha_P - bias =
// scale_factor * atan(a / g) (model/acceleration.hpp).
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "accelid/calibrate/calibration.hpp"
#include "accelid/model/acceleration.hpp"

namespace accelid {

inline constexpr const char* kCalibrationFormat = "accelid-acceleration-calibration";
inline constexpr int kCalibrationVersion = 1;

/// A calibration file that is malformed, of another format or version, or not "ok": what() is
/// "<source>: field '<name>': <problem>".
class CalibrationFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
/// The file is fine but made for other units than the caller's (a parameter conflict, not bad data).
class CalibrationUnitsError : public CalibrationFileError {
 public:
  using CalibrationFileError::CalibrationFileError;
};

/// What the reader checks the file against; an empty field is not checked.
struct CalibrationExpectation {
  std::optional<AccelUnit> units;
  std::optional<AngleUnit> signal_units;
};

/// The file's JSON text; `source` is the calibration record's name, kept in settings.source.
std::string calibration_to_json(const CalibrationResult& result, const CalibrationOptions& options,
                                std::string_view source);
/// Parses a file's text into the model it describes (with its covariance).
AccelerationModel parse_calibration_json(std::string_view text, std::string_view source,
                                         const CalibrationExpectation& expected = {});
/// Reads a file; CalibrationFileError if it cannot be read (the message says so) or is wrong.
AccelerationModel load_calibration_json(const std::filesystem::path& path,
                                        const CalibrationExpectation& expected = {});

}  // namespace accelid
