// accelid/evaluate/campaign.hpp: the pieces of a Monte Carlo campaign that can be spread over processes or
// resumed: the per-run result, its exact encodings, and the interfaces that execute and store runs.
//
// A Monte Carlo (monte_carlo.hpp) is a pure fold of its per-run results in run order: run r's RunResult
// depends only on the scenario, the methods and seed base_seed + r, and the reduction adds results
// r = 0, 1, ..., N-1 one after the other (floating-point sums in that order). So whichever thread, process or
// earlier, interrupted invocation computed a run, the report is bit-identical as long as each RunResult
// arrives intact. The encodings below round-trip every double exactly (raw bytes for transport, hexadecimal
// floating point in the checkpoint text).
//
// RunExecutor decides where runs are computed. ThreadExecutor is the library's own (a thread pool in this
// process); the command line adds an MPI executor (apps/), so the library builds and runs without MPI.
// RunStore keeps finished runs (the checkpoint, checkpoint.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/evaluate/metrics.hpp"

namespace accelid {

/// What one run yields for one method.
struct MethodRunResult {
  ErrorStats alpha_p, alpha_p_second_half, alpha_c, alpha_s, omega0;
  double nis_sum = 0.0;
  std::int64_t nis_count = 0;
  double step_ns = 0.0;  ///< measured time in step(), ns (a timing, not a result)
  /// Honesty over the span: z = (alpha_p - truth) / alpha_p_std of the `ok` rows (finite std > 0), how many
  /// of them have |z| > 3, and the span's rows with an alpha_P estimate.
  ErrorStats z_ok;
  std::int64_t ok_beyond3 = 0;
  std::int64_t span_rows = 0;
  std::vector<double> alpha_p_error;  ///< per sample (NaN: no estimate), for the ensemble curves
  std::vector<double> alpha_p_estimate;  ///< run 0 with curves kept only; else empty
};

/// What one run yields: one entry per method, in the factory's order.
struct RunResult {
  std::vector<MethodRunResult> methods;
};

/// Raw little-endian bytes (for transport between processes of the same build); exact.
std::string encode_run_binary(const RunResult& run);
/// Inverse of encode_run_binary; throws std::runtime_error on a malformed buffer.
RunResult decode_run_binary(std::string_view bytes);

/// One line of text, without the newline: the run's numbers separated by spaces, doubles in hexadecimal
/// floating point (std::to_chars, chars_format::hex), which reads back bit for bit.
std::string encode_run_text(const RunResult& run);
/// Inverse of encode_run_text; throws std::runtime_error naming the field on a malformed text.
RunResult decode_run_text(std::string_view text);

/// Computes run r.
using RunCompute = std::function<RunResult(int r)>;
/// Receives a finished run (see RunExecutor::execute).
using RunFinished = std::function<void(int r, RunResult&& result)>;

/// Where runs are computed.
class RunExecutor {
 public:
  virtual ~RunExecutor() = default;
  /// True on the process that receives every result, reduces and writes (always true in one process).
  virtual bool is_root() const noexcept = 0;
  /// The root's `values`, made known to every process (collective: every process calls it).
  virtual std::vector<int> share_from_root(std::vector<int> values) = 0;
  /// Computes compute(r) for every r of `todo` (the same list on every process; collective), using up to
  /// `threads` threads per process (0: the executor's default). On the root, finished(r, result) is called
  /// once per run of `todo`, in any order, never concurrently, and execute returns after the last; other
  /// processes never call it. An exception from compute is rethrown (after stopping the others).
  virtual void execute(const std::vector<int>& todo, int threads, const RunCompute& compute,
                       const RunFinished& finished) = 0;
};

/// The runs on a pool of threads in this process (threads 0: hardware concurrency, as resolve_thread_count).
class ThreadExecutor final : public RunExecutor {
 public:
  bool is_root() const noexcept override { return true; }
  std::vector<int> share_from_root(std::vector<int> values) override { return values; }
  void execute(const std::vector<int>& todo, int threads, const RunCompute& compute,
               const RunFinished& finished) override;
};

/// Finished runs, keyed by (point, run): point 0 is the main evaluation, 1..STEPS a sweep's points.
class RunStore {
 public:
  virtual ~RunStore() = default;
  /// The stored result of run r of `point`, if any (moved out: each is asked for once).
  virtual std::optional<RunResult> take(int point, int r) = 0;
  /// Runs of `point` stored, ascending.
  virtual std::vector<int> stored_runs(int point) const = 0;
  /// Records a finished run (durably: it must survive the process being killed right after).
  virtual void append(int point, int r, const RunResult& result) = 0;
};

/// Where the runs of one run_monte_carlo call go (every member optional).
struct CampaignContext {
  RunExecutor* executor = nullptr;  ///< nullptr: a ThreadExecutor
  RunStore* store = nullptr;  ///< nullptr: nothing stored, nothing skipped (only the root has one)
  int point = 0;  ///< the key of these runs in the store
};

}  // namespace accelid
