// apps/cli_report.hpp: what `accelid evaluate` and `accelid demo` share: the terminal progress line and the
// report directory (figures, JSON, report.md).
#pragma once

#include <filesystem>
#include <functional>
#include <span>
#include <string>

#include "accelid/evaluate/report_directory.hpp"

namespace accelid::cli {

/// A progress callback that redraws one line on stderr and clears it when done == total; empty (no
/// output) when stderr is not a terminal, so logs and pipes stay clean.
/// `always` draws it even when stderr is not a terminal (under mpirun, whose ranks write to pipes).
std::function<void(int, int)> terminal_progress(const std::string& label, bool always = false);

/// accelid::write_report_directory (evaluate/report_directory.hpp), then a figure problem (no gnuplot) as a
/// note on stderr.
void write_report(const std::filesystem::path& dir, EvaluationReport& report,
                  std::span<const std::string> evaluation_prefixes, const std::string& sweep_prefix,
                  const std::string& json_name, const std::string& extra_markdown = {});

}  // namespace accelid::cli
