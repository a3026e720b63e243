// accelid/estimate/kalman/kalman_options_table.hpp: the descriptor rows of KalmanFilterOptions
// (option_table.hpp). model and phi are word rows (parse_state_model, parse_phi_choice).
#pragma once

#include <array>
#include <string>

#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/option_table.hpp"

namespace accelid {

/// The word of a Phi choice, as parse_phi_choice reads it: "closed" or "series:N".
inline std::string phi_choice_text(const PhiChoice& phi) {
  return phi.method == PhiMethod::kClosedForm ? "closed" : "series:" + std::to_string(phi.series_terms);
}

inline constexpr std::array<OptionRow<KalmanFilterOptions>, 14> kKalmanOptionRows{{
    {.name = "model",
     .doc = "State model: ode (approach 2) | precession (approach 1, damping in tilt: equation (1)) | "
            "precession-azimuth (approach 1 as printed: anti-damped near the unstable equilibrium)",
     .flag = "--model",
     .word = [](const KalmanFilterOptions& o) { return std::string(to_string(o.model)); },
     .set_word = [](KalmanFilterOptions& o, std::string_view w) { o.model = parse_state_model(w, "model"); },
     .words = "ode | precession | precession-azimuth",
     .closed_words = true},
    {.name = "phi",
     .doc = "Transition matrix: closed | series:N",
     .flag = "--phi",
     .word = [](const KalmanFilterOptions& o) { return phi_choice_text(o.phi); },
     .set_word = [](KalmanFilterOptions& o, std::string_view w) { o.phi = parse_phi_choice(w, "phi"); },
     .words = "closed | series:N",
     .check = [](const KalmanFilterOptions& o) { o.phi.validate(); }},
    {.name = "sigma",
     .real = &KalmanFilterOptions::sigma,
     .range = range::nan_or_above(0.0),
     .requirement = "must be > 0 (measurement std, signal units), or NaN for 1 arcsec",
     .doc = "Sensor noise std, signal units (not given: 1 arcsec)",
     .flag = "--sigma",
     .unit_power = 1},
    {.name = "q_r",
     .real = &KalmanFilterOptions::q_r,
     .range = range::at_least(0.0),
     .requirement = "must be >= 0 (random-walk variance of R per step, signal units^2)",
     .doc = "Random-walk variance of alpha_P per step, signal units^2",
     .flag = "--q-r",
     .unit_power = 2},
    {.name = "q_osc",
     .real = &KalmanFilterOptions::q_osc,
     .range = range::at_least(0.0),
     .requirement = "must be >= 0 (random-walk variance of a'/w0 per step, signal units^2)",
     .doc = "Random-walk variance of the oscillation per step, signal units^2",
     .flag = "--q-osc",
     .unit_power = 2},
    {.name = "gate_chi2",
     .real = &KalmanFilterOptions::gate_chi2,
     .range = range::at_least(0.0),
     .requirement = "must be 0 (gate off) or > 0 (NIS threshold)",
     .doc = "Innovation gate on NIS (chi-square, 1 dof); 0 = off",
     .flag = "--gate,--gate-chi2"},
    {.name = "r0",
     .real = &KalmanFilterOptions::r0,
     .range = range::finite(),
     .requirement = "must be finite (prior mean of R, signal units)",
     .doc = "Prior alpha_P, signal units",
     .flag = "--r0",
     .unit_power = 1},
    {.name = "a_max",
     .real = &KalmanFilterOptions::a_max,
     .range = range::nan_or_above(0.0),
     .requirement = "must be > 0 (largest release amplitude, signal units), or NaN for 0.5 deg",
     .doc = "Largest expected amplitude, signal units (not given: 0.5 deg)",
     .flag = "--a-max",
     .unit_power = 1},
    {.name = "sigma_r0",
     .real = &KalmanFilterOptions::sigma_r0,
     .range = range::nan_or_above(0.0),
     .requirement = "must be > 0 (prior std of R, signal units), or NaN for a_max",
     .doc = "Prior std of alpha_P, signal units (not given: a_max)",
     .flag = "--sigma-r0",
     .unit_power = 1},
    {.name = "diffuse",
     .boolean = &KalmanFilterOptions::diffuse,
     .doc = "Diffuse prior (the filter equals batch least squares)",
     .flag = "--diffuse"},
    {.name = "gate_recovery",
     .integer = &KalmanFilterOptions::gate_recovery,
     .range = range::at_least(1.0),
     .requirement = "must be >= 1 (consecutive gate rejections that re-initialise the filter)",
     .doc = "Consecutive gate rejections after which the filter restarts from the current sample",
     .flag = "--gate-recovery"},
    alarm_rate_row<KalmanFilterOptions>(),
    consistency_window_row<KalmanFilterOptions>(),
    noise_model_row<KalmanFilterOptions>(),
}};

}  // namespace accelid
