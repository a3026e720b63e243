// accelid/evaluate/training_windows.hpp: the ADALINE's training windows for `accelid train`, from simulated
// records of a scenario (simulated_training.hpp) or cut from a calibration record (calibration_training.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>

#include "accelid/estimate/adaline/adaline_training.hpp"
#include "accelid/evaluate/calibration_training.hpp"
#include "accelid/evaluate/simulated_training.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid {

/// The windows of `window` samples: simulated records of `scenario` (seeds from `seed`, `simulated`'s records
/// and stride) when it is set, else cut from `record` every `simulated.stride` samples, where
/// `reference_changes(n)` is told of the n > 0 windows skipped because alpha_p_true changes within them.
/// std::runtime_error (naming the counts) for fewer than 2 complete windows.
TrainingSet training_windows(const std::optional<Scenario>& scenario, CalibrationRecord& record, int window,
                             std::uint64_t seed, const SimulatedTrainingOptions& simulated,
                             const std::function<void(std::size_t)>& reference_changes);

}  // namespace accelid
