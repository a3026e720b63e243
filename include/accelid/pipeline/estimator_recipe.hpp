// accelid/pipeline/estimator_recipe.hpp: the estimator of one run of the estimate pipeline, made from what its
// user gave (`accelid estimate`'s flags, Python's run_pipeline keywords), in one place for both.
//
// The settings a user gives in several forms, and what "not given" means, per method:
//   * nominal parameters: omega0 and xi as given (kalman, lsq: both required); adaptive, and window-fit
//     without both, take the data's first guess (startup_guess.hpp); adaline the weights file's;
//   * window (lsq, window-fit): samples, seconds or damped periods of the parameters, one of them; not given,
//     2 periods (docs/theory.md 4.2); adaline: the weights file's, which a given window must equal;
//   * sigma: given, the method's noise std; not given, kalman and lsq 1" in the signal units, adaptive 0 (the
//     robust std of its start-up fit's residuals), adaline the weights file's sigma_DK;
//   * alpha_P memory (adaptive): finite, of memory_periods damped periods or memory_s seconds (one of them),
//     or whole (no length); start-up window startup_s seconds, else startup_periods of the first guess;
//   * a signal that is not an angle (signal_units.hpp): the settings in signal units go to radians once the
//     scale is known, and the estimator's rows back to the input's units.
// Every other option is the table field in `settings` (estimate/option_tables.hpp). Errors are
// std::invalid_argument: validate()'s name the field (q_r = -1 ...), the recipe's name the user's settings
// (RecipeNames: the CLI's flags by default), a window given in seconds or periods named by its form.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "accelid/estimate/registry.hpp"
#include "accelid/pipeline/estimate_pipeline.hpp"
#include "accelid/pipeline/run_checks.hpp"
#include "accelid/pipeline/signal_units.hpp"
#include "accelid/pipeline/startup_guess.hpp"

namespace accelid {

/// How the recipe's messages name the user's settings: the CLI's flags by default.
struct RecipeNames {
  std::string method = "--method ", method_end;  ///< around the method's name: "--method lsq", "method 'lsq'"
  std::string omega0 = "--omega0", xi = "--xi", units = "--units";
  std::string window = "--window", window_s = "--window-s", window_periods = "--window-periods";
  std::string memory_periods = "--memory-periods", memory_s = "--memory-s";
};

struct EstimatorRecipe {
  Method method = Method::kKalman;
  std::optional<double> omega0, xi;  ///< rad/s, 1/s; first guesses for adaptive and window-fit
  Equilibrium equilibrium = Equilibrium::kStable;
  std::string units = "arcsec";  ///< rad | deg | arcsec | linear | NAME with signal_scale
  std::optional<double> signal_scale;  ///< radians per NAME (units NAME)
  std::optional<double> sigma;  ///< the noise std, signal units (not given: per method, header)
  EstimatorSettings settings;  ///< every table option; the forms below replace the fields they set
  std::optional<int> window;  ///< samples
  std::optional<double> window_s, window_periods;  ///< seconds; damped periods of the parameters
  std::string memory = "finite";  ///< adaptive: finite | whole
  std::optional<double> memory_periods, memory_s;  ///< adaptive, finite memory: > 0
  std::optional<double> startup_s;  ///< adaptive's start-up window, s
  std::string weights;  ///< adaline: the weights JSON (`accelid train`)
  bool smooth = false;  ///< adaptive: the whole-record smoother
  RecipeNames names;

  /// The recipe that builds `settings` as they are (Python's options object): the method's sigma and window
  /// given as the options' own fields, so that none of the "not given" rules applies.
  static EstimatorRecipe from_settings(Method method, const EstimatorSettings& settings);
  /// The units of the estimator's angle: rad for a signal that is not an angle (it runs in radians).
  AngleUnit angle_units() const;
};

/// The settings of `recipe` for the element `params` (the forms and "not given" rules above applied; adaline's
/// and the start-up window's, which need the weights file or the data, are the factory's). Throws
/// std::invalid_argument for forms given together or a length out of range, naming them.
EstimatorSettings recipe_settings(const EstimatorRecipe& recipe, const OscillatorParameters& params);

/// What a run of the pipeline needs from a recipe: the run checks, the data's first guess (null when the
/// parameters are given), the scale of a signal that is not an angle (null for an angle) and the factory,
/// which builds the estimator once dt is known and tells the run checks what to check (checked_estimator.hpp).
struct RecipeRun {
  std::shared_ptr<RunChecks> checks;
  std::shared_ptr<StartupGuess> startup;
  std::shared_ptr<SignalScale> scale;
  EstimatorFactory factory;
  bool omega0_given = false;
  /// PipelineOptions::prefix: rows held for the first guess (not on a live stream, `follow`, with a given
  /// omega0, whose rows are estimated as they arrive) and for a linear signal's scale.
  std::function<bool(std::span<const double>, double, bool)> held_rows(bool follow) const;
};

/// The run of `recipe`, its run checks reporting to `listener`. The settings' checks that need the data
/// (the parameters, the window in samples) are the factory's. check_signal_units() comes first.
RecipeRun prepare_estimator(const EstimatorRecipe& recipe, RunChecks::Listener listener = {});

}  // namespace accelid
