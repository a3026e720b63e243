// accelid/evaluate/estimate_plot.hpp: the figure of one `accelid estimate` output (`accelid plot`).
//
// What is drawn, top to bottom, against time (one shared axis):
//   signal    the measured angle of the record (when one is given) and the estimate's alpha_P
//   alpha_P   the estimate with its +-2 alpha_p_std band (when that column exists), the truth (alpha_p_true of
//             the record or of the estimate) when present
//   status    a strip with one lane per status word (ok, warmup, gap, outlier, rank_deficient,
//             numerical_failure, model_mismatch): a coloured bar wherever rows have that status
//   omega0, xi    the identified parameters +-2 std (adaptive estimator: when the columns exist)
//   accel     the acceleration +-2 accel_std (when the `accel` column exists)
// Large records are decimated per pixel column (decimate_min_max): each of `width` time buckets keeps its
// smallest and largest value, in time order, so a one-sample spike is still drawn at its full height; a
// bucket whose rows are all NaN keeps one NaN, which breaks the line (a gap stays visible). The status strip
// keeps every row's status: intervals of one status closer than one pixel column are merged and every
// interval is drawn at least one pixel column wide, so a single outlier row is visible in a 1e7-row record.
// The library does not print; gnuplot is run as for the evaluation figures (figures.hpp). The estimate table is
// read by formats/estimate_table.hpp, the record by formats/record_csv.hpp, the decimation is decimation.hpp.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <istream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/evaluate/decimation.hpp"
#include "accelid/evaluate/figures.hpp"
#include "accelid/formats/estimate_table.hpp"
#include "accelid/formats/record_csv.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

struct EstimatePlotOptions {
  AngleUnit units = AngleUnit::kArcsec;  ///< units of the angle columns (axis labels only)
  int width = 1000;  ///< figure width, pixels (also the number of decimation buckets); [200, 10000]
  int height = 0;  ///< figure height, pixels; 0 = by the number of panels; else [150, 10000]
  std::string title;  ///< figure title; empty = the estimate's file name
  std::string gnuplot = "gnuplot";  ///< the plotting program, looked up on PATH; non-empty

  /// Throws std::invalid_argument naming the field and its valid range.
  void validate() const;
};

/// Everything the figure shows, decimated: what the script is given.
struct EstimatePlotData {
  std::string title;
  std::size_t rows = 0;
  double t_begin = 0.0, t_end = 0.0;
  DecimatedSeries signal;  ///< the record's measured angle (empty without a record)
  DecimatedSeries truth;  ///< alpha_p_true (empty when absent)
  DecimatedSeries alpha_p;
  DecimatedBand alpha_p_band;  ///< alpha_p +- 2 alpha_p_std (empty without alpha_p_std)
  double alpha_p_lo = 0.0,
         alpha_p_hi = 0.0;  ///< y range of the alpha_P panel (robust: 0.5 %..99.5 % of ok rows)
  std::vector<StatusInterval> status;
  std::array<std::size_t, kStatusCodeCount> status_counts{};  ///< rows per status code
  DecimatedSeries omega0, xi, accel;  ///< empty when the column is absent
  DecimatedBand omega0_band, xi_band, accel_band;
  bool has_omega0 = false, has_xi = false, has_accel = false;
};

/// Builds the plotted series of `estimate` (and `record`, may be null). Throws std::invalid_argument for an
/// estimate without rows or without a finite time.
EstimatePlotData estimate_plot_data(const EstimateTable& estimate, const PlotRecord* record,
                                    const EstimatePlotOptions& options = {});

/// The gnuplot script drawing `data` (read from the files estimate_plot_data_files() names, in the script's
/// directory) into `figure` (extension .png or .svg chooses the terminal).
std::string estimate_plot_script(const EstimatePlotData& data, const std::string& figure,
                                 const EstimatePlotOptions& options = {});

/// Writes the data files (plot_*.csv) and the script plot.gp into `directory` (created if needed), then runs
/// gnuplot, which writes `figure` (.png or .svg; a relative path is taken from the current directory). Throws
/// std::invalid_argument for another extension and std::runtime_error when a file cannot be written; a missing
/// or failing gnuplot is reported in the result (message), not thrown.
/// With `draw_to`, this run draws into that file instead (a temporary name the caller renames over `figure`
/// when it is complete); plot.gp still names `figure`, so `gnuplot plot.gp` redraws it there.
FigureResult write_estimate_figure(const std::filesystem::path& directory,
                                   const std::filesystem::path& figure, const EstimatePlotData& data,
                                   const EstimatePlotOptions& options = {},
                                   const std::filesystem::path& draw_to = {});

}  // namespace accelid
