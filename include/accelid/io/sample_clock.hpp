// accelid/io/sample_clock.hpp: the time-grid rules of an estimator's input, apart from any file format.
//
// The rules (the same as signal_reader.hpp's for CSV): time is finite and strictly increasing; the sampling
// interval is `dt` if given, else the first time step; a step of m dt (m >= 2, within 1e-3 m dt) is a run of
// m - 1 missing samples, which the caller predicts through (lossless: no output row is invented or dropped);
// more than 1e7 missing samples in one step is a wrong time stamp; any other step is irregular sampling.
// Used by the binary (t, alpha) reader (binary_signal.hpp); the problems are returned as text, so that each
// reader raises its own error type naming its own position (line, row, byte).
#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace accelid {

class SampleClock {
 public:
  /// `dt`: the expected sampling interval (s), or nullopt to take the first time step. Throws
  /// std::invalid_argument naming dt unless it is finite and > 0.
  explicit SampleClock(std::optional<double> dt);

  /// Checks the next time stamp against the previous one and the grid: the number of samples missing before
  /// it, or nullopt if it breaks a rule (problem() says which). On success it becomes the previous one.
  std::optional<std::size_t> advance(double t);
  /// What the last rejected time stamp broke, in words (empty before any).
  const std::string& problem() const noexcept { return problem_; }
  /// The sampling interval once known (given, or after the second time stamp).
  std::optional<double> dt() const noexcept { return dt_; }

 private:
  std::optional<std::size_t> reject(std::string problem);

  std::optional<double> dt_;
  bool dt_given_ = false;  // the message says "check dt", not "give --dt"
  std::optional<double> previous_t_;
  std::string problem_;
};

}  // namespace accelid
