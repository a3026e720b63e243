#include "estimate_pipeline.hpp"

#include <unistd.h>

#include <iostream>

#include "cli_common.hpp"

namespace accelid::cli {

void run_estimate_until_sigint(const EstimateFiles& files, const EstimatorFactory& factory,
                               const PipelineOptions& options) {
  stop_on_sigint();
  run_estimate_files(files, factory, options, [] { return interrupted(); });
}

RunChecks::Listener stderr_warnings(bool quiet) {
  return [quiet](const std::string& text, bool counted) {
    if (!counted || !quiet) std::cerr << "accelid: warning: " << text << "\n";
  };
}

void print_summary(const RunChecks& checks, bool summary_flag, bool quiet) {
  if (quiet || !(summary_flag || ::isatty(STDERR_FILENO) == 1)) return;
  std::string text;
  for (const std::string& line : checks.summary_lines()) text += "accelid: summary: " + line + "\n";
  std::cerr << text;
}

}  // namespace accelid::cli
