#include "cli_report.hpp"

#include <unistd.h>

#include <cassert>
#include <chrono>
#include <iostream>

#include "cli_common.hpp"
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

namespace {

void add_figures(EvaluationReport& report, const FigureResult& figures) {
  report.figures.insert(report.figures.end(), figures.figures.begin(), figures.figures.end());
  if (report.figure_message.empty()) report.figure_message = figures.message;
}

}  // namespace

void write_report_directory(const std::filesystem::path& dir, EvaluationReport& report,
                            std::span<const std::string> evaluation_prefixes, const std::string& sweep_prefix,
                            const std::string& json_name, const std::string& extra_markdown) {
  assert(evaluation_prefixes.size() >= report.evaluations.size());
  try {
    std::filesystem::create_directories(dir);
    for (std::size_t k = 0; k < report.evaluations.size(); ++k) {
      add_figures(report, write_evaluation_figures(dir, evaluation_prefixes[k], report.evaluations[k]));
    }
    if (report.sweep) add_figures(report, write_sweep_figures(dir, sweep_prefix, *report.sweep));
    write_file_atomically((dir / json_name).string(), report_json(report));
    write_file_atomically((dir / "report.md").string(), markdown_report(report) + extra_markdown);
  } catch (const std::filesystem::filesystem_error& e) {
    throw CliError(kExitIo, e.what());
  } catch (const std::runtime_error& e) { throw CliError(kExitIo, e.what()); }
  if (!report.figure_message.empty()) std::cerr << "accelid: " << report.figure_message << "\n";
}

}  // namespace accelid::cli
