// accelid/io/sample_clock.hpp: the time-grid rules of an estimator's input, apart from any file format
// (docs/time-stamps.md).
//
// The rules (the same for CSV, signal_reader.hpp, and binary (t, alpha), binary_signal.hpp): time is finite and
// strictly increasing; a step is m grid intervals (m >= 1) plus a deviation of at most the tolerance; a step of
// m intervals (m >= 2) is a run of m - 1 missing samples, which the caller predicts through (lossless: no
// output row is invented or dropped); more than 1e7 missing samples in one step is a wrong time stamp; any
// other step is irregular sampling, an error.
//
// Jitter and drift (`jitter` = F, the `--time-jitter` option, a fraction of dt):
//   * F > 0 (default kDefaultTimeJitter): a real logger's time stamps jitter by a few % of dt and its rate drifts
//     slowly. A step is accepted when |step - m h| <= max(F, 1e-3 m) h, with h the grid interval followed from the
//     data: h = (t_k - t_j) / (n_k - n_j) over the last kClockWindow stamps (n = grid index, gaps counted), so the
//     stamps' errors telescope (the std of h is sqrt(2) s dt / kClockWindow for a stamp jitter of std s dt) and a
//     slow drift of the rate is followed. F < 0.5 keeps m unambiguous. Why 0.25: a step's deviation is the
//     difference of two stamp errors, std sqrt(2) s; at s = 3 % the tolerance is 5.9 std (a false refusal per
//     ~3e8 steps), at s = 4 % 4.4 std; a logger that changes rate by a quarter of dt or more is still refused.
//   * F = 0: the strict rule of a regular grid: h is fixed (dt given, or the first step) and a step must be within
//     1e-3 m h of m h.
// The nominal interval dt() is what estimators on a regular grid are built with: the dt given; with F = 0 the
// first step; with F > 0 and no dt given, the mean m = (t_k - t_0) / n_k once kClockWindow steps are seen
// (settled()), or at the end of a shorter record: the first step itself when it agrees with m to 1e-9 (a regular
// grid written in decimals, so a regular file gives the same dt as with F = 0), else the value with the fewest
// significant digits (up to 4: a logger's nominal 10 Hz, 100 Hz ...) within 3 std of m (std = the steps' rms
// deviation h / n_k), else m. Why: the estimators on the nominal grid take a dt error as a w0 error, and m alone
// is off by ~sqrt(2) s dt / 64 (5e-4 at s = 3 %), which biases them measurably.
// The problems are returned as text, so that each reader raises its own error type naming its own position
// (line, row, byte).
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>

namespace accelid {

/// The default `--time-jitter`: a step may deviate from a whole number of grid intervals by a quarter of one.
inline constexpr double kDefaultTimeJitter = 0.25;
/// The strict rule's tolerance (F = 0), relative to the step: the decimal rounding of a regular grid's stamps.
inline constexpr double kStrictTimeTolerance = 1e-3;
/// Stamps over which the grid interval is followed (and the nominal dt estimated when not given).
inline constexpr std::size_t kClockWindow = 64;

/// The sampling interval an estimator with a timed step should be given for a row `step` s after the previous
/// one with `missing_before` samples missing between (the step split evenly), or NaN when that agrees with
/// `nominal_dt` to 1e-9 (the rounding of a regular grid's decimal stamps: the estimator's nominal step), or when
/// `step` is NaN (the first row).
inline double timed_interval(double step, std::size_t missing_before, double nominal_dt) noexcept {
  const double h = step / static_cast<double>(missing_before + 1);
  const double off = h - nominal_dt;
  return off > 1e-9 * nominal_dt || off < -1e-9 * nominal_dt ? h : std::numeric_limits<double>::quiet_NaN();
}

/// How far the accepted time stamps were from a regular grid, in fractions of the grid interval.
struct TimeJitterStats {
  std::size_t steps = 0;  ///< accepted steps
  std::size_t beyond_strict = 0;  ///< steps whose deviation exceeds the strict rule's 1e-3 m
  double max_deviation = 0.0;  ///< the largest |step - m h| / h
  double sum_squares = 0.0;  ///< sum of (step - m h)^2 / h^2
  double max_drift = 0.0;  ///< the largest |h / dt() - 1| once dt() is settled
  double rms() const noexcept;
};

class SampleClock {
 public:
  /// `dt`: the expected sampling interval (s), or nullopt to take it from the stamps; `jitter`: the tolerance F
  /// (file comment). Throws std::invalid_argument naming dt unless it is finite and > 0, or naming time_jitter
  /// unless 0 <= F < 0.5.
  explicit SampleClock(std::optional<double> dt, double jitter = kDefaultTimeJitter);

  /// Sets the tolerance F before the first time stamp (asserted); same range check as the constructor.
  void set_jitter(double jitter);
  double jitter() const noexcept { return jitter_; }

  /// Checks the next time stamp against the previous one and the grid: the number of samples missing before
  /// it, or nullopt if it breaks a rule (problem() says which). On success it becomes the previous one.
  std::optional<std::size_t> advance(double t);
  /// What the last rejected time stamp broke, in words (empty before any).
  const std::string& problem() const noexcept { return problem_; }
  /// The nominal sampling interval once known (given, or after the second time stamp; see settled()).
  std::optional<double> dt() const noexcept { return dt_; }
  /// True once dt() no longer changes: given, F = 0 after the first step, else after kClockWindow steps.
  bool settled() const noexcept { return settled_; }
  /// The grid interval h the last stamp was checked against and is followed (NaN before the second stamp).
  double grid_dt() const noexcept { return grid_dt_; }
  /// The last accepted step t_k - t_{k-1} (s); NaN after the first stamp.
  double step() const noexcept { return step_; }
  const TimeJitterStats& stats() const noexcept { return stats_; }

 private:
  std::optional<std::size_t> reject(std::string problem);
  void follow(double t);  // updates h, the nominal dt and the statistics from an accepted stamp

  std::optional<double> dt_;
  bool dt_given_ = false;  // the message says "check dt", not "give --dt"
  bool settled_ = false;
  double jitter_ = kDefaultTimeJitter;
  double grid_dt_;
  double step_;
  double first_step_;
  double first_t_ = 0.0;
  std::optional<double> previous_t_;
  double grid_index_ = 0.0;  // n of the previous stamp (gaps counted)
  // The last kClockWindow stamps and their grid indices, a ring (fixed size: no allocation per stamp).
  std::array<double, kClockWindow> ring_t_{}, ring_n_{};
  std::size_t ring_next_ = 0, ring_size_ = 0;
  TimeJitterStats stats_;
  std::string problem_;
};

}  // namespace accelid
