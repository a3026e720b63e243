// accelid/io/signal_reader.hpp: reads the (t, alpha) stream an estimator consumes, from our CSV.
//
// Checks what the estimators rely on: time is finite and strictly increasing (a repeat or a step back is an
// error naming the line), and the sampling is regular. The sampling interval is `dt` if given, else the
// first time step. A step of m * dt (m >= 2, within the tolerance of sample_clock.hpp: --time-jitter) is a run
// of m - 1 missing samples: `next` reports it in `missing_before` so the caller predicts through them (lossless;
// no output row is invented or dropped), and the actual step in `step`. Any other irregular step is an error
// naming the line. A NaN/empty alpha is a gap, kept.
#pragma once

#include <array>
#include <functional>
#include <istream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "accelid/io/csv_reader.hpp"
#include "accelid/io/sample_clock.hpp"

namespace accelid {

struct SignalSample {
  double t = 0.0;
  double alpha = 0.0;  ///< NaN for a gap
  std::array<double, 3> reference{};  ///< optional reference columns (NaN where absent)
  std::size_t missing_before = 0;  ///< samples missing between the previous row and this one
  /// The actual time since the previous row (s): missing_before + 1 sampling intervals, jitter included;
  /// NaN for the first row.
  double step = std::numeric_limits<double>::quiet_NaN();
  std::size_t line = 0;
};

struct SignalColumns {
  std::string time = "t";
  std::string signal = "alpha";
  /// Optional reference columns (e.g. alpha_p_true, alpha_c_true, alpha_s_true); "" = not wanted.
  std::array<std::string, 3> reference{};
  bool references_required = false;  ///< throw if a named reference column is missing
  /// Leading lines to skip, headerless input, delimiter (csv_reader.hpp). time and signal may be 1-based
  /// column numbers ("3") with or without a header. Headerless with the default names: one column is the
  /// signal on the dt grid (t = k dt, k from 0; dt must be given), two are t, signal, more are an error
  /// naming --time-col/--signal-col; a signal chosen without a time column is on the dt grid too.
  CsvLayout layout{};
};

class SignalReader {
 public:
  /// `dt`: the expected sampling interval (s), or nullopt to take it from the first two rows.
  SignalReader(std::istream& in, std::string source, const SignalColumns& columns, std::optional<double> dt);

  /// Next row; false at the end. Throws CsvError naming the line on a time or format problem.
  bool next(SignalSample& sample);
  /// The sampling interval once known (after two rows, or from the constructor).
  std::optional<double> dt() const noexcept { return clock_.dt(); }
  /// The time-grid rules: set_jitter() before the first row; settled(), grid_dt(), stats() (sample_clock.hpp).
  SampleClock& clock() noexcept { return clock_; }
  const SampleClock& clock() const noexcept { return clock_; }
  bool has_reference(std::size_t i) const noexcept { return reference_slot_[i] >= 0; }
  const std::string& source() const noexcept { return csv_.source(); }
  /// The CSV reader's delimiter and whether it read decimal commas (csv_reader.hpp).
  char delimiter() const noexcept { return csv_.delimiter(); }
  bool decimal_comma() const noexcept { return csv_.decimal_comma(); }
  /// Line number of the last line read (the current row, or the header before any row).
  std::size_t line() const noexcept { return csv_.line(); }
  /// See CsvReader::last_line_unterminated.
  bool last_line_unterminated() const noexcept { return csv_.last_line_unterminated(); }
  /// See CsvReader::set_stop_check: a line cut off by a stopped input is not a row.
  void set_stop_check(std::function<bool()> stopped) { csv_.set_stop_check(std::move(stopped)); }
  bool fragment_dropped() const noexcept { return csv_.fragment_dropped(); }

 private:
  CsvReader csv_;
  SampleClock clock_;  // the time-grid rules, shared with the binary reader
  std::array<int, 3> reference_slot_{-1, -1, -1};  // position among the parsed columns, or -1
  int signal_slot_ = 1;  // 0: no time column (headerless, one column)
  double rows_ = 0.0;  // rows read, for t = k dt without a time column
};

}  // namespace accelid
