// apps/option_owners.hpp: which options belong to which --method (or sub-command), so that an option the
// chosen method does not use is refused (exit 2) instead of silently ignored, and so that messages from the
// library, which name its fields (q_r, gate_chi2), name the command-line flag instead.
//
// To add a flag that only some methods use, add one row to kEstimateOptionOwners; a flag not listed is
// used by every method. A listed flag that the command does not define is a programming error (asserted by
// the CLI tests, which run every row).
#pragma once

#include <span>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

namespace accelid::cli {

struct OptionOwner {
  std::string_view flag;
  std::string_view methods;  ///< comma-separated --method values that use it
};

inline constexpr OptionOwner kEstimateOptionOwners[] = {
    {"--omega0", "kalman,lsq,adaptive,window-fit"},  // adaline: w0, xi, equilibrium come from --weights
    {"--xi", "kalman,lsq,adaptive,window-fit"},
    {"--equilibrium", "kalman,lsq,adaptive,window-fit"},
    {"--model", "kalman"},
    {"--phi", "kalman"},
    {"--q-r", "kalman"},
    {"--q-osc", "kalman"},
    {"--gate", "kalman"},
    {"--r0", "kalman"},
    {"--a-max", "kalman"},
    {"--sigma-r0", "kalman"},
    {"--diffuse", "kalman"},
    {"--window", "lsq,adaline,window-fit"},  // adaline: checked against the weights file's K
    {"--window-s", "lsq,window-fit"},
    {"--window-periods", "lsq,window-fit"},
    {"--form", "lsq"},
    {"--gaps", "lsq"},
    {"--smooth", "adaptive"},
    {"--alpha-p-walk", "adaptive"},
    {"--outlier-gate", "adaptive,window-fit"},
    {"--memory", "adaptive"},
    {"--memory-periods", "adaptive"},
    {"--memory-s", "adaptive"},
    {"--change-threshold", "adaptive"},
    {"--change-memory", "adaptive"},
    {"--amplitude-walk-sigma", "adaptive"},
    {"--damping-walk-sigma", "adaptive"},
    {"--startup-check", "adaptive"},
    {"--reacquire-periods", "adaptive"},
    {"--startup-s", "adaptive"},
    {"--hold-amplitude", "adaptive"},
    {"--gate-recovery", "kalman"},
    {"--weights", "adaline"},
    {"--adapt", "adaline"},
    {"--gamma", "adaline"},
    {"--reference-cols", "adaline"},
    {"--sigma", "kalman,lsq,adaline,adaptive"},  // window-fit: the robust scale of its residuals
    {"--iterations", "window-fit"},
    {"--acquisition-iterations", "window-fit"},
    {"--huber-k", "window-fit"},
    {"--hac-lag-periods", "window-fit"},
};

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

inline constexpr FieldFlag kEstimateFieldFlags[] = {
    {"omega0", "--omega0"},
    {"xi", "--xi"},
    {"dt", "--dt"},
    {"sigma", "--sigma"},
    {"noise_std", "--sigma"},
    {"q_r", "--q-r"},
    {"q_osc", "--q-osc"},
    {"gate_chi2", "--gate"},
    {"r0", "--r0"},
    {"a_max", "--a-max"},
    {"sigma_r0", "--sigma-r0"},
    {"alpha_p_walk", "--alpha-p-walk"},
    {"outlier_gate", "--outlier-gate"},
    {"damping_walk_sigma", "--damping-walk-sigma"},
    {"startup_check", "--startup-check"},
    {"reacquire_periods", "--reacquire-periods"},
    {"hold_amplitude", "--hold-amplitude"},
    {"gamma", "--gamma"},
    {"online gamma", "--gamma"},
    {"window", "--window"},
    {"window_s", "--window-s"},
    {"window_periods", "--window-periods"},
    {"iterations", "--iterations"},
    {"acquisition_iterations", "--acquisition-iterations"},
    {"huber_k", "--huber-k"},
    {"hac_lag_periods", "--hac-lag-periods"},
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
    {"records", "--records"},
    {"stride", "--stride"},
    {"window", "--window"},
    {"validation fraction", "--validation-fraction"},
    {"window_periods", "--window-periods"},
};

/// CliError(kExitUsage) for the first option given on `cmd` whose row in `owners` does not list `method`:
/// "--window is an option of --method lsq, adaline; --method kalman does not use it". `selector` is the
/// flag that chooses among the owners ("--method "; "" when the owners are flags themselves).
void refuse_foreign_options(const CLI::App& cmd, std::string_view method, std::span<const OptionOwner> owners,
                            std::string_view selector = "--method ");

/// `message` with a leading "<field> = " replaced by "<flag> = " when `field` is in `fields` (and a
/// "<field>:" prefix likewise); other messages unchanged.
std::string with_flag_names(const std::string& message, std::span<const FieldFlag> fields);

}  // namespace accelid::cli
