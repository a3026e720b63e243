// accelid/estimate/adaline/adaline_options_table.hpp: the descriptor rows of Adaline::Options (the online
// estimator, `accelid estimate --method adaline`) and of TrainingOptions (`accelid train`), option_table.hpp.
// The two gains are distinct options: the online gamma (--online-gamma; --gamma of `estimate`) and the
// training gamma (--training-gamma; --gamma of `train`). init is a word row; nominal (the weights file's, or
// the evaluation's assumed parameters), stopping, neurons, shuffle and seed are set by hand.
#pragma once

#include <array>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/adaline/adaline_training.hpp"
#include "accelid/estimate/option_table.hpp"

namespace accelid {

/// Adaline::Options::nominal (OscillatorParameters) is no row: what sets it, for the docs and the parity test
/// (Python sets it as options.nominal).
inline constexpr std::string_view kAdalineNominalSetBy =
    "the weights file's nominal parameters (accelid estimate --weights); the evaluation's assumed parameters";

inline constexpr std::string_view kWidrowHoffRequirement =
    "must satisfy 0 < 2 gamma < 2 (normalised LMS stability), i.e. 0 < gamma < 1";

inline constexpr std::array<OptionRow<Adaline::Options>, 8> kAdalineOptionRows{{
    {.name = "init",
     .doc = "Start weights without a weights file: lsq (the LS rows of the nominal parameters) | zero",
     .word = [](const Adaline::Options& o) { return std::string(to_string(o.init)); },
     .set_word = [](Adaline::Options& o, std::string_view w) { o.init = parse_weight_init(w, "init"); },
     .words = "lsq | zero",
     .closed_words = true,
     .no_flag = "accelid estimate --method adaline starts from the trained weights of --weights"},
    {.name = "window",
     .integer = &Adaline::Options::window,
     .range = range::at_least(3.0),
     .requirement = "must be >= 3 samples (three unknowns)",
     .doc = "Delay-line length K, samples (CLI: checked against the weights file's K)",
     .flag = "--window"},
    {.name = "gamma",
     .real = &Adaline::Options::gamma,
     .range = range::interval(0.0, true, 1.0, true),
     .requirement = kWidrowHoffRequirement,
     .doc = "Online adaptation gain (0 < 2 gamma < 2)",
     .flag = "--gamma,--online-gamma"},
    {.name = "eps",
     .real = &Adaline::Options::eps,
     .range = range::above(0.0),
     .requirement = "must be > 0 (signal units^2)",
     .doc = "Online adaptation: regularisation of x^T x, signal units^2",
     .flag = "--online-eps",
     .unit_power = 2},
    {.name = "sigma",
     .real = &Adaline::Options::sigma,
     .range = range::nan_or_above(0.0),
     .requirement = "must be > 0 (signal units), or NaN for no alpha_p_std",
     .doc = "Sensor noise std, signal units (not given: no alpha_p_std; CLI: the weights file's)",
     .flag = "--sigma",
     .unit_power = 1},
    alarm_rate_row<Adaline::Options>(),
    consistency_window_row<Adaline::Options>(),
    noise_model_row<Adaline::Options>(),
}};

/// TrainingOptions: the flags of `accelid train` (its own command, so --gamma there is the training gain).
inline constexpr std::array<OptionRow<TrainingOptions>, 7> kTrainingOptionRows{{
    {.name = "gamma",
     .real = &TrainingOptions::gamma,
     .range = range::interval(0.0, true, 1.0, true),
     .requirement = kWidrowHoffRequirement,
     .doc = "Training gain gamma of eq. (21); 0 < 2 gamma < 2",
     .flag = "--gamma,--training-gamma"},
    {.name = "eps",
     .real = &TrainingOptions::eps,
     .range = range::above(0.0),
     .requirement = "must be > 0 (signal units^2)",
     .doc = "Regularisation of x^T x",
     .flag = "--eps",
     .unit_power = 2},
    {.name = "max_epochs",
     .integer = &TrainingOptions::max_epochs,
     .range = range::at_least(1.0),
     .requirement = "must be >= 1",
     .doc = "Maximum passes over the training set",
     .flag = "--max-epochs"},
    {.name = "sigma_dk",
     .real = &TrainingOptions::sigma_dk,
     .range = range::above(0.0),
     .requirement = "must be > 0 (signal units)",
     .doc = "Sensor noise std sigma_DK, signal units (train not given: the scenario's)",
     .flag = "--sigma",
     .unit_power = 1},
    {.name = "reference_variance",
     .real = &TrainingOptions::reference_variance,
     .range = range::at_least(0.0),
     .requirement = "must be >= 0 (signal units^2)",
     .doc = "Variance of the reference values themselves, signal units^2 (the paper rule's bound)",
     .flag = "--reference-variance",
     .unit_power = 2},
    {.name = "patience",
     .integer = &TrainingOptions::patience,
     .range = range::at_least(1.0),
     .requirement = "must be >= 1 epoch",
     .doc = "Epochs without validation improvement",
     .flag = "--patience"},
    {.name = "min_relative_improvement",
     .real = &TrainingOptions::min_relative_improvement,
     .range = range::interval(0.0, false, 1.0, true),
     .requirement = "must be in [0, 1)",
     .doc = "An epoch improves if its validation MSE < best (1 - this)",
     .flag = "--min-relative-improvement"},
}};

}  // namespace accelid
