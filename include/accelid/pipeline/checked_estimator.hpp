// accelid/pipeline/checked_estimator.hpp: an estimator built for the pipeline, with the run checks told what
// each method needs checked (run_checks.hpp's configure: the parameters, the sigma to compare with the data's
// noise, and the method's memory or window against the record's length).
//
// Per method: kalman, the filter's memory for alpha_P, about sqrt(sigma^2 / q_r) samples with q_r > 0
// (kalman_filter.hpp); lsq, the window, whose rank and length against a period are checked here (a rank below 3
// is std::invalid_argument naming --window, a window shorter than a period the warning "short-window");
// adaptive, the start-up window (none with the smoother), its noise_std when given; window-fit, the window;
// adaline, its delay line.
#pragma once

#include <memory>
#include <string>

#include "accelid/estimate/registry.hpp"
#include "accelid/pipeline/run_checks.hpp"

namespace accelid {

/// The memory of KalmanFilter's alpha_P (samples) with a random walk q_r > 0; 0 without one.
long long kalman_alpha_p_memory(double sigma, double q_r) noexcept;

/// The LSQ window checks above (the coefficients are those SlidingLsq uses).
void check_lsq_window(const OscillatorParameters& p, int window, double rank_tolerance, RunChecks& checks);

/// The run checks' settings for `method` with the outputs in `units` (the amplitude-bias warning applies to
/// the linear models; the summary gives w0 and xi for the methods that identify them).
RunCheckSettings run_check_settings(Method method, std::string units);

/// The start-up window of --startup-s `seconds` in periods of the first guess `p`; std::invalid_argument
/// (naming --startup-s) unless > 0 and at least half a period.
double startup_periods_from_seconds(double seconds, const OscillatorParameters& p);

/// make_estimator(method, params, settings) with `checks` configured as above. `smooth`: the adaptive
/// estimator runs as the whole-record smoother (no start-up window to check).
std::unique_ptr<Estimator> make_checked_estimator(Method method, const OscillatorParameters& params,
                                                  const EstimatorSettings& settings, RunChecks& checks,
                                                  bool smooth = false);

}  // namespace accelid
