// accelid/evaluate/estimate_figure.hpp: the figure of one estimate drawn into its file without ever
// destroying an earlier one (formats/output_file.hpp's staging folders): the data and the script in a
// temporary folder (or kept in a folder), gnuplot's figure renamed over the target only when it succeeded.
#pragma once

#include <filesystem>
#include <string>

#include "accelid/evaluate/estimate_plot.hpp"

namespace accelid {

/// Draws `data` into `figure` (.png or .svg); `keep_data` (empty: none) is the folder that keeps the plotted
/// data, the script and gnuplot's log. FileAccessError naming the figure when gnuplot fails or a file
/// cannot be written.
void draw_estimate_figure(const std::filesystem::path& figure, const std::string& keep_data,
                          const EstimatePlotData& data, const EstimatePlotOptions& options);

}  // namespace accelid
