// accelid/formats/calibration_report.hpp: what `accelid calibrate` says about a calibration
// (calibrate/calibration.hpp): the summary of its parameters and positions, and why a failed one failed.
#pragma once

#include <string>

#include "accelid/calibrate/calibration.hpp"

namespace accelid {

/// The parameters, the goodness of fit and the positions table (lines ending in '\n').
std::string calibration_summary(const CalibrationResult& r, const CalibrationOptions& o);

/// Why a calibration of status other than "ok" fails its goodness-of-fit test, naming `input` and the
/// flagged positions.
std::string calibration_failure(const CalibrationResult& r, const std::string& input);

}  // namespace accelid
