// accelid/evaluate/method_options_table.hpp: the descriptor rows of MethodOptions' own fields
// (estimate/option_table.hpp), the flat `evaluate --set/--sweep` keys, each with the methods it configures.
// Every field of every estimator's Options is an evaluate key too, METHOD.NAME (sweep.hpp); the two flat
// keys kalman_q_r and adaptive_alpha_p_walk are the same settings as kalman.q_r and adaptive.alpha_p_walk.
#pragma once

#include <array>

#include "accelid/estimate/adaline/adaline_options_table.hpp"
#include "accelid/estimate/option_table.hpp"
#include "accelid/evaluate/methods.hpp"

namespace accelid {

inline constexpr std::array<OptionRow<MethodOptions>, 9> kMethodOptionRows{{
    {.name = "window_periods",
     .real = &MethodOptions::window_periods,
     .range = range::above(0.0),
     .requirement = "must be > 0 periods",
     .doc = "LSQ, ADALINE and window-fit window, damped periods of the assumed parameters",
     .methods = "lsq,adaline,window-fit"},
    {.name = "kalman_q_r",
     .real = &MethodOptions::kalman_q_r,
     .range = range::at_least(0.0),
     .requirement = "must be >= 0 (signal units^2 per step)",
     .doc = "Kalman random-walk variance of alpha_P per step, signal units^2 (also kalman.q_r)",
     .methods = "kalman"},
    {.name = "adaptive_alpha_p_walk",
     .real = &MethodOptions::adaptive_alpha_p_walk,
     .range = range::at_least(0.0),
     .requirement = "must be >= 0 (signal units / sqrt(s))",
     .doc =
         "Adaptive estimator's random walk of alpha_P, signal units / sqrt(s) (also adaptive.alpha_p_walk)",
     .methods = "adaptive"},
    {.name = "adaline_records",
     .count = &MethodOptions::adaline_records,
     .range = range::at_least(1.0),
     .requirement = "must be >= 1",
     .doc = "Simulated records the ADALINE is trained on",
     .methods = "adaline"},
    {.name = "adaline_stride",
     .count = &MethodOptions::adaline_stride,
     .range = range::at_least(1.0),
     .requirement = "must be >= 1 sample",
     .doc = "Samples between the newest samples of consecutive training windows",
     .methods = "adaline"},
    {.name = "adaline_epochs",
     .integer = &MethodOptions::adaline_epochs,
     .range = range::interval(1.0, false, 1e6, false),
     .requirement = "must be in [1, 1e6] epochs",
     .doc = "Training epochs at most",
     .methods = "adaline"},
    {.name = "adaline_gamma",
     .real = &MethodOptions::adaline_gamma,
     .range = range::interval(0.0, true, 1.0, true),
     .requirement = "must be in (0, 1) (0 < 2 gamma < 2)",
     .doc = "Training gain gamma of eq. (21) (the ADALINE's training_gamma)",
     .methods = "adaline"},
    {.name = "adaline_validation",
     .real = &MethodOptions::adaline_validation,
     .range = range::interval(0.0, true, 1.0, true),
     .requirement = "must be in (0, 1)",
     .doc = "Fraction of the training windows held out for the validation stopping rule",
     .methods = "adaline"},
    {.name = "adaline_seed",
     .seed = &MethodOptions::adaline_seed,
     .range = range::at_least(0.0),
     .requirement = "must be a whole number >= 0",
     .doc = "Seed of the first training record",
     .methods = "adaline"},
}};

}  // namespace accelid
