// accelid/evaluate/monte_carlo.hpp: N seeded runs of a scenario through every method, on a thread pool.
//
// Run r (r = 0..N-1) simulates the scenario with seed base_seed + r (simulate/simulator.hpp) and streams the
// measured angle through a fresh estimator of each method (evaluate/methods.hpp). Errors are
// estimate - truth with the simulator's truth columns: alpha_p_true (the equilibrium reading an estimator can
// see), alpha_c_true, alpha_s_true and omega0_true.
//
// Determinism. Runs are independent (their own seed, their own estimators), and the per-run results
// (RunResult, campaign.hpp) are reduced strictly in run order, so every number except the measured cost per
// sample is bit-identical for any thread count, any number of processes and any split of the campaign into
// interrupted and resumed invocations (tests/evaluate_monte_carlo_test.cpp, tests/evaluate_campaign_test.cpp).
// Where runs are computed (threads, MPI ranks) and which are already stored (a checkpoint) is the
// CampaignContext's business.
//
// Evaluation span. [span_begin, span_end], by default from the end of the first CRLB reference window
// (2 periods: t = (K - 1) dt) to the last sample. Before that no estimator has seen the samples the bound
// assumes, and a recursive filter's start-up transient (seconds of errors of the order of the amplitude)
// would swamp its steady-state error; the start-up is measured by the settling time instead. Within the span
// only samples with an estimate count, so a longer warm-up (e.g. a longer LSQ window) is excluded as well.
//
// Metrics per method (metrics.hpp), pooled over all runs and the samples of the span that have an estimate:
//   * bias, RMSE, max |e| of alpha_P, of alpha_P in the second half of the span, of alpha_C and alpha_S
//     (where the method produces them) and of w0 (adaptive methods);
//   * RMSE(alpha_P) / CRLB for the known-parameter and the w0/xi-unknown bound (crlb.hpp). The bounds are for
//     one 2-period window; a growing-memory filter (the Kalman filter with Q = 0) averages more samples and
//     can go below 1;
//   * settling time after the start and after the alpha_P step (scenario.alpha_p_step != 0): the settling time
//     of the ensemble RMSE curve rmse(t_i) = sqrt(mean_r e_r(t_i)^2) (metrics.hpp). The ensemble curve, unlike
//     a single run's |e|, is not dominated by one noise excursion. The start interval ends 3 step widths
//     before step_time when there is a step (so the step does not count as "not settled yet");
//   * mean NIS over the span (filters; 1 for a consistent filter: NIS ~ chi^2(1));
//   * honesty of the `ok` rows: z = (alpha_p - truth) / alpha_p_std over the span's kOk rows, the share of
//     them with |z| > 3 (0.27 % for an honest Gaussian std) and var(z) = mean z^2 (1 for an honest std; about
//     the truth, so a bias counts). Its Monte Carlo bound: the rows of one run are strongly correlated, so the
//     spread comes from the runs, var(z) +- 2 sd_r / sqrt(R) with sd_r the spread of the per-run mean z^2;
//   * cost per sample: wall-clock ns of the estimator's step loop (std::chrono::steady_clock) divided by the
//     samples. A measurement, not a property: it varies with the machine and the load.
//
// The library never prints: progress goes to a callback, which the workers call one at a time.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "accelid/evaluate/campaign.hpp"
#include "accelid/evaluate/crlb.hpp"
#include "accelid/evaluate/methods.hpp"
#include "accelid/evaluate/metrics.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid {

struct MonteCarloOptions {
  int runs = 20;  ///< N seeded runs; >= 1
  std::uint64_t base_seed = 1;  ///< run r uses seed base_seed + r
  int threads = 0;  ///< worker threads; 0 = std::thread::hardware_concurrency(); >= 0
  double span_begin = kNaN;  ///< evaluation span start, s; NaN = end of the first CRLB window
  double span_end = kNaN;  ///< evaluation span end, s (inclusive); NaN = the last sample
  double settling_threshold = kNaN;  ///< settling threshold, signal units; > 0, NaN = multiple x CRLB
  double settling_crlb_multiple = 3.0;  ///< the threshold in known-parameter CRLBs when not given; > 0
  double crlb_window_periods = 2.0;  ///< reference window of the bounds, true periods; > 0
  bool keep_curves = true;  ///< keep run 0's estimates and the ensemble curves in the result

  /// Throws std::invalid_argument naming the field and its valid range.
  void validate() const;
};

/// Everything measured for one method.
struct MethodMetrics {
  Method method = Method::kLsq;
  ErrorStats alpha_p;  ///< alpha_P over the span
  ErrorStats alpha_p_second_half;  ///< alpha_P over the second half of the span
  ErrorStats alpha_c;  ///< alpha_C over the span (count 0: not produced)
  ErrorStats alpha_s;  ///< alpha_S over the span
  ErrorStats omega0;  ///< identified w0 - true w0(t), rad/s (count 0: not identified)
  double crlb_ratio_known = kNaN;  ///< alpha_P RMSE / CRLB (w0, xi known)
  double crlb_ratio_unknown = kNaN;  ///< alpha_P RMSE / CRLB (w0, xi estimated too)
  double settling_start = kNaN;  ///< s after the first sample; NaN: never settles
  double settling_step = kNaN;  ///< s after step_time; NaN: no step, or never settles
  /// Per step of alpha_P (scenario.step_count of them; none without a step): the RMSE of alpha_P pooled over
  /// the runs in the second half of the interval that follows the step (t_j + step_interval / 2 up to the
  /// next step or the end), i.e. once the step has settled; NaN where that interval holds no estimate.
  std::vector<double> settled_after_steps;
  double mean_nis = kNaN;  ///< mean NIS over the span (NaN: the method reports none)
  std::int64_t nis_count = 0;
  double cost_ns_per_sample = kNaN;  ///< measured wall-clock cost of step(), ns (not deterministic)
  double ok_share = kNaN;  ///< share of the span's rows with an estimate that are kOk
  double ok_beyond3 = kNaN;  ///< share of the kOk rows with |alpha_p - truth| > 3 alpha_p_std
  double z_var = kNaN;  ///< mean z^2 over the kOk rows (1: an honest std)
  double z_var_bound = kNaN;  ///< its Monte Carlo half-width, 2 sd_r / sqrt(R) over the runs' mean z^2
  // Curves (keep_curves only), one entry per sample of the record:
  std::vector<double> run0_alpha_p;  ///< run 0's alpha_P estimate
  std::vector<double> ensemble_rmse;  ///< RMS over runs of the alpha_P error (NaN where a run has none)
  std::vector<double> ensemble_bias;  ///< mean over runs of the alpha_P error
};

struct MonteCarloResult {
  Scenario scenario;
  MonteCarloOptions options;
  MethodOptions method_options;
  CramerRaoBounds crlb;
  int window = 0;  ///< K of the LSQ / ADALINE window, samples
  double sigma = kNaN;  ///< noise std given to the estimators, signal units
  double span_begin = kNaN;  ///< the span actually used, s
  double span_end = kNaN;
  double settling_threshold = kNaN;  ///< signal units
  std::optional<AdalineTrainingSummary> adaline;
  std::vector<MethodMetrics> methods;  ///< in the factory's order
  // Run 0's record (keep_curves only): sample times, measured angle, truth.
  std::vector<double> t;
  std::vector<double> run0_alpha;
  std::vector<double> run0_alpha_p_true;
  double wall_seconds = kNaN;  ///< elapsed time of the whole run (measured)

  /// The metrics of `method`, or nullptr.
  const MethodMetrics* find(Method method) const noexcept;
};

/// Progress: runs reduced so far and the total; called after each run, never concurrently.
using MonteCarloProgress = std::function<void(int done, int total)>;

/// Runs the Monte Carlo (see the header comment). Throws std::invalid_argument for bad options, or when the
/// ADALINE training seeds overlap the evaluation seeds; an exception in a worker is rethrown here.
/// With a context: runs already in context.store are not computed again, each new one is appended to it, and
/// the runs go through context.executor. On a process that is not the executor's root the result holds the
/// settings only (no metrics): the root has them. Progress counts stored runs as done.
MonteCarloResult run_monte_carlo(const MethodFactory& factory, const MonteCarloOptions& options,
                                 const MonteCarloProgress& progress = {},
                                 const CampaignContext& context = {});

/// The number of worker threads `options.threads` means for `runs` runs (0: hardware concurrency; never
/// more threads than runs, at least 1).
int resolve_thread_count(int threads, int runs) noexcept;

}  // namespace accelid
