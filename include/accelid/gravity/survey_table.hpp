// accelid/gravity/survey_table.hpp: the tables of a survey line's reduction (docs/gravity.md): the
// navigation and estimate tables read, the estimator's delay and the navigation lag chosen from them, the
// output table (columns, rows in mGal, status words), its resolution statement, and the live (follow) run
// that writes each row once the filter's window after it is in.
//
// Readers take an opened CsvReader and throw CsvError naming the source and line; nothing here prints (a
// warning goes to the caller's listener).
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "accelid/gravity/reduction.hpp"
#include "accelid/gravity/survey_filter.hpp"
#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid {

/// Receives a warning's text ("SOURCE:LINE: ...").
using GravityWarning = std::function<void(const std::string&)>;

/// Warns when the table's last line had no line end.
void warn_if_unterminated(const CsvReader& reader, const GravityWarning& warn);

/// The navigation (t, lat, lon, h [, v_north, v_east]), each row checked where it is read.
NavTrack read_nav_table(CsvReader& reader, const GravityWarning& warn);

/// An estimate table's columns that the reduction reads; accel and accel_std in m/s2.
struct EstimateRows {
  std::vector<double> t, accel, accel_std, t_ref;
  std::vector<char> ok;
  std::vector<std::string> status;  ///< the estimate's own word per row ("ok" when it has no status column)
};

/// Reads t, accel (and accel_std, t_ref, status); `unit` converts accel to m/s2. At least 2 rows.
EstimateRows read_estimate_rows(CsvReader& reader, double unit, const GravityWarning& warn);

/// The table `accelid response` writes (frequency, magnitude) and the delays its first line states.
struct EstimatorResponseTable {
  std::string path;
  std::vector<double> frequency, magnitude;
  double step_delay = std::numeric_limits<double>::quiet_NaN();
  /// The impulse response's centroid (NaN in a table written before the first line stated it).
  double mean_delay = std::numeric_limits<double>::quiet_NaN();
};

/// The step delay from the table's first line (CsvError naming `path` when it is not such a table).
double response_step_delay(const std::string& first_line, const std::string& path);
/// The mean delay (centroid) from the table's first line, NaN when the line does not state it.
double response_mean_delay(const std::string& first_line);
/// The frequency and magnitude rows into `table`.
void read_response_rows(CsvReader& reader, EstimatorResponseTable& table);

/// Unix seconds, or an ISO 8601 UTC time "YYYY-MM-DDTHH:MM:SS[.fff][Z]"; nullopt when it is neither.
std::optional<double> parse_utc_time(const std::string& text);

/// The output row's status: the reduction's, or the estimate's word when the estimate was not ok.
std::string gravity_status_word(GravityStatus s, const std::string& estimate_status);

/// What the resolution statement says.
struct ResolutionFacts {
  std::size_t taps = 1;
  double dt = 0.0, median_speed = 0.0, filter_length = 0.0, cutoff_hz = 0.0;
  std::string mode = "zero-phase";
  double combined_hz = std::numeric_limits<double>::quiet_NaN();  ///< with the estimator's response
};

/// The -6 dB point of the estimator's response and the filter together (NaN without a response table);
/// std::runtime_error naming the table when it cannot be used.
double combined_cutoff(const EstimatorResponseTable& response, const SurveyFilter& filter, double dt);

/// The resolution statement of the output's first line and the summary.
std::string resolution_text(const ResolutionFacts& r, const SurveyFilter& filter, const GravityOptions& o,
                            const std::string& delay_source);

/// The estimator's delay: `given` when set, else the median of t - t_ref over the ok rows, else the response
/// table's step delay, else 0; with the statement of where it came from.
std::pair<double, std::string> estimator_delay(std::optional<double> given, const EstimateRows& est,
                                               const EstimatorResponseTable& response);

/// The navigation lag found from the data (estimate_nav_lag on the rows' reference times t - delay).
double nav_lag_from_data(const NavTrack& nav, const GravityOptions& o, const EstimateRows& est,
                         double max_lag);

/// The output table's columns and a row of it (values in mGal).
const std::vector<std::string>& gravity_output_columns();
void write_gravity_row(CsvWriter& w, const GravityRow& row, const std::string& word);

/// Every output row of a whole-record reduction, in order, with its status word.
void write_gravity_rows(CsvWriter& w, const GravityResult& r, const EstimateRows& est,
                        std::map<std::string, std::size_t>& counts);

/// "N rows (word count, ...); RESOLUTION".
std::string gravity_summary(const std::map<std::string, std::size_t>& counts, std::size_t rows,
                            const std::string& resolution);

/// One row of an estimate table read live (accel, accel_std in m/s2; NaN when absent).
struct EstimateRow {
  double t, accel, accel_std;
  std::string status;
  bool ok;
  double t_ref;
};

/// The live reduction: rows pushed as they are read; the first two give the step (the filter's taps) and,
/// with t_ref, the delay (auto: the first ok row's); then every output row is handed to `row` as soon as the
/// filter's window after it has arrived (the zero-phase filter run causally, delay (n-1)/2 steps).
class FollowingReduction {
 public:
  /// Called once, before the first row, with the resolution statement.
  using Start = std::function<void(const std::string& resolution)>;
  using Row = std::function<void(const GravityRow& row, const std::string& word)>;
  /// `given_delay`: the estimator's delay, or nullopt for auto. `source` names the input in errors.
  FollowingReduction(const NavTrack& nav, GravityOptions options, std::optional<double> given_delay,
                     bool has_t_ref, EstimatorResponseTable response, std::string source, Start start,
                     Row row);
  ~FollowingReduction();
  /// std::invalid_argument from the reduction naming the row (t not increasing ...); std::runtime_error
  /// naming the source when the reduction cannot start.
  void push(const EstimateRow& r);
  /// The last rows. False (nothing written) when fewer than 2 rows came.
  bool finish();
  const std::map<std::string, std::size_t>& counts() const noexcept { return counts_; }
  std::size_t rows() const noexcept { return rows_; }
  const std::string& resolution() const noexcept { return resolution_; }

 private:
  void begin();
  void feed(const EstimateRow& r);
  void write(const GravityRow& row);

  const NavTrack& nav_;
  GravityOptions options_;
  std::optional<double> given_delay_;
  bool has_t_ref_;
  EstimatorResponseTable response_;
  std::string source_;
  Start start_;
  Row row_;
  std::vector<EstimateRow> held_;
  std::unique_ptr<GravityFollower> follower_;
  std::map<std::string, std::size_t> counts_;
  std::map<std::size_t, std::string> words_;  // the estimate's status of rows not yet written
  std::string resolution_;
  std::size_t rows_ = 0;
};

}  // namespace accelid
