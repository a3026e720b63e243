// apps/option_owners.hpp: which options belong to which --method (or sub-command), so that an option the
// chosen method does not use is refused (exit 2) instead of silently ignored, and so that messages from the
// library, which name its fields (q_r, gate_chi2), name the command-line flag instead.
//
// The owners of an option-table flag are the methods whose tables have its row; a flag declared by hand
// that only some methods use is a row of kHandEstimateOptionOwners. A flag in no list is used by every
// method. A listed flag that the command does not define is a programming error (asserted by the CLI
// tests, which run every row).
#pragma once

#include <span>
#include <vector>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>

#include "accelid/estimate/option_table.hpp"
#include "accelid/estimate/option_tables.hpp"
#include "accelid/estimate/registry.hpp"

namespace accelid::cli {

struct OptionOwner {
  std::string_view flag;
  std::string_view methods;  ///< comma-separated --method values that use it
};

/// Flags of `accelid estimate` declared by hand (not fields of an Options struct, or with a meaning of their
/// own on the command line), and the methods that use them beyond those of the tables.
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

namespace detail {
/// Each flag of a comma-separated CLI11 name list ("--gate,--gate-chi2").
inline std::vector<std::string> flags_of(std::string_view names) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < names.size()) {
    const std::size_t comma = std::min(names.find(',', start), names.size());
    out.emplace_back(names.substr(start, comma - start));
    start = comma + 1;
  }
  return out;
}

}  // namespace detail

/// The options of `accelid estimate` that only some methods use: every flag of the option tables
/// (estimate/option_tables.hpp) whose rows are not in every method's table, with the methods whose tables
/// have it, and the flags declared by hand (kHandEstimateOptionOwners). Built once, at start-up.
inline const std::vector<OptionOwner>& estimate_option_owners() {
  static const std::vector<std::string> methods_text = [] {
    std::map<std::string, std::set<Method>> owners;  // primary flag -> methods
    std::vector<std::string> order;
    const auto note = [&](const std::string& flag, Method m) {
      if (owners.find(flag) == owners.end()) order.push_back(flag);
      owners[flag].insert(m);
    };
    for (const OptionOwner& row : kHandEstimateOptionOwners) {
      for (const std::string& m : detail::flags_of(row.methods)) note(std::string(row.flag), parse_method(m));
    }
    visit_option_tables([&](Method m, auto rows) {
      for (const auto& row : rows) {
        if (!row.flag.empty()) note(std::string(row.primary_flag()), m);
      }
    });
    visit_nested_options([&](Method m, const auto& nested) {
      for (const auto& row : nested.rows) {
        if (const std::string flag = nested.flag_of(row); !flag.empty()) note(flag, m);
      }
    });
    std::vector<std::string> out;
    for (const std::string& flag : order) {
      const std::set<Method>& used = owners[flag];
      if (used.size() == all_methods().size()) continue;  // every method: not an owner row
      std::string text;
      for (const Method m : all_methods()) {
        if (used.count(m) != 0) text += (text.empty() ? "" : ",") + std::string(to_string(m));
      }
      out.push_back(flag);
      out.push_back(text);
    }
    return out;
  }();
  static const std::vector<OptionOwner> rows = [] {
    std::vector<OptionOwner> out;
    for (std::size_t i = 0; i + 1 < methods_text.size(); i += 2)
      out.push_back({methods_text[i], methods_text[i + 1]});
    return out;
  }();
  return rows;
}

inline const std::vector<OptionOwner>& kEstimateOptionOwners = estimate_option_owners();

/// `accelid train`: options of one source of training data ("--scenario" or "--calibration").
inline constexpr OptionOwner kTrainOptionOwners[] = {
    {"--records", "--scenario"},     {"--seed", "--scenario"},          {"--dt", "--calibration"},
    {"--time-col", "--calibration"}, {"--signal-col", "--calibration"},
};

/// A library field name (as in "q_r = -1 is out of range") and the flag that sets it.
struct FieldFlag {
  std::string_view field;
  std::string_view flag;
};

/// Library field names and their `accelid estimate` flags: every row of the option tables (its first flag),
/// the nested rows ("fit.search_step" and --fit-search-step), and omega0, xi, dt (OscillatorParameters).
const std::vector<FieldFlag>& estimate_field_flags();

inline constexpr FieldFlag kTrainFieldFlags[] = {
    {"omega0", "--omega0"},
    {"xi", "--xi"},
    {"dt", "--dt"},
    {"gamma", "--gamma"},
    {"eps", "--eps"},
    {"max_epochs", "--max-epochs"},
    {"sigma_dk", "--sigma"},
    {"patience", "--patience"},
    {"reference_variance", "--reference-variance"},
    {"min_relative_improvement", "--min-relative-improvement"},
    {"records", "--records"},
    {"stride", "--stride"},
    {"window", "--window"},
    {"validation fraction", "--validation-fraction"},
    {"window_periods", "--window-periods"},
};

/// `message` with a leading "<field> = " replaced by "<flag> = " when `field` is in `fields` (and a
/// "<field>:" prefix likewise); other messages unchanged.
std::string with_flag_names(const std::string& message, std::span<const FieldFlag> fields);

/// The CLI11 options made from option-table rows: one option per flag, which sets the member of every row
/// (of every method's Options) that has that flag. Its help line is the first row's doc, range and default;
/// a word row's (an enum's) is its doc, its words checked as CLI11's choices when they are closed.
class TableOptions {
 public:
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
  /// Declares the options on `cmd`, each in the option group its first row was added with ("" = `cmd`),
  /// `groups` by name. Flags in `switches` take no value (present = true). A flag `cmd` already declares
  /// by hand is left to it.
  void declare(CLI::App& cmd, const std::map<std::string, CLI::App*>& groups,
               const std::set<std::string>& switches) const;

 private:
  struct Flag {
    std::string names, doc, range, default_text, group, words;
    OptionKind kind = OptionKind::kReal;
    bool closed_words = false;
    std::vector<std::function<void(double)>> setters;
    std::vector<std::function<void(const std::string&)>> word_setters;
  };
  template <typename Options>
  void add_row(const OptionRow<Options>& row, const std::string& names, Options& target,
               std::string_view group) {
    Flag& flag = flag_named(row, names, group);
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
  template <typename Options>
  Flag& flag_named(const OptionRow<Options>& row, const std::string& names, std::string_view group) {
    for (Flag& f : flags_) {
      if (f.names == names) return f;
    }
    Flag f;
    f.names = names;
    f.doc = std::string(row.doc);
    f.kind = row.kind();
    f.range = row.range_text();
    f.default_text = row.default_text();
    f.words = std::string(row.words);
    f.closed_words = row.closed_words;
    f.group = std::string(group);
    flags_.push_back(std::move(f));
    return flags_.back();
  }
  std::vector<Flag> flags_;
};

/// CliError(kExitUsage) for the first option given on `cmd` whose row in `owners` does not list `method`:
/// "--window is an option of --method lsq, adaline; --method kalman does not use it". `selector` is the
/// flag that chooses among the owners ("--method "; "" when the owners are flags themselves).
void refuse_foreign_options(const CLI::App& cmd, std::string_view method, std::span<const OptionOwner> owners,
                            std::string_view selector = "--method ");

}  // namespace accelid::cli
