// accelid/evaluate/simulated_training.hpp: ADALINE training sets cut from simulated records of a scenario.
//
// Training itself (estimate/adaline/adaline_training.hpp) takes any TrainingSet and knows nothing of the
// simulator; this is the part that makes a set from simulate/, so it lives above both (`accelid train`,
// MethodFactory's on-the-fly training and Python's simulated_training_set use it).
#pragma once

#include <cstddef>
#include <cstdint>

#include "accelid/estimate/adaline/adaline_training.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid {

/// How simulated_training_set varies the records.
struct SimulatedTrainingOptions {
  std::size_t records = 10;  ///< simulated records, seeds first_seed, first_seed + 1, ...; >= 1
  std::size_t stride = 10;  ///< samples between the newest samples of consecutive windows; >= 1
  /// Each record's alpha_P is drawn from U(scenario.alpha_p -/+ this), arcsec (scenario units); >= 0.
  /// A spread >> sigma ||l_P|| keeps the MSE-optimal (Wiener) weights at DC gain 1: with a constant
  /// alpha_P they would shrink towards the constant (docs/theory.md 3.5.3), a bias for any other alpha_P.
  /// NLMS moves that way only slowly, but the training set should not invite it.
  double alpha_p_spread = 100.0;
  bool random_phase = true;  ///< draw each record's release phase from U(0, 2 pi)
  /// Throws std::invalid_argument naming the field and its valid range.
  void validate() const;
};

/// Windows cut from simulated records of `scenario`, varied per record as `options` says (the draws come
/// from std::mt19937_64 seeded with the record's seed), with the simulator's truth columns alpha_p_true,
/// alpha_c_true, alpha_s_true as references.
TrainingSet simulated_training_set(const Scenario& scenario, int window, std::uint64_t first_seed,
                                   const SimulatedTrainingOptions& options = {});

}  // namespace accelid
