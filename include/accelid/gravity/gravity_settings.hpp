// accelid/gravity/gravity_settings.hpp: the reduction's settings as a user gives them (filter, resolution,
// tide, differentiator; the names in messages are the flags of `accelid gravity`), and the estimate read row
// by row for the live reduction (FollowingReduction).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "accelid/gravity/differentiator.hpp"
#include "accelid/gravity/reduction.hpp"
#include "accelid/gravity/survey_table.hpp"
#include "accelid/io/csv_reader.hpp"

namespace accelid {

struct GravitySettings {
  std::string filter = "blackman:240";  ///< blackman:S | gaussian:S | none (parse_survey_filter)
  std::optional<double> resolution;  ///< half-wavelength resolution, m: replaces `filter` (apply_resolution)
  std::string tide = "none";  ///< none | longman (needs t0)
  std::string t0;  ///< UTC time of t = 0: Unix seconds or YYYY-MM-DDTHH:MM:SS[.fff][Z]; "" = not given
  int diff_degree = DifferentiatorOptions{}.degree;
  int diff_half_width = DifferentiatorOptions{}.half_width;
};

/// "auto" (nullopt) or a finite number; std::invalid_argument "<flag> '<text>': give auto or <seconds>".
std::optional<double> seconds_or_auto(const std::string& text, std::string_view flag,
                                      std::string_view seconds = "a number of seconds");

/// The options every mode of the reduction shares (the filter before apply_resolution). std::invalid_argument
/// naming the flag for a bad setting.
GravityOptions gravity_options(const GravitySettings& settings);

/// std::runtime_error naming `source` when `nav` has fewer rows than the differentiator's window.
void require_nav_rows(const NavTrack& nav, const GravityOptions& options, const std::string& source);

/// With a resolution: the Blackman filter of that resolution at the track's median speed.
void apply_resolution(const GravitySettings& settings, const NavTrack& nav, GravityOptions& options);

/// The rows of an estimate CSV (t, accel [, accel_std, status, t_ref]) one by one, accel and accel_std in
/// m/s^2. CsvError naming the source and line: no accel column, a t that is empty or not finite.
class EstimateRowStream {
 public:
  /// `unit`: metres per second squared per unit of the file's accel.
  EstimateRowStream(CsvReader& reader, double unit);
  /// The next row, or false at the end.
  bool next(EstimateRow& row);
  bool has_t_ref() const noexcept { return t_ref_ >= 0; }

 private:
  CsvReader& reader_;
  double unit_;
  int std_col_ = -1, status_ = -1, t_ref_ = -1;
  std::size_t std_index_ = 0, t_ref_index_ = 0;
};

}  // namespace accelid
