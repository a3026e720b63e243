// accelid/evaluate/response.hpp: an estimator's response from a change of alpha_P to its alpha_P output,
// measured by simulation (`accelid response`).
//
// For each run r (seed + r) the scenario is simulated twice with the same seed: as given with a step of
// alpha_P of size `step` at step_time (step_width 1 ms: within one sample), and without it; the same noise
// and oscillation enter both. The step response is the mean over the runs of the difference of the two
// estimates divided by the step,
//     s(t_k) = mean_r [alpha_P_step,r(t_k) - alpha_P_base,r(t_k)] / step,   t_k >= step_time,
// which for a linear estimator (kalman, lsq, adaline) is its exact response, noise-free, and for the adaptive
// estimator its response to a step of that size in that noise (nonlinear: the model-error walk reacts to the
// step's own innovations, docs/tracking.md), without the estimator's own error. `paired = false` measures
// instead s(t_k) = mean_r [alpha_P_step,r(t_k) - alpha_P_true,base(t_k)] / step (one record per run, the
// estimator's error included: the way docs/tracking.md's table was measured).
// The record is simulated for `after` seconds after step_time (duration = step_time + after).
//   step delay   t(s = 0.5) - step_time (first crossing)
//   rise         t(s = 0.9) - t(s = 0.1)
// The frequency response is that of the impulse response h_0 = s_0, h_k = s_k - s_(k-1) (so it assumes a
// time-invariant estimator; exact for the linear ones once they have converged):
//     H(f) = sum_k h_k exp(-i 2 pi f (t_k - step_time)),   magnitude |H|, phase arg H (unwrapped over the
//     grid), group delay -d(phase)/d(2 pi f) (centred differences on the grid)
// on a logarithmic grid from 1 / (the span after the step) to the Nyquist frequency. -3 dB and -6 dB: the
// first frequency of the grid where |H| falls below 1/sqrt(2) and 1/2 (linear between grid points).
// Requires the response to have settled within the record: use a duration of a few memories after the step.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "accelid/estimate/estimator.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid {

struct ResponseOptions {
  double step = 0.5;  ///< size of the alpha_P step, signal units; != 0
  int runs = 16;  ///< seeded pairs of records; >= 1
  std::uint64_t seed = 1;  ///< run r uses seed + r
  int frequencies = 200;  ///< points of the frequency grid; >= 2
  double after = 1200.0;  ///< s simulated after the step (sets the scenario's duration); > 0
  bool paired = true;  ///< the difference of two records (see above), or against the truth
  void validate() const;  ///< throws std::invalid_argument naming the field
};

struct FrequencyPoint {
  double frequency = 0.0;  ///< Hz
  double magnitude = 0.0;  ///< |H|
  double phase = 0.0;  ///< rad, unwrapped
  double group_delay = 0.0;  ///< s
};

struct EstimatorResponse {
  std::vector<double> t;  ///< s after the step centre
  std::vector<double> step_response;  ///< s(t)
  double t10 = 0.0, t50 = 0.0, t90 = 0.0;  ///< first crossings, s after the step (NaN if never)
  double step_delay = 0.0;  ///< t50
  double rise = 0.0;  ///< t90 - t10
  double final_value = 0.0;  ///< s at the last sample (1 once settled)
  double centroid = 0.0;  ///< response_centroid(): the mean delay, s after the step
  std::vector<FrequencyPoint> frequency;
  double f_3db = 0.0, f_6db = 0.0;  ///< Hz (NaN if |H| stays above the level)
};

/// Measures the response of the estimators `make` builds (a fresh one per record) on `scenario`; its
/// alpha_p_step, step_width and step_count are replaced (one step). Throws std::invalid_argument on bad
/// options or a scenario whose step_time leaves no samples after the step.
/// The centroid of a measured response's impulse response h_k (above), s after the step: sum h_k t_k,
/// the mean delay (the group delay at 0 Hz), with the DC gain taken as 1 (the remainder 1 - s at the
/// record's end counted at its last sample); equal to the integral of 1 - s over the record.
double response_centroid(const EstimatorResponse& response);
/// The std of that impulse response about its centroid, s.
double response_spread(const EstimatorResponse& response);

EstimatorResponse measure_response(const Scenario& scenario,
                                   const std::function<std::unique_ptr<Estimator>()>& make,
                                   const ResponseOptions& options = {});

}  // namespace accelid
