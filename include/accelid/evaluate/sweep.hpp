// accelid/evaluate/sweep.hpp: one evaluation setting over a range of values (`--sweep KEY=FROM:TO:STEPS`).
//
// An evaluation is set up by a scenario (simulate/scenario.hpp) and the method options (methods.hpp). Any of
// their numeric settings can be set (`--set KEY=VALUE`) or swept; the keys are
//   * every numeric key of the scenario (Scenario::set_number) (omega0, xi, sigma, amplitude_deg, alpha_p_step, ...);
//   * derived keys, applied to the scenario as it is at that moment:
//       omega0_error   relative error of the assumed w0:  assumed_omega0 = omega0 (1 + value); > -1
//       xi_error       relative error of the assumed xi:  assumed_xi = xi (1 + value); >= -1
//   * method keys: MethodOptions' own fields (method_options_table.hpp: window_periods, kalman_q_r,
//     adaptive_alpha_p_walk, adaline_records, adaline_stride, adaline_epochs, adaline_gamma,
//     adaline_validation, adaline_seed), and every field of every estimator's Options as METHOD.NAME
//     (estimate/option_tables.hpp: adaptive.memory_periods, window_fit.huber_k, adaptive.fit.search_step,
//     ...). The enum fields are word keys, set with text (--set kalman.model=precession,
//     --set lsq.noise_model=ar1; not swept). kalman.q_r, adaptive.alpha_p_walk and adaline.training_gamma are the flat keys kalman_q_r,
//     adaptive_alpha_p_walk and adaline_gamma; the fields the evaluation sets itself (the sigmas, the
//     windows, kalman.a_max, the ADALINE's online gamma and eps) are refused naming what sets them.
// A sweep runs one Monte Carlo (monte_carlo.hpp) per value, FROM, FROM + (TO - FROM)/(STEPS - 1), ..., TO,
// each from scratch (the ADALINE is retrained for each value, on records of that value's scenario), with the
// same seeds for every value, so neighbouring points differ by the setting and not by the noise.
//
// docs/theory.md 3.4 and 5.5 as sweeps, e.g.:
//   --sweep omega0_error=-0.05:0.05:11              bias ~ |eps| A of the non-adaptive methods (3.4)
//   --set omega0_error=-0.02, --set xi_error=-0.5   the "assumed w0 2 % low" / "assumed xi 0.0025" rows of 5.5
//   --sweep window_periods=1:5:5, --sweep sigma=0.1:5:6, --sweep amplitude_deg=0.5:10:5
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "accelid/evaluate/methods.hpp"
#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid {

/// The scenario and the method options of one evaluation.
struct EvaluationSetup {
  Scenario scenario;
  MethodOptions methods;
};

/// Every key set_evaluation_key accepts with a number: numeric scenario keys, derived keys, method keys.
const std::vector<std::string>& numeric_evaluation_keys();
/// The methods a method key configures (a flat key's, or METHOD of METHOD.NAME); empty for a scenario or
/// derived key. `accelid evaluate` refuses a key of no method it runs.
std::vector<Method> evaluation_key_methods(std::string_view key);
/// The METHOD.NAME keys whose value in `o` differs from the default, with the value as text (a number as
/// format_number writes it, a word), for a checkpoint's settings.
std::vector<std::pair<std::string, std::string>> changed_table_keys(const MethodOptions& o);
/// Sets `key` (any scenario key, or a derived/method key) from text; throws std::invalid_argument
/// naming the key (and listing the known keys when it is unknown).
void set_evaluation_key(EvaluationSetup& setup, std::string_view key, std::string_view value);
/// Sets a numeric key (numeric_evaluation_keys()) to `value`.
void set_evaluation_key(EvaluationSetup& setup, std::string_view key, double value);
/// Applies "KEY=VALUE"; `what` (e.g. "--set") names the option in error messages.
void apply_assignment(EvaluationSetup& setup, std::string_view assignment, std::string_view what = "--set");

struct SweepSpec {
  std::string key;  ///< one of numeric_evaluation_keys()
  double from = 0.0;  ///< first value
  double to = 0.0;  ///< last value (equal to `from` when steps == 1)
  int steps = 1;  ///< number of values; >= 1

  /// from, from + (to - from) / (steps - 1), ..., to (the last one exactly `to`).
  std::vector<double> values() const;
};

/// Parses "KEY=FROM:TO:STEPS". Throws std::invalid_argument naming `what`, the text and the faulty part
/// (missing '=', the key, FROM, TO or STEPS). STEPS is an integer in [1, 10000]; STEPS = 1 needs FROM == TO.
SweepSpec parse_sweep(std::string_view text, std::string_view what = "--sweep");

/// Axis label of a swept key, with its unit (e.g. "assumed w0 error (%)").
std::string sweep_axis_label(std::string_view key);
/// Factor from the key's value to the axis of sweep_axis_label (100 for the relative errors, else 1).
double sweep_axis_scale(std::string_view key) noexcept;

struct SweepPoint {
  double value = 0.0;
  MonteCarloResult result;  ///< without curves (keep_curves = false)
};

struct SweepResult {
  SweepSpec spec;
  std::vector<SweepPoint> points;
};

/// Progress over the whole sweep: runs done and the total (STEPS x runs).
using SweepProgress = std::function<void(int done, int total)>;

/// One Monte Carlo per value of `spec` (see the header comment). Throws std::invalid_argument if a value
/// gives an invalid setup (the message names the key and the value). With a context, point k (0-based) of the
/// sweep is context.point + k in its store, and every point's runs go through its executor.
SweepResult run_sweep(const EvaluationSetup& base, const std::vector<Method>& methods, const SweepSpec& spec,
                      const MonteCarloOptions& options, const SweepProgress& progress = {},
                      const CampaignContext& context = {});

}  // namespace accelid
