// accelid/evaluate/calibration_training.hpp: an ADALINE training set cut from a calibration record (`accelid
// train --calibration`), the counterpart of simulated_training.hpp for measured data with a reference.
//
// The record is a CSV with t, alpha and the reference alpha_p_true (required: without it there is nothing to
// learn from), optionally alpha_c_true and alpha_s_true; missing rows (a time step of m dt) become NaN samples
// on the regular time grid. A constant-coefficient estimator cannot fit a window over which alpha_P itself
// changes (a reference that steps): such windows would teach it the step, so they are left out and counted.
#pragma once

#include <cstddef>
#include <istream>
#include <optional>
#include <string>
#include <vector>

#include "accelid/estimate/adaline/adaline_training.hpp"

namespace accelid {

/// A calibration record on the regular time grid (NaN where rows are missing).
struct CalibrationRecord {
  std::vector<double> alpha, p, c, s;  ///< alpha, alpha_p_true, alpha_c_true, alpha_s_true
  bool has_c = false, has_s = false;  ///< whether the record has alpha_c_true, alpha_s_true
  double dt = 0.0;  ///< the sampling interval, s (given, or from the time stamps)
};

/// Reads the record from `in` (named `source`); CsvError naming the place for a record without
/// alpha_p_true or with fewer than two rows.
CalibrationRecord read_calibration_record(std::istream& in, const std::string& source,
                                          const std::string& time_column, const std::string& signal_column,
                                          std::optional<double> dt);

/// Marks the reference of each training window's newest sample as missing when alpha_p_true changes within
/// the window (any difference between neighbours beyond rounding), so that TrainingSet skips the window;
/// returns how many. Windows end every `stride` samples from the first full one.
std::size_t drop_windows_with_reference_change(std::vector<double>& p, int window, std::size_t stride);

struct CalibrationTrainingSet {
  TrainingSet set;
  std::size_t reference_changes = 0;  ///< windows left out because alpha_p_true changes within them
};

/// The windows of `window` samples every `stride` samples of `record` (its alpha_p_true is changed as
/// drop_windows_with_reference_change says).
CalibrationTrainingSet calibration_training_set(CalibrationRecord& record, int window, std::size_t stride);

}  // namespace accelid
