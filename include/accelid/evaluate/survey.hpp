// accelid/evaluate/survey.hpp: a simulated survey line and the anomaly error of an estimator along it.
//
// The line (SurveyLine, all defaults documented in docs/gravity.md "Simulated survey"): a ship starts at
// (lat0, lon0) on the ellipsoid, heading `heading` degrees from north at `speed` m/s; at `speed_change_time`
// its speed changes smoothly by `speed_change` and at `heading_change_time` its heading by `heading_change`
// (tanh of width `change_width`). lat' = v_N / (M + h), lon' = v_E / ((N + h) cos lat), integrated by the
// midpoint rule on the record's grid. The height is the swell, h(t) = sum_k A_k sin(2 pi t / T_k + p_k), so
// h'' = -sum_k A_k (2 pi / T_k)^2 sin(...). The anomaly is a sum of Gaussian bumps of the distance s along
// the line, dg(s) = sum_j a_j exp(-(s - c_j L)^2 / (2 w_j^2)), L the line's length.
// The element's specific force along its up-pointing axis (docs/gravity.md, reduction.hpp):
//     f = gamma(lat, h) + dg + h'' - E(lat, h, v_N, v_E)
// and the record is the scenario's element driven through its acceleration model by f (in accel_units).
//
// The evaluation (evaluate_survey): each run's record goes through the estimator; its alpha_P through the
// scenario's acceleration model gives `accel`, which reduce_gravity() turns into the filtered anomaly with the
// simulated navigation, each row reduced at the time its alpha_P refers to, t - D (D: the estimator's delay,
// GravityOptions::estimator_delay): for an estimator with a t_ref output (the LSQ, the window fit) the median
// of t - t_ref over its ok rows, else the centroid of the impulse response measure_response() finds for it
// on the scenario (4 paired runs, a step of sigma / 10 at the record's middle; response_centroid(): the mean delay, as t_ref is the LSQ window's centroid,
// where the 50 % step delay of a skewed response would leave a first-order error on the anomaly's slopes).
// The reference is reduce_gravity() of the true f with the same filter, delay 0. Both are
// compared with the true anomaly at each row's navigation time, over the rows ok in both.
// The filter: `filter`, or (resolution > 0) the Blackman filter of that half-wavelength resolution at the
// line's median speed (filter_for_resolution). survey_window_periods(), survey_kalman_q_r() and
// survey_adaptive_memory_s() are the estimator settings the CLI chooses for a filter length
// (apply_survey_choices): the LSQ window about L / 8, a boxcar of second moment W^2 / 12, short beside the
// filter, so that its smoothing adds little (5 %) to the filter's; kalman's and adaptive's alpha_P responses
// as spread as that boxcar.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "accelid/evaluate/methods.hpp"
#include "accelid/evaluate/response.hpp"
#include "accelid/gravity/reduction.hpp"
#include "accelid/simulate/simulator.hpp"

namespace accelid {

struct SurveyLine {
  double lat0 = 45.0, lon0 = 10.0;  ///< start, degrees
  double speed = 5.0;  ///< m/s; > 0
  double speed_change = 1.0;  ///< m/s (speed + speed_change > 0)
  double speed_change_time = 1200.0;  ///< s
  double heading = 90.0;  ///< degrees from north
  double heading_change = -30.0;  ///< degrees
  double heading_change_time = 2400.0;  ///< s
  double change_width = 60.0;  ///< s; > 0
  struct Swell {
    double amplitude, period, phase;  ///< m, s (> 0), rad
  };
  std::vector<Swell> swell{{2e-5, 8.0, 0.3}, {2e-5, 12.0, 1.9}};
  struct Bump {
    double amplitude, centre, width;  ///< mGal, fraction of the line's length, km (> 0)
  };
  std::vector<Bump> bumps{{30.0, 0.25, 2.0}, {-20.0, 0.5, 1.5}, {15.0, 0.78, 3.0}};
  void validate() const;  ///< throws std::invalid_argument naming the field
};

struct SurveySimulation {
  SimulatedRecord record;  ///< the element's record (accel_true = f in accel_units)
  NavTrack nav;  ///< t, lat, lon, h on the record's times (no velocities: as a GNSS file)
  std::vector<double> anomaly_true;  ///< dg, mGal
  std::vector<double> vert_accel_true;  ///< h'', m/s2
  std::vector<double> eotvos_true;  ///< E, m/s2
  std::vector<double> specific_force;  ///< f, m/s2
};

/// Simulates the line for `scenario` (which must have an accel_model; its time jitter and drift must be 0).
SurveySimulation simulate_survey(const Scenario& scenario, std::uint64_t seed, const SurveyLine& line = {});

struct SurveyEvaluationOptions {
  int runs = 20;  ///< >= 1
  std::uint64_t base_seed = 1;  ///< run r uses base_seed + r
  SurveyFilter filter{};  ///< blackman:240, as `accelid gravity`
  double nav_lag_max = 60.0;  ///< s, the range of the lag search
  /// The estimate's navigation lag, s; NaN: found by estimate_nav_lag (as `accelid gravity --nav-lag auto`).
  double nav_lag = 0.0;
  /// The estimator's delay D, s (the row at t is reduced at t - D); NaN: found per method (above).
  double estimator_delay = std::numeric_limits<double>::quiet_NaN();
  /// Half-wavelength resolution, m; > 0: the filter is filter_for_resolution(resolution, median speed).
  double resolution = 0.0;
  void validate() const;
};

struct SurveyMethodResult {
  Method method{};
  double rmse = 0.0;  ///< mGal, the estimator's filtered anomaly against the truth (all runs' rows pooled)
  double reference_rmse = 0.0;  ///< mGal, the same filter on the true specific force
  double ratio = 0.0;  ///< rmse / reference_rmse
  double ratio_std = 0.0;  ///< the std of the per-run ratio over the runs
  double mean_lag = 0.0;  ///< s, the navigation lag used (found by estimate_nav_lag: mean over the runs)
  double estimator_delay = 0.0;  ///< s, D (mean over the runs)
  std::size_t rows = 0;  ///< rows compared, all runs
  std::vector<double> run_ratio;  ///< per run
};

struct SurveyEvaluation {
  Scenario scenario;
  SurveyLine line;
  SurveyEvaluationOptions options;
  double half_wavelength = 0.0;  ///< m, the filter's resolution at the median speed (reduce_gravity)
  double median_speed = 0.0;  ///< m/s
  std::vector<SurveyMethodResult> methods;
};

/// The median speed of the simulated line, m/s (its navigation only).
double survey_line_median_speed(const Scenario& scenario, const SurveyLine& line = {});

/// The LSQ/ADALINE window, in damped periods of `period` (s), for a survey filter of `filter_length` s: the
/// largest whole number of periods <= filter_length / 8, at least 1. A window W is a boxcar of second moment
/// W^2 / 12 in series with the filter; at W = L / 8 it adds 5 % to a Blackman filter's (0.0254 L^2), which
/// is what the filter's own error on a smooth anomaly scales with.
double survey_window_periods(double filter_length, double period);

/// The Kalman filter's random walk q_r of alpha_P per step (signal units^2) whose alpha_P response has the
/// spread of a boxcar of `boxcar` s, for noise std `sigma` (signal units) and step `dt` (s):
/// q_r = 12 sigma^2 / W^2, W = boxcar / dt samples. For q_r << sigma^2 the filter's alpha_P is the steady
/// scalar random walk plus white noise: the exponential smoother of gain K, K^2 / (1 - K) = q_r / sigma^2,
/// whose impulse response K (1 - K)^k has the second moment (1 - K) / K^2 = sigma^2 / q_r samples^2, the
/// boxcar's W^2 / 12; its centroid is (1 - K) / K samples, its 50 % step delay kalman_step_delay().
double survey_kalman_q_r(double boxcar, double sigma, double dt);

/// The 50 % step delay (s) of that scalar smoother for q_r (signal units^2 per step), sigma and dt:
/// ln 2 / -ln(1 - K) samples after the step's sample, K^2 / (1 - K) = q_r / sigma^2.
double kalman_step_delay(double q_r, double sigma, double dt);

/// The adaptive estimator's spread (the std of its impulse response) per second of its finite memory, as
/// `accelid response --method adaptive --memory-s S` measures it on the default element for S of 15-35 s (the
/// scalar random walk q_R = 4 sigma^2 / N^2 alone would give 0.5: its identification of w0, xi and the
/// model-error walks broaden it; GravitySurvey.AdaptiveMemoryFromTheResolutionHasTheBoxcarsSpread checks it).
inline constexpr double kAdaptiveSpreadPerMemory = 0.79;

/// The adaptive estimator's memory_s whose response has the spread of a boxcar of `boxcar` s:
/// boxcar / sqrt(12) / kAdaptiveSpreadPerMemory.
double survey_adaptive_memory_s(double boxcar);

/// Sets the settings above in `options` for a survey filter of `filter_length` s on `scenario`'s element
/// (its assumed period, dt and sigma as MethodFactory gives them): window_periods, and kalman_q_r and
/// adaptive.memory_periods for the spread of that window's boxcar (adaptive.memory_s, when > 0, still takes
/// precedence).
void apply_survey_choices(MethodOptions& options, const Scenario& scenario, double filter_length);

/// The evaluation above for each method of `factory` (its scenario is the line's element).
SurveyEvaluation evaluate_survey(const MethodFactory& factory, const SurveyEvaluationOptions& options,
                                 const SurveyLine& line = {});

}  // namespace accelid
