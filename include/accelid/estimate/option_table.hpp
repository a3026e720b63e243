// accelid/estimate/option_table.hpp: one descriptor row per field of an Options struct, the single source of
// its name, range, one-line doc and command-line flag.
//
// Each Options struct has a table beside it (kalman_options_table.hpp, sliding_lsq_options_table.hpp, ...),
// the pattern of Scenario's kNumericKeys. Generated from the tables:
//   * validate() (validate_rows below: "<name> = <value> is out of range: <requirement>");
//   * the options of `accelid estimate` (flag, default, range in --help) and the "option of another method"
//     refusal (apps/option_owners.hpp), and the library-field-to-flag translation of its messages;
//   * the Python properties and `_fields` (python/src/estimators.cpp);
//   * the `evaluate --set/--sweep` keys METHOD.NAME (evaluate/sweep.hpp).
// The default of a row is read from a default-constructed struct (OptionRow::get(Options{})), so it cannot
// drift from the struct's member initialiser. Adding an option is adding the member and one row.
//
// Fields that are not numbers or booleans (an enum such as KalmanFilterOptions::model, a nested struct such
// as AdaptiveEkf::Options::fit) have no row: their parsers and checks stay by hand.
//
// "Not given": a noise std (`sigma`, and AdaptiveEkf's noise_std, which Python and evaluate also call sigma)
// is NaN when not given, in every struct; each method documents what it does then (docs/architecture.md,
// "Options").
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>

#include "accelid/model/parameters.hpp"

namespace accelid {

/// A number as the option tables print defaults: the shortest text that reads back ("0.0001", "NaN", "inf").
std::string option_number_text(double value);

/// The requirements of the consistency test's two fields, in every estimator's table (consistency_monitor.hpp).
inline constexpr std::string_view kAlarmRateRequirement =
    "must be 0 (test off) or in (0, 0.5) (the share of rows of a clean record flagged)";
inline constexpr std::string_view kConsistencyWindowRequirement =
    "must be 0 (automatic: one period) or >= 1 (tested samples summed)";
inline constexpr std::string_view kAlarmRateDoc =
    "Consistency test: expected share of rows of a record that fits the model flagged model_mismatch; 0 = "
    "off";
inline constexpr std::string_view kConsistencyWindowDoc =
    "Consistency test window, tested samples; 0 = one period, at most 100";

/// The valid values of a numeric option: an interval (either end open or closed, possibly infinite), plus
/// NaN ("not given") and 0 ("automatic" or "off") when they are valid outside it.
struct OptionRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = true;  ///< true: min itself is not valid (an infinite min is never valid)
  bool max_open = true;  ///< true: max itself is not valid (so an open +inf max means "finite")
  bool nan_ok = false;  ///< NaN is valid (the "not given" value)
  bool zero_ok = false;  ///< 0 is valid even outside [min, max]

  constexpr bool contains(double v) const noexcept {
    if (std::isnan(v)) return nan_ok;
    if (zero_ok && v == 0.0) return true;
    const bool above = min_open ? v > min : v >= min;
    const bool below = max_open ? v < max : v <= max;
    return above && below;
  }
  /// Interval notation for --help and docs: "[0, inf)", "(0, 0.5)", "NaN or (0, inf)", "0 or [16, inf)".
  std::string text() const;
};

/// Common ranges (inf: a closed +inf end, i.e. infinity is a valid "off").
namespace range {
inline constexpr double kInf = std::numeric_limits<double>::infinity();
/// > a, finite.
constexpr OptionRange above(double a) { return {.min = a}; }
/// > a, or +inf.
constexpr OptionRange above_or_inf(double a) { return {.min = a, .max = kInf, .max_open = false}; }
/// >= a, finite.
constexpr OptionRange at_least(double a) { return {.min = a, .min_open = false}; }
/// >= a, or +inf.
constexpr OptionRange at_least_or_inf(double a) {
  return {.min = a, .max = kInf, .min_open = false, .max_open = false};
}
/// Any finite number.
constexpr OptionRange finite() { return {}; }
/// NaN, or > a and finite.
constexpr OptionRange nan_or_above(double a) { return {.min = a, .nan_ok = true}; }
/// An interval with the given ends.
constexpr OptionRange interval(double a, bool a_open, double b, bool b_open) {
  return {.min = a, .max = b, .min_open = a_open, .max_open = b_open};
}
}  // namespace range

/// The kind of member a row describes.
enum class OptionKind { kReal, kInteger, kBool, kCount, kSeed };

/// One field of `Options`: exactly one of real, integer, boolean is set.
template <typename Options>
struct OptionRow {
  std::string_view name{};  ///< snake_case: the member, the Python keyword, the evaluate key after "METHOD."
  double Options::*real = nullptr;
  int Options::*integer = nullptr;
  bool Options::*boolean = nullptr;
  std::size_t Options::*count = nullptr;  ///< a count: a whole number >= range.min
  std::uint64_t Options::*seed = nullptr;  ///< a seed: a whole number >= 0
  OptionRange range{};  ///< ignored for a bool
  std::string_view requirement{};  ///< the message after "is out of range: " (names the range in words)
  std::string_view doc{};  ///< one line for --help, Python and the docs
  /// `accelid estimate` flags, comma-separated (CLI11 spelling): the canonical kebab-case name, then the
  /// aliases that earlier versions spelled; empty: not a flag of `accelid estimate`.
  std::string_view flag{};
  /// Power of the signal unit in the value (0: none, 1: signal units, 2: signal units^2): the CLI's
  /// `--units NAME` converts the value to radians with it.
  int unit_power = 0;
  /// Owning methods, comma-separated, in a table that spans methods (evaluate's MethodOptions); empty in an
  /// estimator's table (its method owns every row).
  std::string_view methods{};

  constexpr OptionKind kind() const noexcept {
    return real != nullptr   ? OptionKind::kReal
        : integer != nullptr ? OptionKind::kInteger
        : boolean != nullptr ? OptionKind::kBool
        : count != nullptr   ? OptionKind::kCount
                             : OptionKind::kSeed;
  }
  constexpr double get(const Options& o) const noexcept {
    if (real != nullptr) return o.*real;
    if (integer != nullptr) return static_cast<double>(o.*integer);
    if (boolean != nullptr) return (o.*boolean) ? 1.0 : 0.0;
    if (count != nullptr) return static_cast<double>(o.*count);
    return static_cast<double>(o.*seed);
  }
  /// Sets the member; an integer, count or seed field takes a whole number (std::invalid_argument naming
  /// the field otherwise), a bool 0 or 1. The range is validate()'s, not checked here.
  void set(Options& o, double value) const {
    if (real != nullptr) {
      o.*real = value;
    } else if (integer != nullptr) {
      require_whole(value, 1e9);
      o.*integer = static_cast<int>(value);
    } else if (count != nullptr) {
      require_whole(value, 1.8e19);
      o.*count = static_cast<std::size_t>(value);
    } else if (seed != nullptr) {
      require_whole(value, 1.8e19);
      o.*seed = static_cast<std::uint64_t>(value);
    } else {
      require_parameter(value == 0.0 || value == 1.0, name, value, "must be 0 or 1 (false or true)");
      o.*boolean = value != 0.0;
    }
  }
  void require_whole(double value, double limit) const {
    if (range.zero_ok && value == 0.0) return;  // "0: off" below a range's least value
    const double low = kind() == OptionKind::kInteger ? -limit : 0.0;
    const double least = std::isfinite(range.min) && range.min >= low ? range.min : low;
    const bool bounded = kind() != OptionKind::kInteger || std::isfinite(range.min);
    require_parameter(std::isfinite(value) && value == std::floor(value) && value >= least && value < limit,
                      name, value,
                      bounded ? "must be a whole number >= " + option_number_text(least)
                              : std::string("must be a whole number"));
  }
  /// The default: the member of a default-constructed Options.
  double default_value() const {
    static const Options defaults{};
    return get(defaults);
  }
  /// The first (canonical) flag, "" if none.
  constexpr std::string_view primary_flag() const noexcept { return flag.substr(0, flag.find(',')); }
};

/// validate() of a table: the first row whose value is outside its range throws std::invalid_argument
/// "<name> = <value> is out of range: <requirement>" (require_parameter). Bools are always valid.
template <typename Options>
void validate_rows(const Options& o, std::span<const OptionRow<Options>> rows) {
  for (const auto& row : rows) {
    if (row.kind() == OptionKind::kBool) continue;
    const double v = row.get(o);
    require_parameter(row.range.contains(v), row.name, v, row.requirement);
  }
}

/// The row named `name` (nullptr if none).
template <typename Options>
const OptionRow<Options>* find_row(std::span<const OptionRow<Options>> rows, std::string_view name) noexcept {
  for (const auto& row : rows) {
    if (row.name == name) return &row;
  }
  return nullptr;
}

}  // namespace accelid
