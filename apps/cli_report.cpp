#include "cli_report.hpp"

#include <unistd.h>

#include <chrono>
#include <iostream>

#include "accelid/evaluate/figures.hpp"

namespace accelid::cli {

std::function<void(int, int)> terminal_progress(const std::string& label, bool always) {
  if (!always && isatty(STDERR_FILENO) != 1) return {};
  const auto start = std::chrono::steady_clock::now();
  return [label, start](int done, int total) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << "\r\033[K" << label << ' ' << format_progress(done, total, elapsed) << std::flush;
    if (done == total) std::cerr << "\r\033[K" << std::flush;
  };
}

void write_report(const std::filesystem::path& dir, EvaluationReport& report,
                  std::span<const std::string> evaluation_prefixes, const std::string& sweep_prefix,
                  const std::string& json_name, const std::string& extra_markdown) {
  accelid::write_report_directory(dir, report, evaluation_prefixes, sweep_prefix, json_name, extra_markdown);
  if (!report.figure_message.empty()) std::cerr << "accelid: " << report.figure_message << "\n";
}

}  // namespace accelid::cli
