// accelid/estimate/window_fit/window_fit_options_table.hpp: the descriptor rows of WindowFitOptions
// (option_table.hpp). The nested search (AdaptiveFitOptions) is kWindowFitSearchNested, with the rows of
// adaptive_options_table.hpp.
#pragma once

#include <array>

#include "accelid/estimate/adaptive/adaptive_options_table.hpp"
#include "accelid/estimate/option_table.hpp"
#include "accelid/estimate/window_fit/window_fit.hpp"

namespace accelid {

inline constexpr std::array<OptionRow<WindowFitOptions>, 11> kWindowFitOptionRows{{
    {.name = "window",
     .integer = &WindowFitOptions::window,
     .range = {.min = 16.0, .min_open = false, .zero_ok = true},
     .requirement = "must be 0 (periods) or >= 16",
     .doc = "Window K, samples; 0 = window_periods (CLI not given: 2 periods)",
     .flag = "--window"},
    {.name = "window_periods",
     .real = &WindowFitOptions::window_periods,
     .range = range::above(0.0),
     .requirement = "must be > 0 periods",
     .doc = "Window, damped periods of the first guess",
     .flag = "--window-periods"},
    {.name = "iterations",
     .integer = &WindowFitOptions::iterations,
     .range = range::interval(1.0, false, 10.0, false),
     .requirement = "must be in [1, 10]",
     .doc = "Gauss-Newton (IRLS) steps per sample on the window",
     .flag = "--iterations"},
    {.name = "acquisition_iterations",
     .integer = &WindowFitOptions::acquisition_iterations,
     .range = range::interval(1.0, false, 500.0, false),
     .requirement = "must be in [1, 500]",
     .doc = "Gauss-Newton steps of the fit when the window first fills",
     .flag = "--acquisition-iterations"},
    {.name = "huber_k",
     .real = &WindowFitOptions::huber_k,
     .range = range::above_or_inf(0.0),
     .requirement = "must be > 0 (inf: least squares)",
     .doc = "Huber threshold, robust stds (inf: least squares)",
     .flag = "--huber-k"},
    {.name = "outlier_gate",
     .real = &WindowFitOptions::outlier_gate,
     .range = range::above_or_inf(1.0),
     .requirement = "must be > 1 (inf: no gate)",
     .doc = "Newest sample beyond this many robust stds of its prediction: outlier",
     .flag = "--outlier-gate"},
    {.name = "hac_lag_periods",
     .real = &WindowFitOptions::hac_lag_periods,
     .range = range::at_least(0.0),
     .requirement = "must be >= 0 periods (0: white residuals)",
     .doc = "Newey-West bandwidth of the std, damped periods (0: white residuals)",
     .flag = "--hac-lag-periods"},
    {.name = "sweep_budget",
     .integer = &WindowFitOptions::sweep_budget,
     .range = {.min = 4.0, .min_open = false, .zero_ok = true},
     .requirement = "must be 0 (unlimited) or >= 4 window sweeps",
     .doc = "Deferred acquisition work per step, window sweeps, at least 2 iterations + 2 (0: unlimited; 4 "
            "bounds the worst step)",
     .flag = "--sweep-budget"},
    alarm_rate_row<WindowFitOptions>(),
    consistency_window_row<WindowFitOptions>(),
    noise_model_row<WindowFitOptions>(),
}};

/// WindowFitOptions::search.
inline constexpr NestedOptions<WindowFitOptions, AdaptiveFitOptions> kWindowFitSearchNested{
    .name = "search",
    .member = &WindowFitOptions::search,
    .rows = kAdaptiveFitOptionRows,
    .not_flags = "max_iterations,tolerance,outlier_gate",
    .why_not_flags =
        "the window fit runs only the start-up fit's frequency search; its own iterations and "
        "outlier_gate do the rest"};

}  // namespace accelid
