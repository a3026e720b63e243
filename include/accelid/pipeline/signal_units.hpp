// accelid/pipeline/signal_units.hpp: a signal in units that are not an angle (`--units NAME --signal-scale S`,
// or `--units linear` of unknown scale), for the estimate pipeline: the refused combinations, the options
// converted to radians, the scale of a linear signal taken from its first rows (a swing of 1e-3 rad, where
// sin(a) = a to 2e-7) and the estimator wrapped back into the input's units (scaled_estimator.hpp).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "accelid/estimate/estimator.hpp"
#include "accelid/estimate/registry.hpp"
#include "accelid/pipeline/run_checks.hpp"
#include "accelid/pipeline/startup_guess.hpp"

namespace accelid {

/// rad, deg or arcsec.
bool is_angle_unit(std::string_view units);

/// What the caller's user calls the three settings in messages (the CLI's flags by default).
struct SignalUnitNames {
  std::string units = "--units", signal_scale = "--signal-scale", sigma = "--sigma";
};

/// Refuses (std::invalid_argument naming the settings) a scale for an angle unit, a unit that is not an angle
/// without a scale (or, for linear, with one), a scale <= 0, a non-angle signal without sigma (not for the
/// adaptive method, which estimates it) and the ADALINE (trained for an angle unit).
void check_signal_units(const std::string& units, std::optional<double> signal_scale, bool sigma_given,
                        std::string_view method, const SignalUnitNames& names = {});

/// The radians per unit that make the record's swing 1e-3 rad: 1e-3 over the RMS of `alpha` about its mean
/// times sqrt(2) (a sinusoid's amplitude); 1 without two finite samples or a spread.
double linear_signal_scale(std::span<const double> alpha);

/// Every option of every method in signal units (unit_power of its table row, option_tables.hpp) multiplied
/// by radians_per_unit^unit_power.
void scale_signal_options(EstimatorSettings& settings, double radians_per_unit);

/// The scale of a signal that is not an angle: given, or (linear) taken from the first rows.
class SignalScale {
 public:
  SignalScale(std::string units, std::optional<double> radians_per_unit);
  bool linear() const noexcept { return units_ == "linear"; }
  /// Linear: the scale from the rows held before the estimator is built.
  void take_from(std::span<const double> alpha);
  /// Before the estimator is built: the scale (1 when no row was seen), told to `checks`.
  double settle(RunChecks& checks);
  /// `inner` (built in radians) wrapped back into the input's units; the units note to `checks`.
  std::unique_ptr<Estimator> wrap(std::unique_ptr<Estimator> inner, RunChecks& checks) const;

 private:
  std::string units_;
  double scale_ = 0.0;  // radians per unit; 0: not known yet
};

/// The pipeline's prefix hook (PipelineOptions::prefix): rows are held for the start-up's first guess when
/// `hold_for_startup`, and for a linear signal's scale (up to 1024 samples); empty when neither needs them.
std::function<bool(std::span<const double>, double, bool)> held_rows_prefix(
    std::shared_ptr<StartupGuess> startup, bool hold_for_startup, std::shared_ptr<SignalScale> scale);

}  // namespace accelid
