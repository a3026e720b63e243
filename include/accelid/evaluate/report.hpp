// accelid/evaluate/report.hpp: the evaluation as Markdown tables, JSON and CSV curves.
//
//   * Markdown: one row per method (markdown_table), one row per method and sweep value
//     (markdown_sweep_table), the method x scenario comparison of `accelid demo` (markdown_comparison) with a
//     one-line verdict, and a whole report (markdown_report) that embeds the figures.
//   * JSON (report_json): every number of every table plus the settings needed to reproduce it: the
//     accelid version (ACCELID_VERSION), the command, seed, runs, threads, every scenario key with its
//     value, the method options, the CRLBs, the ADALINE training, the figure files. NaN is written as null.
//   * CSV (RFC 4180 subset, header row, NaN as an empty cell):
//       curves (write_curves_csv):  t, alpha, alpha_p_true, then for each method m:
//           m_alpha_p (run 0's estimate), m_error (run 0's alpha_P error),
//           m_rmse, m_bias (the ensemble RMSE and mean error over all runs at that sample)
//       sweep (write_sweep_csv):    value, axis (value x sweep_axis_scale), crlb_known, crlb_unknown, then
//           for each method m: m_bias, m_abs_bias, m_rmse, m_max, m_rmse_second_half, m_ratio_known
// Angles are in the scenario's units (column names carry no unit; the JSON and the tables name it).
// Nothing here prints; files that cannot be written raise std::runtime_error naming the path.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/evaluate/sweep.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid {

/// How the report was produced (echoed into the JSON and the Markdown).
struct ReportSettings {
  std::string command = "evaluate";  ///< "evaluate" or "demo"
  std::string scenario_source = "default";  ///< --scenario (built-in name or file)
  std::uint64_t seed = 1;  ///< base seed: run r uses seed + r
  int runs = 0;
  int threads = 0;  ///< as requested (0 = all cores)
  std::vector<std::string> assignments;  ///< --set KEY=VALUE, in order
};

struct EvaluationReport {
  ReportSettings settings;
  std::vector<MonteCarloResult> evaluations;  ///< one per scenario
  std::optional<SweepResult> sweep;
  std::vector<std::string> figures;  ///< figure files written, relative to the report directory
  std::string figure_message;  ///< why figures are missing, if they are (e.g. no gnuplot)
};

/// One scenario key and its value (numbers for numeric keys, text for name, units, equilibrium).
struct ScenarioSetting {
  std::string key;
  double number = kNaN;
  std::string text;  ///< non-empty for the text keys
};
/// Every key of Scenario::keys(), in that order, with its value in `scenario`.
std::vector<ScenarioSetting> scenario_settings(const Scenario& scenario);

/// "arcsec", "deg" or "rad": the unit of the tables' angles.
std::string_view angle_unit_label(AngleUnit units) noexcept;
/// A metric for a table: 3 significant digits (fixed notation between 1e-3 and 1e5), "-" for NaN.
std::string format_metric(double value);

/// The per-method table of one evaluation (a Markdown pipe table with a header and one row per method).
std::string markdown_table(const MonteCarloResult& result);
/// One row per sweep value and method: value, bias, RMSE, max, RMSE / CRLB.
std::string markdown_sweep_table(const SweepResult& sweep);
/// Method x scenario: RMSE, bias, RMSE / CRLB and cost per sample of each scenario.
std::string markdown_comparison(const std::vector<MonteCarloResult>& evaluations);
/// Honesty of each method's `ok` rows: their share of the span, the share beyond 3 std, var(z) with its Monte
/// Carlo bound (monte_carlo.hpp).
std::string markdown_honesty_table(const MonteCarloResult& result);
/// Method x scenario: the share of `ok` rows beyond 3 std and var(z) +- its bound.
std::string markdown_honesty_comparison(const std::vector<MonteCarloResult>& evaluations);
/// One line: the best method per scenario and what separates the methods.
std::string verdict(const std::vector<MonteCarloResult>& evaluations);
/// The whole report: settings, tables, verdict, the figures embedded by relative path, the files.
std::string markdown_report(const EvaluationReport& report);

/// The report as JSON text (see the header comment).
std::string report_json(const EvaluationReport& report);

/// One progress-bar line (no newline): "[#####.....] 12/40 runs  3.2 runs/s  9 s left", for a terminal.
std::string format_progress(int done, int total, double elapsed_seconds, std::string_view what = "runs");

/// Writes `text` to `path`; throws std::runtime_error naming the path on failure.
void write_text_file(const std::filesystem::path& path, std::string_view text);
/// The curves CSV of one evaluation (needs keep_curves); throws std::runtime_error naming the path.
void write_curves_csv(const std::filesystem::path& path, const MonteCarloResult& result);
/// The sweep CSV; throws std::runtime_error naming the path.
void write_sweep_csv(const std::filesystem::path& path, const SweepResult& sweep);

}  // namespace accelid
