// apps/estimate_pipeline.hpp: `accelid estimate`'s run of the library's pipeline on files
// (accelid/pipeline/estimate_files.hpp): SIGINT as the input's stop, and the run checks' warnings and
// summary on stderr.
#pragma once

#include "accelid/pipeline/estimate_files.hpp"

namespace accelid::cli {

/// Runs the pipeline from `files.input` to `files.output`: stops at SIGINT with every row read written.
void run_estimate_until_sigint(const EstimateFiles& files, const EstimatorFactory& factory,
                               const PipelineOptions& options);

/// The run checks' listener of the CLI: "accelid: warning: TEXT" on stderr (the summary's warnings not
/// with --quiet; the notices always).
RunChecks::Listener stderr_warnings(bool quiet);
/// Prints the summary ("accelid: summary: ...") when --summary is given or stderr is a terminal, never with
/// --quiet.
void print_summary(const RunChecks& checks, bool summary_flag, bool quiet);

}  // namespace accelid::cli
