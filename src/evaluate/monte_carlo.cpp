#include "accelid/evaluate/monte_carlo.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <exception>
#include <map>
#include <mutex>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "accelid/simulate/simulator.hpp"

namespace accelid {
namespace {

using Clock = std::chrono::steady_clock;

using MethodRun = MethodRunResult;

/// Sample index range [first, last) of the span, and where its second half starts.
struct SpanIndices {
  std::size_t first = 0, second_half = 0, last = 0;
};

SpanIndices span_indices(const std::vector<double>& t, double begin, double end) {
  // Sample times are i dt up to rounding: compare with a tolerance far below dt.
  const double tolerance = 1e-9 * std::max(1.0, std::abs(t.back()));
  const auto at_or_after = [&](double time) {
    return static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), time - tolerance) - t.begin());
  };
  SpanIndices s;
  s.first = at_or_after(begin);
  s.last = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), end + tolerance) - t.begin());
  s.second_half = std::max(s.first, at_or_after(0.5 * (begin + end)));
  s.second_half = std::min(s.second_half, s.last);
  return s;
}

/// The true alpha_P at time `time` (linear between samples, held beyond the record's ends). `near` is the
/// sample index to search back from: the time an estimate refers to is at or before its own sample.
double alpha_p_true_at(const SimulatedRecord& record, double time, std::size_t near) {
  const std::vector<double>& t = record.t;
  std::size_t i = std::min(near, t.size() - 1);
  while (i > 0 && t[i] > time) --i;
  if (i + 1 >= t.size() || t[i] >= time) return record.alpha_p_true[i];
  const double w = (time - t[i]) / (t[i + 1] - t[i]);
  return (1.0 - w) * record.alpha_p_true[i] + w * record.alpha_p_true[i + 1];
}

/// Where an estimator's `t_ref` extra output is (the time its alpha_P refers to), if it has one.
struct TimeReference {
  std::ptrdiff_t index = -1;
  std::vector<double> extra;
};

TimeReference time_reference(const Estimator& estimator) {
  const auto names = estimator.extra_output_names();
  TimeReference ref;
  const auto at = std::find(names.begin(), names.end(), "t_ref");
  if (at == names.end()) return ref;
  ref.index = at - names.begin();
  ref.extra.resize(names.size());
  return ref;
}

/// Adds the estimates of samples [first, first + out.size()) to the run's statistics. The normalised error of
/// an `ok` row compares alpha_P with the truth at the time it refers to (`t_ref` where the estimator has one:
/// its std is that of alpha_P(t_ref), docs/cli.md); the RMSE columns compare at the sample's own time, the
/// error a real-time user sees.
void add_estimates(MethodRun& run, const SimulatedRecord& record, const SpanIndices& span, std::size_t first,
                   std::span<const Estimate> out, bool keep_estimate, const Estimator& estimator,
                   TimeReference& ref) {
  for (std::size_t j = 0; j < out.size(); ++j) {
    const std::size_t i = first + j;
    const Estimate& e = out[j];
    run.alpha_p_error[i] = e.alpha_p - record.alpha_p_true[i];
    if (keep_estimate) run.alpha_p_estimate[i] = e.alpha_p;
    if (i < span.first || i >= span.last) continue;
    run.alpha_p.add(e.alpha_p, record.alpha_p_true[i]);
    if (i >= span.second_half) run.alpha_p_second_half.add(e.alpha_p, record.alpha_p_true[i]);
    run.alpha_c.add(e.alpha_c, record.alpha_c_true[i]);
    run.alpha_s.add(e.alpha_s, record.alpha_s_true[i]);
    run.omega0.add(e.omega0, record.omega0_true[i]);
    if (std::isfinite(e.nis)) {
      run.nis_sum += e.nis;
      ++run.nis_count;
    }
    if (!std::isfinite(e.alpha_p)) continue;
    ++run.span_rows;
    if (e.status == Status::kOk && e.alpha_p_std > 0.0 && std::isfinite(e.alpha_p_std)) {
      double truth = record.alpha_p_true[i];
      if (ref.index >= 0) {
        estimator.extra_outputs(record.t[i], e, ref.extra);
        const double t_ref = ref.extra[static_cast<std::size_t>(ref.index)];
        if (std::isfinite(t_ref)) truth = alpha_p_true_at(record, t_ref, i);
      }
      const double z = (e.alpha_p - truth) / e.alpha_p_std;
      run.z_ok.add_error(z);
      run.ok_beyond3 += std::abs(z) > 3.0 ? 1 : 0;
    }
  }
}

/// Steps the estimator through the record in chunks of a fixed buffer: only the steps are timed, and no
/// record-length array of Estimates is allocated. Why that matters: at 72 bytes per sample such an array is
/// above glibc's mmap threshold, so every run mapped, page-faulted and unmapped it, and page faults of two
/// threads serialise in the kernel: the runs did not scale across threads (bench/evaluate_bench.cpp).
MethodRun run_method(Estimator& estimator, const SimulatedRecord& record, const SpanIndices& span,
                     bool keep_estimate) {
  constexpr std::size_t kChunk = 256;
  const std::size_t n = record.size();
  MethodRun run;
  run.alpha_p_error.resize(n);
  if (keep_estimate) run.alpha_p_estimate.resize(n);
  std::array<Estimate, kChunk> out;
  TimeReference ref = time_reference(estimator);
  Clock::duration stepping{};
  for (std::size_t first = 0; first < n; first += kChunk) {
    const std::size_t count = std::min(kChunk, n - first);
    const auto start = Clock::now();
    for (std::size_t j = 0; j < count; ++j) out[j] = estimator.step(record.alpha[first + j]);
    stepping += Clock::now() - start;
    add_estimates(run, record, span, first, std::span<const Estimate>(out.data(), count), keep_estimate,
                  estimator, ref);
  }
  run.step_ns = std::chrono::duration<double, std::nano>(stepping).count();
  return run;
}

/// Accumulates the runs in run order.
class Reducer {
 public:
  Reducer(std::size_t methods, std::size_t samples) : totals_(methods), ensemble_(methods), z_runs_(methods) {
    for (auto& curve : ensemble_) curve.assign(samples, ErrorStats{});
  }

  void add(const RunResult& run) {
    for (std::size_t m = 0; m < totals_.size(); ++m) {
      const MethodRun& r = run.methods[m];
      MethodRun& total = totals_[m];
      total.alpha_p.merge(r.alpha_p);
      total.alpha_p_second_half.merge(r.alpha_p_second_half);
      total.alpha_c.merge(r.alpha_c);
      total.alpha_s.merge(r.alpha_s);
      total.omega0.merge(r.omega0);
      total.nis_sum += r.nis_sum;
      total.nis_count += r.nis_count;
      total.step_ns += r.step_ns;
      total.z_ok.merge(r.z_ok);
      total.ok_beyond3 += r.ok_beyond3;
      total.span_rows += r.span_rows;
      if (r.z_ok.count > 0) {
        // Per-run mean z^2, for the Monte Carlo bound of var(z).
        const double v = r.z_ok.sum_squares / static_cast<double>(r.z_ok.count);
        z_runs_[m].add_error(v);
      }
      std::vector<ErrorStats>& curve = ensemble_[m];
      for (std::size_t i = 0; i < curve.size(); ++i) curve[i].add_error(r.alpha_p_error[i]);
    }
    ++runs_;
  }

  const MethodRun& total(std::size_t m) const { return totals_[m]; }
  const std::vector<ErrorStats>& ensemble(std::size_t m) const { return ensemble_[m]; }
  /// The runs' mean z^2 of method m (one value per run with ok rows).
  const ErrorStats& z_runs(std::size_t m) const { return z_runs_[m]; }
  int runs() const { return runs_; }

 private:
  std::vector<MethodRun> totals_;
  std::vector<std::vector<ErrorStats>> ensemble_;  // per method, per sample: over runs
  std::vector<ErrorStats> z_runs_;  // per method: the runs' mean z^2
  int runs_ = 0;
};

void check_seed_ranges(const MethodFactory& factory, const MonteCarloOptions& o) {
  const auto& training = factory.adaline_training();
  if (!training) return;
  const std::uint64_t a0 = o.base_seed, a1 = o.base_seed + static_cast<std::uint64_t>(o.runs);
  const std::uint64_t b0 = training->first_seed, b1 = training->first_seed + training->records;
  if (a0 < b1 && b0 < a1) {
    throw std::invalid_argument("seed: the evaluation seeds [" + std::to_string(a0) + ", " +
                                std::to_string(a1) + ") overlap the ADALINE training seeds [" +
                                std::to_string(b0) + ", " + std::to_string(b1) +
                                "); choose another seed or adaline_seed");
  }
}

double ratio(double value, double bound) {
  return std::isfinite(bound) && bound > 0.0 ? value / bound : kNaN;
}

/// Sample times of every run: t_i = i dt (they depend on dt and duration only).
std::vector<double> sample_times(const Scenario& scenario) {
  std::vector<double> t(scenario.sample_count());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<double>(i) * scenario.dt;
  return t;
}

/// The result's settings: scenario, options, bounds, span and settling threshold (no metrics yet).
MonteCarloResult result_settings(const MethodFactory& factory, const MonteCarloOptions& options) {
  const Scenario& scenario = factory.scenario();
  MonteCarloResult result;
  result.scenario = scenario;
  result.options = options;
  result.method_options = factory.options();
  result.crlb = cramer_rao_bounds(scenario, options.crlb_window_periods);
  result.window = factory.window();
  result.sigma = factory.sigma();
  result.adaline = factory.adaline_training();
  result.settling_threshold = std::isfinite(options.settling_threshold)
      ? options.settling_threshold
      : options.settling_crlb_multiple * result.crlb.known;
  // Default start: the end of the first reference window of the bound. Before it no estimator has seen the
  // samples the CRLB assumes, and a recursive filter's start-up transient would swamp its steady error.
  const std::size_t samples = scenario.sample_count();
  const std::size_t reference_end =
      std::min<std::size_t>(static_cast<std::size_t>(result.crlb.window), samples) - 1;
  const double last = static_cast<double>(samples - 1) * scenario.dt;
  result.span_begin = std::isfinite(options.span_begin) ? options.span_begin
                                                        : static_cast<double>(reference_end) * scenario.dt;
  result.span_end = std::isfinite(options.span_end) ? options.span_end : last;
  return result;
}

/// The metrics of method `m` from the reduced runs.
MethodMetrics finish_method(Method method, const Reducer& reducer, std::size_t m,
                            const std::vector<double>& t, const MonteCarloResult& result,
                            RunResult& first_run) {
  const MonteCarloOptions& options = result.options;
  const Scenario& scenario = result.scenario;
  const MethodRun& total = reducer.total(m);
  MethodMetrics metrics;
  metrics.method = method;
  metrics.alpha_p = total.alpha_p;
  metrics.alpha_p_second_half = total.alpha_p_second_half;
  metrics.alpha_c = total.alpha_c;
  metrics.alpha_s = total.alpha_s;
  metrics.omega0 = total.omega0;
  metrics.crlb_ratio_known = ratio(total.alpha_p.rmse(), result.crlb.known);
  metrics.crlb_ratio_unknown = ratio(total.alpha_p.rmse(), result.crlb.unknown);
  metrics.nis_count = total.nis_count;
  metrics.mean_nis = total.nis_count > 0 ? total.nis_sum / static_cast<double>(total.nis_count) : kNaN;
  metrics.cost_ns_per_sample = total.step_ns / (static_cast<double>(t.size()) * options.runs);
  if (total.span_rows > 0)
    metrics.ok_share = static_cast<double>(total.z_ok.count) / static_cast<double>(total.span_rows);
  if (total.z_ok.count > 0) {
    metrics.ok_beyond3 = static_cast<double>(total.ok_beyond3) / static_cast<double>(total.z_ok.count);
    metrics.z_var = total.z_ok.sum_squares / static_cast<double>(total.z_ok.count);
  }
  const ErrorStats& runs_z = reducer.z_runs(m);
  if (runs_z.count >= 2) {
    const double n = static_cast<double>(runs_z.count);
    const double mean = runs_z.sum / n;
    const double var = std::max(0.0, (runs_z.sum_squares - n * mean * mean) / (n - 1.0));
    metrics.z_var_bound = 2.0 * std::sqrt(var / n);
  }
  // Ensemble curves: a sample counts only if every run has an estimate there.
  const std::vector<ErrorStats>& ensemble = reducer.ensemble(m);
  std::vector<double> rmse(t.size()), bias(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const bool complete = ensemble[i].count == options.runs;
    rmse[i] = complete ? ensemble[i].rmse() : kNaN;
    bias[i] = complete ? ensemble[i].bias() : kNaN;
  }
  const bool has_step = scenario.alpha_p_step != 0.0;
  const double start_end = has_step ? scenario.step_time - 3.0 * scenario.step_width : t.back();
  metrics.settling_start = settling_time(t, rmse, result.settling_threshold, t.front(), start_end);
  if (has_step)
    metrics.settling_step = settling_time(t, rmse, result.settling_threshold, scenario.step_time, t.back());
  if (has_step) {
    const long steps = std::lround(scenario.step_count);
    for (long j = 0; j < steps; ++j) {
      const double from = scenario.step_time + (static_cast<double>(j) + 0.5) * scenario.step_interval;
      const double to = j + 1 < steps
          ? scenario.step_time + static_cast<double>(j + 1) * scenario.step_interval
          : std::numeric_limits<double>::infinity();
      ErrorStats settled;
      for (std::size_t i = 0; i < t.size(); ++i)
        if (t[i] >= from && t[i] < to) settled.merge(ensemble[i]);
      metrics.settled_after_steps.push_back(settled.rmse());
    }
  }
  if (options.keep_curves) {
    metrics.run0_alpha_p = std::move(first_run.methods[m].alpha_p_estimate);
    metrics.ensemble_rmse = std::move(rmse);
    metrics.ensemble_bias = std::move(bias);
  }
  return metrics;
}

}  // namespace

void MonteCarloOptions::validate() const {
  require_parameter(runs >= 1, "runs", runs, "must be >= 1");
  require_parameter(threads >= 0, "threads", threads, "must be >= 0 (0 = all cores)");
  require_parameter(std::isnan(span_begin) || std::isfinite(span_begin), "span_begin", span_begin,
                    "must be a time in s, or NaN for the first sample");
  require_parameter(std::isnan(span_end) || std::isfinite(span_end), "span_end", span_end,
                    "must be a time in s, or NaN for the last sample");
  if (std::isfinite(span_begin) && std::isfinite(span_end)) {
    require_parameter(span_end >= span_begin, "span_end", span_end, "must be >= span_begin");
  }
  require_parameter(
      std::isnan(settling_threshold) || (std::isfinite(settling_threshold) && settling_threshold > 0.0),
      "settling_threshold", settling_threshold, "must be > 0 (signal units), or NaN for a CRLB multiple");
  require_parameter(std::isfinite(settling_crlb_multiple) && settling_crlb_multiple > 0.0,
                    "settling_crlb_multiple", settling_crlb_multiple, "must be > 0");
  require_parameter(std::isfinite(crlb_window_periods) && crlb_window_periods > 0.0, "crlb_window_periods",
                    crlb_window_periods, "must be > 0 periods");
}

const MethodMetrics* MonteCarloResult::find(Method method) const noexcept {
  for (const auto& m : methods) {
    if (m.method == method) return &m;
  }
  return nullptr;
}

int resolve_thread_count(int threads, int runs) noexcept {
  int n = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  return std::clamp(n, 1, std::max(runs, 1));
}

MonteCarloResult run_monte_carlo(const MethodFactory& factory, const MonteCarloOptions& options,
                                 const MonteCarloProgress& progress, const CampaignContext& context) {
  options.validate();
  check_seed_ranges(factory, options);
  const auto wall_start = Clock::now();
  MonteCarloResult result = result_settings(factory, options);
  const Scenario& scenario = factory.scenario();
  const std::vector<Method>& methods = factory.methods();
  const std::vector<double> t = sample_times(scenario);
  const SpanIndices span = span_indices(t, result.span_begin, result.span_end);
  ThreadExecutor local;
  RunExecutor& executor = context.executor != nullptr ? *context.executor : local;

  const auto run_one = [&](int r) {
    const SimulatedRecord record = simulate(scenario, options.base_seed + static_cast<std::uint64_t>(r));
    RunResult outcome;
    const bool keep = options.keep_curves && r == 0;
    for (const Method m : methods) {
      std::unique_ptr<Estimator> estimator = factory.make(m);
      outcome.methods.push_back(run_method(*estimator, record, span, keep));
    }
    return outcome;
  };

  // The root decides what is left to do (the store is the root's); every process gets the same list.
  std::vector<int> stored;
  if (executor.is_root() && context.store != nullptr) {
    for (const int r : context.store->stored_runs(context.point)) {
      if (r >= 0 && r < options.runs) stored.push_back(r);
    }
  }
  std::vector<int> todo;
  {
    std::vector<char> have(static_cast<std::size_t>(options.runs), 0);
    for (const int r : stored) have[static_cast<std::size_t>(r)] = 1;
    for (int r = 0; r < options.runs; ++r) {
      if (have[static_cast<std::size_t>(r)] == 0) todo.push_back(r);
    }
  }
  todo = executor.share_from_root(std::move(todo));

  // The reduction: results enter in run order whatever order they arrive in; an early one waits in
  // `pending` for its predecessors.
  Reducer reducer(methods.size(), t.size());
  RunResult first_run;
  std::map<int, RunResult> pending;
  const auto check_shape = [&](int r, const RunResult& run) {
    bool ok = run.methods.size() == methods.size();
    for (std::size_t m = 0; ok && m < run.methods.size(); ++m) {
      ok = run.methods[m].alpha_p_error.size() == t.size() &&
          run.methods[m].alpha_p_estimate.size() == (options.keep_curves && r == 0 ? t.size() : 0);
    }
    if (!ok) {
      throw std::runtime_error("run " + std::to_string(r) + ": stored result does not fit this scenario (" +
                               std::to_string(run.methods.size()) + " methods, record of " +
                               std::to_string(t.size()) + " samples expected)");
    }
  };
  const auto drain = [&] {
    while (!pending.empty() && pending.begin()->first == reducer.runs()) {
      reducer.add(pending.begin()->second);
      if (pending.begin()->first == 0) first_run = std::move(pending.begin()->second);
      pending.erase(pending.begin());
    }
  };
  if (executor.is_root()) {
    for (const int r : stored) {
      std::optional<RunResult> run = context.store->take(context.point, r);
      if (!run) throw std::logic_error("run store lost run " + std::to_string(r));
      check_shape(r, *run);
      pending.emplace(r, std::move(*run));
      drain();
    }
  }
  executor.execute(todo, options.threads, run_one, [&](int r, RunResult&& run) {
    if (context.store != nullptr) context.store->append(context.point, r, run);
    pending.emplace(r, std::move(run));
    drain();
    if (progress) progress(reducer.runs() + static_cast<int>(pending.size()), options.runs);
  });
  if (!executor.is_root()) return result;
  if (reducer.runs() != options.runs) throw std::logic_error("run executor delivered an incomplete campaign");

  for (std::size_t m = 0; m < methods.size(); ++m) {
    result.methods.push_back(finish_method(methods[m], reducer, m, t, result, first_run));
  }
  if (options.keep_curves) {
    // Run 0's record is a pure function of its seed: simulated again rather than carried with the result.
    SimulatedRecord record = simulate(scenario, options.base_seed);
    result.t = std::move(record.t);
    result.run0_alpha = std::move(record.alpha);
    result.run0_alpha_p_true = std::move(record.alpha_p_true);
  }
  result.wall_seconds = std::chrono::duration<double>(Clock::now() - wall_start).count();
  return result;
}

}  // namespace accelid
