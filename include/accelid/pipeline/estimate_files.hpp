// accelid/pipeline/estimate_files.hpp: the estimate pipeline (estimate_pipeline.hpp) from an input file or
// stdin to an output file or stdout: the output written as formats/output_file.hpp writes every file (in
// place, each row flushed, when following a live stream), the input read until it ends or `stop` says so.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "accelid/pipeline/estimate_pipeline.hpp"

namespace accelid {

struct EstimateFiles {
  std::string input = "-", output = "-";  ///< '-' = stdin, stdout
  TableFormat input_format = TableFormat::kCsv, output_format = TableFormat::kCsv;
  SignalColumns columns;
  std::optional<double> dt;
  bool follow = false;  ///< the output is written in place, each row flushed
  bool smooth = false;  ///< run_batch_pipeline (the whole-record smoother)
};

/// Runs the pipeline from `files.input` to `files.output`. Once `stop()` is true (checked before each read
/// and when a read is interrupted) the input ends and every row read is written.
void run_estimate_files(const EstimateFiles& files, const EstimatorFactory& factory,
                        const PipelineOptions& options, const std::function<bool()>& stop = {});

}  // namespace accelid
