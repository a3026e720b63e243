// accelid/estimate/lsq/sliding_lsq_options_table.hpp: the descriptor rows of SlidingLsqOptions
// (option_table.hpp). form and gaps are word rows; the window's upper bound is a check by hand.
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/estimate/option_table.hpp"

namespace accelid {

inline constexpr std::array<OptionRow<SlidingLsqOptions>, 9> kSlidingLsqOptionRows{{
    {.name = "form",
     .doc = "direct | recursive",
     .flag = "--form",
     .word =
         [](const SlidingLsqOptions& o) {
           return std::string(o.form == LsqForm::kDirect ? "direct" : "recursive");
         },
     .set_word =
         [](SlidingLsqOptions& o, std::string_view w) {
           if (w != "direct" && w != "recursive")
             throw std::invalid_argument("form = '" + std::string(w) + "': use direct or recursive");
           o.form = w == "direct" ? LsqForm::kDirect : LsqForm::kRecursive;
         },
     .words = "direct | recursive"},
    {.name = "gaps",
     .doc = "Windows with gaps: recompute (from the samples present) | flag",
     .flag = "--gaps",
     .word =
         [](const SlidingLsqOptions& o) {
           return std::string(o.gaps == LsqGapPolicy::kRecompute ? "recompute" : "flag");
         },
     .set_word =
         [](SlidingLsqOptions& o, std::string_view w) {
           if (w != "recompute" && w != "flag")
             throw std::invalid_argument("gaps = '" + std::string(w) + "': use recompute or flag");
           o.gaps = w == "recompute" ? LsqGapPolicy::kRecompute : LsqGapPolicy::kFlag;
         },
     .words = "recompute | flag"},
    {.name = "window",
     .integer = &SlidingLsqOptions::window,
     .range = range::at_least(3.0),
     .requirement = "must be >= 3 samples (3 unknowns)",
     .doc = "Window K, samples (not given: 2 periods)",
     .flag = "--window"},
    {.name = "reanchor_period",
     .integer = &SlidingLsqOptions::reanchor_period,
     .range = range::at_least(0.0),
     .requirement = "must be >= 0 (0 = automatic)",
     .doc = "Recursive form: exact recompute of the sums every N samples; 0 = automatic",
     .flag = "--reanchor-period"},
    {.name = "sigma",
     .real = &SlidingLsqOptions::sigma,
     .range = range::nan_or_above(0.0),
     .requirement = "must be > 0 (or NaN: no alpha_p_std)",
     .doc = "Sensor noise std, signal units (library: NaN = no alpha_p_std; CLI not given: 1 arcsec)",
     .flag = "--sigma",
     .unit_power = 1},
    {.name = "rank_tolerance",
     .real = &SlidingLsqOptions::rank_tolerance,
     .range = range::interval(0.0, true, 1.0, true),
     .requirement = "must be in (0, 1)",
     .doc = "Relative rank threshold of the window's design matrix",
     .flag = "--rank-tolerance"},
    alarm_rate_row<SlidingLsqOptions>(),
    consistency_window_row<SlidingLsqOptions>(),
    noise_model_row<SlidingLsqOptions>(),
}};

}  // namespace accelid
