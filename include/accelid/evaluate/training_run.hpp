// accelid/evaluate/training_run.hpp: one training of the ADALINE as `accelid train` runs it: the nominal
// parameters, the window and sigma from the request (or its scenario), the training set (training_windows.hpp)
// split into training and validation windows, the start weights, and the Widrow-Hoff training.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "accelid/estimate/adaline/adaline_training.hpp"
#include "accelid/evaluate/calibration_training.hpp"
#include "accelid/formats/weights_json.hpp"

namespace accelid {

/// What to train on and how; the names in messages are the flags of `accelid train`.
struct TrainingRequest {
  std::string scenario;  ///< a scenario (built-in name or TOML file) to simulate; "" = a calibration record
  std::optional<double> omega0, xi;  ///< nominal w0, xi (default: the scenario's assumed ones)
  std::optional<double> sigma;  ///< sensor noise std, signal units (default: the scenario's)
  std::string equilibrium, units;  ///< "" = not given: stable, arcsec (or the scenario's)
  std::optional<int> window;  ///< K, samples (default: window_periods)
  std::optional<double> window_periods;  ///< K in damped periods (default 2)
  std::string init = "lsq";  ///< start weights: lsq | zero
  std::size_t records = 20, stride = 10;  ///< simulated records; samples between windows
  std::uint64_t seed = 1000;  ///< first seed of the simulated records
  double validation_fraction = 0.2;  ///< share of windows held out
  TrainingOptions training;
  std::string stopping = "validation";  ///< validation | paper
};

/// The trained weights and what the file records of the training. `read_calibration` reads the calibration
/// record (called only without a scenario, once the nominal w0 and xi are known to be given);
/// `reference_changes(n)` is told of windows skipped (training_windows); `progress` is the trainer's.
/// std::invalid_argument naming the flag for a bad request.
AdalineWeightsFile run_training(const TrainingRequest& request,
                                const std::function<CalibrationRecord()>& read_calibration,
                                const std::function<void(std::size_t)>& reference_changes,
                                const ProgressCallback& progress);

}  // namespace accelid
