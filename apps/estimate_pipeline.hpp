// apps/estimate_pipeline.hpp: the streaming loop of `accelid estimate` (one output row per input row).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "accelid/estimate/estimator.hpp"
#include "accelid/estimate/registry.hpp"
#include "accelid/model/acceleration.hpp"
#include "accelid/io/signal_reader.hpp"
#include "estimate_io.hpp"
#include "run_checks.hpp"

namespace accelid::cli {

/// Builds the estimator once the sampling interval (s) is known.
using EstimatorFactory = std::function<std::unique_ptr<Estimator>(double dt)>;

struct PipelineOptions {
  SignalColumns columns;
  std::optional<double> dt;
  /// --time-jitter: the tolerance of the time-grid rules, a fraction of dt (sample_clock.hpp).
  double time_jitter = kDefaultTimeJitter;
  /// --sample-times nominal: every estimator on the nominal grid, even one that can take the actual steps.
  bool nominal_times = false;
  TableFormat input_format = TableFormat::kCsv;  ///< estimate_io.hpp
  TableFormat output_format = TableFormat::kCsv;
  bool follow = false;
  /// When set: columns accel, accel_std (model/acceleration.hpp) after the extra columns, before status.
  std::optional<AccelerationModel> accel;
  /// Rows that carry reference columns go through Estimator::step_with_reference (online adaptation).
  bool reference_input = false;
  /// Before the estimator is built, rows are read and held until `prefix` returns true for the samples so
  /// far (alpha on the nominal grid from the first row, NaN where rows are missing), or the input ends
  /// (`at_end`); the factory can then use what it saw (the adaptive start-up's spectral guess). Unset: the
  /// estimator is built as soon as dt is known.
  std::function<bool(std::span<const double> alpha, double dt, bool at_end)> prefix;
  /// Sees every input row and its estimate (warnings and the summary, run_checks.hpp); may be null.
  RunChecks* checks = nullptr;
  /// --stamp centroid: the t column is the row's t_ref (an extra output: lsq), the time alpha_P refers to.
  bool stamp_centroid = false;
};

/// The output header: t, alpha_p, alpha_c, alpha_s, alpha_p_std, nis, [omega0, omega0_std, xi, xi_std when the
/// estimator identifies them], [its extra outputs...], [accel, accel_std], status.
std::vector<std::string> estimate_columns(const PipelineOptions& options, const Estimator& estimator);
/// The same header for a method's outputs (registry.hpp's method_outputs), without building an estimator.
std::vector<std::string> estimate_columns(const PipelineOptions& options, const MethodOutputs& outputs);

/// Reads the whole input, builds the estimator, runs its whole-record smoother (Estimator::smooth) on the
/// regular time grid (missing rows are NaN samples) and writes one row per input row.
void run_batch_pipeline(const std::string& input, const std::string& output, const EstimatorFactory& factory,
                        const PipelineOptions& options);

/// Reads `input` ('-' = stdin), runs the estimator, writes `output` ('-' = stdout). Missing rows (a time step
/// of m dt) are predicted through without output rows; every input row gets exactly one output row. An
/// estimator with a timed step (Estimator::uses_sample_times) gets each row's actual step (split evenly over the
/// missing samples before it) when it differs from the nominal dt by more than rounding; the others, and every
/// estimator with nominal_times, run on the nominal grid. The estimator is built once the nominal dt is settled
/// (sample_clock.hpp: at once with --dt, else after up to 64 rows).
void run_pipeline(const std::string& input, const std::string& output, const EstimatorFactory& factory,
                  const PipelineOptions& options);

}  // namespace accelid::cli
