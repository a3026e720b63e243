// accelid/pipeline/option_flags.hpp: the option tables (estimate/option_tables.hpp) seen from a command
// line: which methods use each flag, which flag sets each library field, and the flags the tables' rows make.
//
// An option that the chosen method does not use is refused instead of silently ignored, and messages of the
// library, which name its fields (q_r, gate_chi2), name the flag instead. The owners of an option-table flag
// are the methods whose tables have its row; a flag that is no row but that only some methods use is a row of
// kHandEstimateOptionOwners. A flag in no list is used by every method. The command-line parser itself
// (CLI11) stays in apps/; OptionFlags only gathers what it declares.
#pragma once

#include <functional>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/estimate/option_table.hpp"

namespace accelid {

struct OptionOwner {
  std::string_view flag;
  std::string_view methods;  ///< comma-separated --method values that use it
};

/// Flags of `accelid estimate` that are not rows of the option tables (not fields of an Options struct, or
/// with a meaning of their own on the command line), and the methods that use them beyond those of the
/// tables.
inline constexpr OptionOwner kHandEstimateOptionOwners[] = {
    {"--omega0", "kalman,lsq,adaptive,window-fit"},  // adaline: w0, xi, equilibrium come from --weights
    {"--xi", "kalman,lsq,adaptive,window-fit"},
    {"--equilibrium", "kalman,lsq,adaptive,window-fit"},
    {"--window-s", "lsq,window-fit"},
    {"--window-periods", "lsq"},  // window-fit: its table's window_periods
    {"--smooth", "adaptive"},
    {"--memory", "adaptive"},
    {"--startup-s", "adaptive"},
    {"--weights", "adaline"},
    {"--adapt", "adaline"},
    {"--reference-cols", "adaline"},
};

/// The options of `accelid estimate` that only some methods use: every flag of the option tables whose rows
/// are not in every method's table, with the methods whose tables have it, and the flags of
/// kHandEstimateOptionOwners. Built once, on the first call.
const std::vector<OptionOwner>& estimate_option_owners();

/// Whether `owner` lists `method` among its methods.
bool owner_lists(const OptionOwner& owner, std::string_view method);

/// "--window is an option of --method lsq, adaline; --method kalman does not use it (remove it)". `selector`
/// is the flag that chooses among the owners ("--method "; "" when the owners are flags themselves).
std::string foreign_option_message(const OptionOwner& owner, std::string_view method,
                                   std::string_view selector);

/// A library field name (as in "q_r = -1 is out of range") and the flag that sets it.
struct FieldFlag {
  std::string_view field;
  std::string_view flag;
};

/// Library field names and their `accelid estimate` flags: every row of the option tables (its first flag),
/// the nested rows ("fit.search_step" and --fit-search-step), and omega0, xi, dt (OscillatorParameters).
const std::vector<FieldFlag>& estimate_field_flags();

/// `message` with a leading "<field> = " replaced by "<flag> = " when `field` is in `fields` (and a
/// "<field>:" prefix likewise); other messages unchanged.
std::string with_flag_names(const std::string& message, std::span<const FieldFlag> fields);

/// Each flag of a comma-separated name list ("--gate,--gate-chi2").
std::vector<std::string> flags_of(std::string_view names);

/// The options made from option-table rows: one per flag, which sets the member of every row (of every
/// method's Options) that has that flag. Its help line is the first row's doc, range and default; a word
/// row's (an enum's) is its doc, its words the choices when they are closed. A command-line parser declares
/// flags().
class OptionFlags {
 public:
  struct Flag {
    std::string names, doc, range, default_text, group, words;
    OptionKind kind = OptionKind::kReal;
    bool closed_words = false;
    std::vector<std::function<void(double)>> setters;
    std::vector<std::function<void(const std::string&)>> word_setters;
  };

  /// Adds the rows of `rows` that have a flag not in `by_hand`, setting the members of `target` (which must
  /// outlive the parse).
  template <typename Options>
  void add(std::span<const OptionRow<Options>> rows, Options& target, const std::set<std::string>& by_hand,
           std::string_view group = "") {
    for (const auto& row : rows) {
      if (row.flag.empty() || by_hand.count(std::string(row.primary_flag())) != 0) continue;
      add_row(row, std::string(row.flag), target, group);
    }
  }
  /// Adds the rows of a nested struct as --NESTED-NAME (NestedOptions::flag_of), setting target.*member.
  template <typename Options, typename Inner>
  void add(const NestedOptions<Options, Inner>& nested, Options& target, std::string_view group) {
    for (const auto& row : nested.rows) {
      if (const std::string flag = nested.flag_of(row); !flag.empty())
        add_row(row, flag, target.*nested.member, group);
    }
  }
  /// The flags in the order they were first added.
  const std::vector<Flag>& flags() const { return flags_; }
  /// The words of a closed word flag ("white | ar1" -> white, ar1).
  static std::vector<std::string> words_of(const Flag& flag);

 private:
  template <typename Options>
  void add_row(const OptionRow<Options>& row, const std::string& names, Options& target,
               std::string_view group) {
    Flag& flag = flag_named({.names = names,
                             .doc = std::string(row.doc),
                             .range = row.range_text(),
                             .default_text = row.default_text(),
                             .group = std::string(group),
                             .words = std::string(row.words),
                             .kind = row.kind(),
                             .closed_words = row.closed_words,
                             .setters = {},
                             .word_setters = {}});
    // A value the row refuses as it is set (not a whole number, not a word) is named by the flag typed.
    const auto named = [field = std::string(row.name),
                        primary = names.substr(0, names.find(','))](auto&& set) {
      try {
        set();
      } catch (const std::invalid_argument& e) {
        const FieldFlag ff{field, primary};
        throw std::invalid_argument(with_flag_names(e.what(), std::span<const FieldFlag>(&ff, 1)));
      }
    };
    if (row.kind() == OptionKind::kWord) {
      flag.word_setters.push_back([&target, row, named](const std::string& w) {
        named([&] { row.set(target, std::string_view(w)); });
      });
    } else {
      flag.setters.push_back([&target, row, named](double v) { named([&] { row.set(target, v); }); });
    }
  }
  /// The flag named `first.names`, or `first` added as a new flag.
  Flag& flag_named(Flag first);
  std::vector<Flag> flags_;
};

}  // namespace accelid
