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
// The library does not print; gnuplot is run as for the evaluation figures (figures.hpp).
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <istream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/evaluate/figures.hpp"
#include "accelid/io/binary_signal.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

/// Status codes 0..6 as written by `estimate` (types.hpp; code 6 is model_mismatch).
inline constexpr int kStatusCodeCount = kStatusCount;  // the words are types.hpp's to_string(Status)
/// The CSV word of a status code; "" when the code is not one of 0..6.
std::string_view status_word(int code) noexcept;
/// The code of a status word; -1 when it is none.
int status_code(std::string_view word) noexcept;

/// A table of named float64 columns held in memory, column by column (status as its code).
struct EstimateTable {
  std::string source;
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;

  /// The column called `name`, or nullptr.
  const std::vector<double>* find(std::string_view name) const noexcept;
  std::size_t rows() const noexcept { return columns.empty() ? 0 : columns.front().size(); }
};

/// Reads the CSV output of `accelid estimate`. `t`, `alpha_p` and `status` are required (CsvError naming the
/// missing column and listing those present); every other numeric column is kept; an unknown status word is a
/// CsvError naming the line.
EstimateTable read_estimate_csv(std::istream& in, const std::string& source);
/// Reads a binary output of `estimate` (.npy or raw float64) whose columns are `names` (their count must be the
/// .npy's, and for raw data gives the row length); then the same requirements as the CSV, and every status
/// value must be an integer code 0..6 (BinaryFormatError naming the row otherwise: a wrong layout shows here).
EstimateTable read_estimate_binary(std::istream& in, const std::string& source, BinaryLayout layout,
                                   const std::vector<std::string>& names);

/// The measured record an estimate was made from: its time and signal columns, and alpha_p_true when present.
struct PlotRecord {
  std::vector<double> t, alpha, alpha_p_true;  ///< alpha_p_true empty when the column is absent
};
/// Reads a CSV record (`accelid simulate` output or any CSV with the two columns); CsvError names a missing one.
PlotRecord read_plot_record(std::istream& in, const std::string& source, const std::string& time_column = "t",
                            const std::string& signal_column = "alpha");

/// A line as drawn: points in time order (NaN y breaks the line).
struct DecimatedSeries {
  std::vector<double> x, y;
};
/// A band as drawn: per point, the lower and upper edge.
struct DecimatedBand {
  std::vector<double> x, lo, hi;
};

/// Min/max decimation of (x, y) over [x_begin, x_end] split into `buckets` equal time buckets: each bucket
/// with finite values keeps its smallest and its largest (both, in time order; one when they are the same
/// point), a bucket whose values are all NaN keeps one NaN point. Points outside [x_begin, x_end] fall into the
/// end buckets. With at most 2 * buckets points the series is returned unchanged. x must not decrease.
DecimatedSeries decimate_min_max(std::span<const double> x, std::span<const double> y, double x_begin,
                                 double x_end, std::size_t buckets);
/// The same for a band: per bucket the smallest lower edge and the largest upper edge at the bucket's mean x
/// (rows where either edge is NaN are skipped; a bucket without a finite pair keeps one NaN point).
DecimatedBand decimate_band(std::span<const double> x, std::span<const double> lo, std::span<const double> hi,
                            double x_begin, double x_end, std::size_t buckets);

/// Rows of one status from `begin` to `end` (the times of the first and the last row).
struct StatusInterval {
  double begin = 0.0, end = 0.0;
  int code = 0;
};
/// The intervals of each status code (0..6), sorted by code then time; rows of one code less than
/// `merge_gap` apart (one pixel column) join one interval. `codes` are the status codes of rows at times `t`.
std::vector<StatusInterval> status_intervals(std::span<const double> t, std::span<const double> codes,
                                             double merge_gap);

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
