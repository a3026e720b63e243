// src/evaluate/gnuplot.hpp (private): how the library's figures run gnuplot, shared by figures.cpp (the
// evaluation) and estimate_plot.cpp (`accelid plot`), so that both pick terminals and report failures alike.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "accelid/evaluate/figures.hpp"

namespace accelid::detail {

/// Quotes `text` for /bin/sh.
std::string shell_quote(const std::string& text);
/// A gnuplot single-quoted string.
std::string gp_string(const std::string& text);
/// The gnuplot commands selecting the terminal for `extension` ("png": pngcairo, or libgd `png` when cairo is
/// missing; "svg") at width x height pixels.
std::string gnuplot_terminal(const std::string& extension, int width, int height);
/// reset, comma-separated data with a header line, grid, key.
extern const char* const kGnuplotPreamble;

/// Runs `gnuplot [arguments] script` in `directory` (its output in `log`), then lists which of `files`
/// (relative to the directory, or absolute) exist and are not empty. A missing or failing gnuplot is reported
/// in `result`. gnuplot is spawned directly (no shell), so running_figure_process() can name it.
void run_gnuplot(const std::filesystem::path& directory, const std::string& script, const std::string& log,
                 const std::vector<std::string>& files, const std::string& gnuplot, FigureResult& result,
                 const std::vector<std::string>& arguments = {});

}  // namespace accelid::detail
