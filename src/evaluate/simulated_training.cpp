#include "accelid/evaluate/simulated_training.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include "accelid/model/parameters.hpp"
#include "accelid/simulate/simulator.hpp"

namespace accelid {

void SimulatedTrainingOptions::validate() const {
  require_parameter(records >= 1, "records", static_cast<double>(records), "must be >= 1");
  require_parameter(stride >= 1, "stride", static_cast<double>(stride), "must be >= 1 sample");
  require_parameter(std::isfinite(alpha_p_spread) && alpha_p_spread >= 0.0, "alpha_p_spread", alpha_p_spread,
                    "must be >= 0 arcsec");
}

TrainingSet simulated_training_set(const Scenario& scenario, int window, std::uint64_t first_seed,
                                   const SimulatedTrainingOptions& options) {
  options.validate();
  TrainingSet set(window);
  for (std::size_t r = 0; r < options.records; ++r) {
    const std::uint64_t seed = first_seed + r;
    // The record's own draws use a generator apart from the simulator's noise streams.
    std::mt19937_64 rng(seed ^ 0x5DEECE66DULL);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    Scenario varied = scenario;
    varied.alpha_p += options.alpha_p_spread * (2.0 * unit(rng) - 1.0);
    if (options.random_phase) varied.phase = 2.0 * std::numbers::pi * unit(rng);
    const SimulatedRecord record = simulate(varied, seed);
    set.add_record({record.alpha, record.alpha_p_true, record.alpha_c_true, record.alpha_s_true},
                   options.stride);
  }
  return set;
}

}  // namespace accelid
