// apps/estimate_pipeline.hpp: `accelid estimate`'s files around the library's pipeline
// (accelid/pipeline/estimate_pipeline.hpp): the input file or stdin, the output written in place by
// output_file.hpp, SIGINT as the input's stop, and the run checks' warnings and summary on stderr.
#pragma once

#include <optional>
#include <string>

#include "accelid/pipeline/estimate_pipeline.hpp"

namespace accelid::cli {

struct EstimateFiles {
  std::string input = "-", output = "-";  ///< '-' = stdin, stdout
  TableFormat input_format = TableFormat::kCsv, output_format = TableFormat::kCsv;
  SignalColumns columns;
  std::optional<double> dt;
  bool follow = false;  ///< the output is written in place, each row flushed
  bool smooth = false;  ///< run_batch_pipeline (the whole-record smoother)
};

/// Runs the pipeline from `files.input` to `files.output`: stops at SIGINT with every row read written.
void run_estimate_files(const EstimateFiles& files, const EstimatorFactory& factory,
                        const PipelineOptions& options);

/// The run checks' listener of the CLI: "accelid: warning: TEXT" on stderr (the summary's warnings not
/// with --quiet; the notices always).
RunChecks::Listener stderr_warnings(bool quiet);
/// Prints the summary ("accelid: summary: ...") when --summary is given or stderr is a terminal, never with
/// --quiet.
void print_summary(const RunChecks& checks, bool summary_flag, bool quiet);

}  // namespace accelid::cli
