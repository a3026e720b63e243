// accelid/estimate/lsq/sliding_lsq_options_table.hpp: the descriptor rows of SlidingLsqOptions
// (option_table.hpp). form and gaps are parsed by hand; the window's upper bound is a check by hand.
#pragma once

#include <array>

#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/estimate/option_table.hpp"

namespace accelid {

inline constexpr std::array<OptionRow<SlidingLsqOptions>, 6> kSlidingLsqOptionRows{{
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
    {.name = "alarm_rate",
     .real = &SlidingLsqOptions::alarm_rate,
     .range = range::interval(0.0, false, 0.5, true),
     .requirement = kAlarmRateRequirement,
     .doc = kAlarmRateDoc,
     .flag = "--alarm-rate"},
    {.name = "consistency_window",
     .integer = &SlidingLsqOptions::consistency_window,
     .range = range::at_least(0.0),
     .requirement = kConsistencyWindowRequirement,
     .doc = kConsistencyWindowDoc,
     .flag = "--consistency-window"},
}};

}  // namespace accelid
