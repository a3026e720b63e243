#include "accelid/evaluate/training_windows.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace accelid {

TrainingSet training_windows(const std::optional<Scenario>& scenario, CalibrationRecord& record, int window,
                             std::uint64_t seed, const SimulatedTrainingOptions& simulated,
                             const std::function<void(std::size_t)>& reference_changes) {
  TrainingSet all(window);
  std::size_t changes = 0;
  if (scenario) {
    all = simulated_training_set(*scenario, window, seed, simulated);
  } else {
    CalibrationTrainingSet set = calibration_training_set(record, window, simulated.stride);
    changes = set.reference_changes;
    if (changes > 0 && reference_changes) reference_changes(changes);
    all = std::move(set.set);
  }
  if (all.size() < 2) {
    throw std::runtime_error("only " + std::to_string(all.size()) + " complete training windows of " +
                             std::to_string(window) + " samples (" +
                             std::to_string(all.skipped_windows() - changes) + " skipped for gaps, " +
                             std::to_string(changes) +
                             " because alpha_p_true changes within them): "
                             "use a longer record (with a constant reference) or a shorter --window");
  }
  return all;
}

}  // namespace accelid
