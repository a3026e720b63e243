// apps/option_owners.hpp: the option tables on the command line (pipeline/option_flags.hpp has which options
// belong to which --method, and the field-to-flag names): the CLI11 options they make, and the refusal (exit
// 2) of an option that the chosen method or source does not use. A listed flag that the command does not
// define is a programming error (asserted by the CLI tests, which run every row).
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/pipeline/option_flags.hpp"

namespace accelid::cli {

using accelid::estimate_field_flags;
using accelid::FieldFlag;
using accelid::kHandEstimateOptionOwners;
using accelid::OptionOwner;
using accelid::with_flag_names;

inline const std::vector<OptionOwner>& kEstimateOptionOwners = estimate_option_owners();

/// `accelid train`: options of one source of training data ("--scenario" or "--calibration").
inline constexpr OptionOwner kTrainOptionOwners[] = {
    {"--records", "--scenario"},     {"--seed", "--scenario"},          {"--dt", "--calibration"},
    {"--time-col", "--calibration"}, {"--signal-col", "--calibration"},
};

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

/// The CLI11 options of OptionFlags (pipeline/option_flags.hpp).
class TableOptions : public OptionFlags {
 public:
  /// Declares the options on `cmd`, each in the option group its first row was added with ("" = `cmd`),
  /// `groups` by name. Flags in `switches` take no value (present = true). A flag `cmd` already declares
  /// by hand is left to it.
  void declare(CLI::App& cmd, const std::map<std::string, CLI::App*>& groups,
               const std::set<std::string>& switches) const;
};

/// CliError(kExitUsage) for the first option given on `cmd` whose row in `owners` does not list `method`
/// (foreign_option_message). `selector` is the flag that chooses among the owners ("--method "; "" when the
/// owners are flags themselves).
void refuse_foreign_options(const CLI::App& cmd, std::string_view method, std::span<const OptionOwner> owners,
                            std::string_view selector = "--method ");

}  // namespace accelid::cli
