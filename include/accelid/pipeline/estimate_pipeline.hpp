// accelid/pipeline/estimate_pipeline.hpp: the estimate pipeline, one output row per input row.
//
// The data flow (docs/architecture.md): a record (SampleSource: CSV, f64 or .npy) -> the pipeline (the time
// grid, gaps, timed steps, the start-up prefix) -> an Estimator -> the run checks (run_checks.hpp: warnings and
// the summary, as data) -> the estimate table (EstimateRowSink: a file, or memory for Python). `accelid
// estimate` and Python's run_pipeline both call it; neither re-implements a part.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "accelid/estimate/estimator.hpp"
#include "accelid/estimate/registry.hpp"
#include "accelid/formats/estimate_table.hpp"
#include "accelid/formats/sample_source.hpp"
#include "accelid/io/signal_reader.hpp"
#include "accelid/model/acceleration.hpp"
#include "accelid/pipeline/run_checks.hpp"

namespace accelid {

/// Builds the estimator once the sampling interval (s) is known.
using EstimatorFactory = std::function<std::unique_ptr<Estimator>(double dt)>;
/// Opens the output once its columns are known (after the estimator is built).
using RowSinkFactory =
    std::function<std::unique_ptr<EstimateRowSink>(const std::vector<std::string>& columns)>;

struct PipelineOptions {
  /// --time-jitter: the tolerance of the time-grid rules, a fraction of dt (sample_clock.hpp).
  double time_jitter = kDefaultTimeJitter;
  /// --sample-times nominal: every estimator on the nominal grid, even one that can take the actual steps.
  bool nominal_times = false;
  /// When set: columns accel, accel_std (model/acceleration.hpp) after the extra columns, before status.
  std::optional<AccelerationModel> accel;
  /// Rows that carry reference columns go through Estimator::step_with_reference (online adaptation).
  bool reference_input = false;
  /// Before the estimator is built, rows are read and held until `prefix` returns true for the samples so
  /// far (alpha on the nominal grid from the first row, NaN where rows are missing), or the input ends
  /// (`at_end`); the factory can then use what it saw (the adaptive start-up's spectral guess). Unset: the
  /// estimator is built as soon as dt is known.
  std::function<bool(std::span<const double> alpha, double dt, bool at_end)> prefix;
  /// Sees every input row and its estimate, and takes every warning and notice (run_checks.hpp); may be null
  /// (then nothing is checked and the notices are dropped).
  RunChecks* checks = nullptr;
  /// --stamp centroid: the t column is the row's t_ref (an extra output: lsq), the time alpha_P refers to.
  bool stamp_centroid = false;
};

/// The output header (estimate_table.hpp's estimate_columns) of `estimator` with `options`.
std::vector<std::string> estimate_columns(const PipelineOptions& options, const Estimator& estimator);

/// Reads the whole input, builds the estimator, runs its whole-record smoother (Estimator::smooth) on the
/// regular time grid (missing rows are NaN samples) and writes one row per input row.
void run_batch_pipeline(SampleSource& input, const EstimatorFactory& factory, const RowSinkFactory& output,
                        const PipelineOptions& options);

/// Reads `input`, runs the estimator, writes the rows to `output`. Missing rows (a time step of m dt) are
/// predicted through without output rows; every input row gets exactly one output row. An estimator with a
/// timed step (Estimator::uses_sample_times) gets each row's actual step (split evenly over the missing samples
/// before it) when it differs from the nominal dt by more than rounding; the others, and every estimator with
/// nominal_times, run on the nominal grid. The estimator is built once the nominal dt is settled
/// (sample_clock.hpp: at once with a given dt, else after up to 64 rows). A stop of the input (SampleSource's
/// stop check) ends it: every row read before it gets its output row. std::invalid_argument for a record
/// without a dt; CsvError for one without rows.
void run_pipeline(SampleSource& input, const EstimatorFactory& factory, const RowSinkFactory& output,
                  const PipelineOptions& options);

}  // namespace accelid
