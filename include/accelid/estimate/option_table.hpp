// accelid/estimate/option_table.hpp: one descriptor row per field of an Options struct, the single source of
// its name, range, one-line doc and command-line flag.
//
// Each Options struct has a table beside it (kalman_options_table.hpp, sliding_lsq_options_table.hpp, ...),
// the pattern of Scenario's kNumericKeys. Generated from the tables:
//   * validate() (validate_rows below: "<name> = <value> is out of range: <requirement>");
//   * the options of `accelid estimate` (flag, default, range in --help) and the "option of another method"
//     refusal (pipeline/option_flags.hpp), and the library-field-to-flag translation of its messages;
//   * the Python properties and `_fields` (python/src/estimators.cpp);
//   * the `evaluate --set/--sweep` keys METHOD.NAME (evaluate/sweep.hpp).
// The default of a row is read from a default-constructed struct (OptionRow::get(Options{})), so it cannot
// drift from the struct's member initialiser. Adding an option is adding the member and one row.
//
// An enum-valued field (KalmanFilterOptions::model, every noise_model, ...) is a word row: its value is a
// word of the command line ("white", "series:6"), read and written by the row's two functions. A nested
// Options struct (AdaptiveEkf::Options::fit, WindowFitOptions::search) is a NestedOptions entry: its rows are
// those of its own table, named "fit.NAME" in messages and evaluate keys, and "--fit-NAME" on the command
// line (NestedOptions::flag_of).
//
// "Not given": a noise std (`sigma`, and AdaptiveEkf's noise_std, which Python and evaluate also call sigma)
// is NaN when not given, in every struct; each method documents what it does then (docs/architecture.md,
// "Options").
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <algorithm>
#include <stdexcept>
#include <limits>
#include <span>
#include <string>
#include <string_view>

#include "accelid/estimate/noise_model.hpp"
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
enum class OptionKind { kReal, kInteger, kBool, kCount, kSeed, kWord };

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
  /// A word row (an enum field): the field as its word, and the parser of a word (std::invalid_argument
  /// naming the field for any other text).
  std::string (*word)(const Options&) = nullptr;
  void (*set_word)(Options&, std::string_view) = nullptr;
  /// A word row: its words for --help and the docs ("white | ar1 | auto", "closed | series:N"); when
  /// `closed_words`, these are its only values (the CLI checks them as CLI11 does a set of choices).
  std::string_view words{};
  bool closed_words = false;
  /// A word row's own check for validate() (std::invalid_argument naming the field); none: its word must
  /// read back.
  void (*check)(const Options&) = nullptr;
  /// Why a row of an estimator's table has no flag of `accelid estimate` (empty when it has one).
  std::string_view no_flag{};

  constexpr OptionKind kind() const noexcept {
    return real != nullptr   ? OptionKind::kReal
        : integer != nullptr ? OptionKind::kInteger
        : boolean != nullptr ? OptionKind::kBool
        : count != nullptr   ? OptionKind::kCount
        : seed != nullptr    ? OptionKind::kSeed
                             : OptionKind::kWord;
  }
  /// The value of a numeric row (NaN for a word row: see text()).
  constexpr double get(const Options& o) const noexcept {
    if (real != nullptr) return o.*real;
    if (integer != nullptr) return static_cast<double>(o.*integer);
    if (boolean != nullptr) return (o.*boolean) ? 1.0 : 0.0;
    if (count != nullptr) return static_cast<double>(o.*count);
    if (seed != nullptr) return static_cast<double>(o.*seed);
    return std::numeric_limits<double>::quiet_NaN();
  }
  /// The value as the command line writes it: the word, "true"/"false", or the number.
  std::string text(const Options& o) const {
    if (kind() == OptionKind::kWord) return word(o);
    if (kind() == OptionKind::kBool) return o.*boolean ? "true" : "false";
    return option_number_text(get(o));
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
  /// A word row: parses `text` into the member (std::invalid_argument naming the field otherwise).
  void set(Options& o, std::string_view text) const { set_word(o, text); }
  /// The default: the member of a default-constructed Options.
  double default_value() const {
    static const Options defaults{};
    return get(defaults);
  }
  /// The default as text().
  std::string default_text() const { return text(Options{}); }
  /// The valid values for --help and the docs: the range, "true | false", or the words.
  std::string range_text() const {
    if (kind() == OptionKind::kWord) return std::string(words);
    if (kind() == OptionKind::kBool) return "true | false";
    return range.text();
  }
  /// The first (canonical) flag, "" if none.
  constexpr std::string_view primary_flag() const noexcept { return flag.substr(0, flag.find(',')); }
};

/// validate() of a table: the first row whose value is outside its range throws std::invalid_argument
/// "<name> = <value> is out of range: <requirement>" (require_parameter). Bools are always valid; a word row
/// is valid when its word reads back (an enum value out of its list has none: its parser names the field).
template <typename Options>
void validate_rows(const Options& o, std::span<const OptionRow<Options>> rows) {
  for (const auto& row : rows) {
    if (row.kind() == OptionKind::kBool) continue;
    if (row.kind() == OptionKind::kWord && row.check != nullptr) {
      row.check(o);
      continue;
    }
    if (row.kind() == OptionKind::kWord) {
      Options copy = o;
      row.set_word(copy, row.word(o));
      continue;
    }
    const double v = row.get(o);
    require_parameter(row.range.contains(v), row.name, v, row.requirement);
  }
}

/// A nested Options struct of `Options` (AdaptiveEkf::Options::fit): the member, its table, and how its rows
/// are named outside: "NAME.ROW" in messages and evaluate keys (after "METHOD."), --FLAG_PREFIX-ROW on the
/// command line.
template <typename Options, typename Inner>
struct NestedOptions {
  using outer_type = Options;
  std::string_view name{};  ///< the member: "fit", "search"
  Inner Options::*member = nullptr;
  std::span<const OptionRow<Inner>> rows{};
  /// Rows that are not flags (comma-separated names): those the outer struct overrides or never reads
  /// (why_not_flags; docs/cli.md, "Nested options").
  std::string_view not_flags{};
  std::string_view why_not_flags{};  ///< the reason, one line

  /// "--NAME-ROW" in kebab-case, without repeating NAME when ROW starts with it (search.search_step:
  /// --search-step); "" for a row of not_flags.
  std::string flag_of(const OptionRow<Inner>& row) const {
    for (std::size_t start = 0; start <= not_flags.size();) {
      const std::size_t comma = std::min(not_flags.find(',', start), not_flags.size());
      if (not_flags.substr(start, comma - start) == row.name) return {};
      start = comma + 1;
    }
    std::string base(row.name);
    const std::string lead = std::string(name) + "_";
    if (base.rfind(lead, 0) != 0) base = lead + base;
    std::string out = "--";
    for (const char c : base) out += c == '_' ? '-' : c;
    return out;
  }
  /// "NAME.ROW".
  std::string key_of(const OptionRow<Inner>& row) const {
    return std::string(name) + "." + std::string(row.name);
  }
  /// The nested struct's validate(), its messages naming the field "NAME.ROW" ("fit.search_step = 0 ...").
  void validate(const Options& o) const {
    try {
      (o.*member).validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string(name) + "." + e.what());
    }
  }
};

/// The row every estimator's Options has for its consistency monitor's noise model (noise_model.hpp).
template <typename Options>
constexpr OptionRow<Options> noise_model_row() {
  return {.name = "noise_model",
          .doc =
              "white | ar1 (white plus AR(1) identified from the innovations: the std scaled by its "
              "long-run variance, the tests on the prewhitened innovations) | auto (ar1 while the "
              "innovations' correlation is significant)",
          .flag = "--noise-model",
          .word = [](const Options& o) { return std::string(to_string(o.noise_model)); },
          .set_word = [](Options& o, std::string_view w) { o.noise_model = parse_noise_model(w); },
          .words = "white | ar1 | auto",
          .closed_words = true,
          // to_string names any value: the value must be the one its word reads back as.
          .check =
              [](const Options& o) {
                require_parameter(parse_noise_model(to_string(o.noise_model)) == o.noise_model, "noise_model",
                                  static_cast<double>(o.noise_model), "must be white, ar1 or auto");
              }};
}

/// The rows every estimator's Options has for its consistency test (consistency_monitor.hpp).
template <typename Options>
constexpr OptionRow<Options> alarm_rate_row() {
  return {.name = "alarm_rate",
          .real = &Options::alarm_rate,
          .range = range::interval(0.0, false, 0.5, true),
          .requirement = kAlarmRateRequirement,
          .doc = kAlarmRateDoc,
          .flag = "--alarm-rate"};
}
template <typename Options>
constexpr OptionRow<Options> consistency_window_row(int Options::*member = &Options::consistency_window) {
  return {.name = "consistency_window",
          .integer = member,
          .range = range::at_least(0.0),
          .requirement = kConsistencyWindowRequirement,
          .doc = kConsistencyWindowDoc,
          .flag = "--consistency-window"};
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
