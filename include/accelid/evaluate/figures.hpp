// accelid/evaluate/figures.hpp: the evaluation's figures, drawn by gnuplot from a generated script.
//
// Each figure function first writes its data (the CSV files of report.hpp) and a gnuplot script next to
// them, then runs `gnuplot SCRIPT` in that directory (gnuplot's own messages go to <prefix>gnuplot.log).
// Every figure is written as PNG (the pngcairo terminal, or gnuplot's libgd `png` when cairo is missing) and
// as SVG, with labelled axes and units:
//   <prefix>signal   run 0's measured angle and the true alpha_P (top); each method's alpha_P estimate and
//                    the truth (bottom), angle in the scenario's units against time in s
//   <prefix>error    run 0's alpha_P error of each method against time, over the +-CRLB band (w0, xi known)
//   <prefix>rmse     the ensemble RMSE of alpha_P over all runs against time, log scale, with both CRLBs
//   <prefix>sweep    alpha_P RMSE against the swept value (assumed-w0 error in %, ...), one line per method,
//                    log scale, with the known-parameter CRLB
//   <prefix>response an estimator's frequency response (evaluate/response.hpp) against frequency, log scale:
//                    magnitude in dB with the -3 and -6 dB levels (top), phase in degrees (middle), group
//                    delay in s with the step delay (bottom)
// When gnuplot cannot be run (not installed, or it fails) the data and the script are still written and
// FigureResult::message says what happened, so the user can draw them later with `gnuplot SCRIPT`.
// The library does not print: the caller decides where the message goes.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/evaluate/response.hpp"
#include "accelid/evaluate/sweep.hpp"

namespace accelid {

struct FigureOptions {
  std::string gnuplot = "gnuplot";  ///< the plotting program, looked up on PATH; non-empty
  bool png = true;  ///< write PNG files
  bool svg = true;  ///< write SVG files
  int width = 1000;  ///< figure width, pixels; in [200, 10000]
  int height = 600;  ///< figure height, pixels (the signal figure is 1.4x as tall); in [150, 10000]

  /// Throws std::invalid_argument naming the field and its valid range.
  void validate() const;
};

struct FigureResult {
  bool rendered = false;  ///< gnuplot ran and every figure file exists
  std::vector<std::string> figures;  ///< figure files (relative to the directory) that exist
  std::vector<std::string> data_files;  ///< CSV files and the script, relative to the directory
  std::string message;  ///< empty when rendered; otherwise what went wrong
};

/// True when `program` can be found by the shell (`command -v`).
bool program_available(const std::string& program);

/// The process id of the gnuplot a figure function is running now, 0 when none. Async-signal-safe: a
/// program that removes its temporary files on SIGINT/SIGTERM ends this child first, so that it cannot go
/// on writing figures into them.
int running_figure_process() noexcept;

/// The script for the signal, error and rmse figures of `result`, reading `curves_csv` (relative name).
std::string evaluation_gnuplot_script(const MonteCarloResult& result, const std::string& curves_csv,
                                      const std::string& prefix, const FigureOptions& options = {});
/// The script for the sweep figure, reading `sweep_csv` (relative name).
std::string sweep_gnuplot_script(const SweepResult& sweep, const std::string& sweep_csv,
                                 const std::string& prefix, const FigureOptions& options = {});

/// Every file name write_evaluation_figures() may write for `prefix` (data, script, gnuplot log, figures),
/// so that a caller can refuse an output over an input before anything is written.
std::vector<std::string> evaluation_figure_files(const std::string& prefix,
                                                 const FigureOptions& options = {});
/// The same for write_sweep_figures().
std::vector<std::string> sweep_figure_files(const std::string& prefix, const FigureOptions& options = {});

/// Writes <prefix>curves.csv and <prefix>figures.gp into `directory` (created if needed) and renders the
/// signal, error and rmse figures. `result` needs its curves (keep_curves). Throws std::runtime_error when a
/// file cannot be written; a missing or failing gnuplot is reported in the result, not thrown.
FigureResult write_evaluation_figures(const std::filesystem::path& directory, const std::string& prefix,
                                      const MonteCarloResult& result, const FigureOptions& options = {});
/// Writes <prefix>sweep.csv and <prefix>sweep.gp and renders the sweep figure (as above).
FigureResult write_sweep_figures(const std::filesystem::path& directory, const std::string& prefix,
                                 const SweepResult& sweep, const FigureOptions& options = {});

/// The script for the response figure, reading `frequency_csv` (relative name; the columns of `accelid
/// response`: frequency, magnitude_db, phase_deg, group_delay); `title` names the method.
std::string response_gnuplot_script(const EstimatorResponse& response, const std::string& frequency_csv,
                                    const std::string& title, const std::string& prefix,
                                    const FigureOptions& options = {});
/// Every file write_response_figures() may write for `prefix`.
std::vector<std::string> response_figure_files(const std::string& prefix, const FigureOptions& options = {});
/// Writes <prefix>response.csv and <prefix>response.gp and renders the response figure (as above).
FigureResult write_response_figures(const std::filesystem::path& directory, const std::string& prefix,
                                    const EstimatorResponse& response, const std::string& title,
                                    const FigureOptions& options = {});

}  // namespace accelid
