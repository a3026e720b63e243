// accelid/pipeline/acceleration_spec.hpp: the acceleration model of the estimate pipeline's accel and
// accel_std columns (PipelineOptions::accel), from a calibration JSON file or from its numbers, as the
// command line's --accel* flags give them (their names are in the messages).
#pragma once

#include <optional>
#include <string>

#include "accelid/model/acceleration.hpp"

namespace accelid {

struct AccelerationSpec {
  std::string file;  ///< --accel cal.json (then none of the numbers)
  std::optional<double> scale, bias, k2, g;  ///< --accel-scale, --accel-bias, --accel-k2, --accel-g
  std::string model;  ///< --accel-model linear | pendulum (empty: not given, linear)
  std::string units;  ///< --accel-units (empty: the file's, or m/s2)
};

/// The model `spec` describes, or nullopt when it gives nothing. std::invalid_argument naming the setting for
/// a conflicting or incomplete set (or a units mismatch), FileAccessError for an unreadable file,
/// CalibrationFileError for a bad one.
std::optional<AccelerationModel> acceleration_model_from(const AccelerationSpec& spec,
                                                         AngleUnit signal_units);

}  // namespace accelid
