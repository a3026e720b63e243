// accelid/calibrate/calibration.hpp: scale factor, bias (and K2) of the acceleration model from a
// multi-position calibration record (docs/acceleration.md, "Calibration").
//
// The record holds t, alpha and the known input a of each row. A position is a run of rows with the same
// known input and regular sampling; it ends where the input changes or where the time step is not dt
// (a time jump). Per position:
//   1. the first `settle` seconds are skipped (the table moving, the element being released);
//   2. a fresh estimator of `method` runs over the rest (kalman: diffuse prior, Q = 0, so its final
//      alpha_P is the batch least-squares estimate of the whole position; lsq: one window spanning the
//      position; adaptive: the self-calibrating EKF), and its LAST output is the position's alpha_P with
//      the estimator's own alpha_p_std. The last output is used, not an average of outputs: successive
//      outputs of a filter are strongly correlated, so averaging them would not shrink the error while a
//      naive std of the mean would;
//   3. the position is "settled" when that output has status ok (or gap/outlier at the last sample),
//      finite alpha_P and std, and the position spans at least `min_periods` damped periods after the
//      settle time; otherwise the calibration fails naming the position.
// Fit (weighted least squares, QR of the whitened design matrix, no explicit inverse):
//   linear:   alpha_P,i = bias + K a_i (+ K2 a_i^2 with second_order)
//   pendulum: alpha_P,i = bias + K atan(a_i / g)
// with weights 1 / alpha_p_std_i^2. Cov(theta) = (R^T R)^-1 by triangular solves (R from the QR).
// Goodness of fit (docs/acceleration.md): each position's studentised residual
//   w_i = r_i / (s_i sqrt(1 - h_ii)),   h_ii the leverage,
// is N(0, 1) for a correct model and correct stds. A position is flagged when |w_i| exceeds
// z = Phi^-1(1 - false_alarm / (2 n)) (Bonferroni over the n positions: a correct calibration flags any
// position with probability <= false_alarm). Flagged positions are removed one at a time, largest |w|
// first, and the fit repeated (iterated data snooping), so one bad position does not drag the others over
// the threshold. The remaining positions' chi^2 = sum (r_i / s_i)^2 is tested against chi^2(n_used - p)
// at the same false-alarm rate (the stds or the model are wrong when it fails). status is "ok" only when
// nothing is flagged and the chi^2 test passes.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/model/acceleration.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

/// Bad calibration data (a position that does not settle, too few positions, a NaN known input, time not
/// increasing); what() names the position or the line.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One input row.
struct CalibrationSample {
  double t = kNaN;
  double alpha = kNaN;  ///< signal units; NaN = gap
  double known = kNaN;  ///< the known acceleration, acceleration units
  std::size_t line = 0;  ///< the row's line in the file (messages); 0 = row index + 1
};

enum class CalibrationMethod { kKalman, kLsq, kAdaptive };
CalibrationMethod parse_calibration_method(std::string_view text, std::string_view what = "method");
std::string_view to_string(CalibrationMethod method) noexcept;

struct CalibrationOptions {
  CalibrationMethod method = CalibrationMethod::kKalman;
  double omega0 = kNaN;  ///< rad/s (adaptive: first guess); > 0
  double xi = kNaN;  ///< 1/s (adaptive: first guess); >= 0
  double dt = kNaN;  ///< s; NaN = the record's first time step
  Equilibrium equilibrium = Equilibrium::kStable;
  AngleUnit signal_units = AngleUnit::kArcsec;
  double sigma = kNaN;  ///< sensor noise std, signal units; NaN: 1 arcsec (kalman, lsq), estimated (adaptive)
  double settle = 0.0;  ///< s skipped at the start of each position; >= 0
  double min_periods = 1.0;  ///< damped periods a position needs after `settle`; > 0
  AccelModelKind model = AccelModelKind::kLinear;
  AccelUnit units = AccelUnit::kMetrePerSecond2;
  double g = kStandardGravity;  ///< pendulum: m/s2
  bool second_order = false;  ///< linear only: fit K2 too
  double false_alarm = 0.01;  ///< per calibration, for the flags and for the chi^2 test; in (0, 0.5)

  /// Throws std::invalid_argument naming the field.
  void validate() const;
  int parameter_count() const noexcept { return second_order ? 3 : 2; }
};

struct PositionResult {
  std::size_t index = 0;
  std::size_t first_line = 0, last_line = 0;
  double t_start = kNaN, t_end = kNaN;
  std::size_t samples = 0;  ///< rows used (after `settle`)
  double known = kNaN;  ///< acceleration units
  double alpha_p = kNaN;  ///< signal units
  double alpha_p_std = kNaN;
  Status status = Status::kOk;  ///< of the estimator's last output
  double fitted = kNaN;  ///< the fitted model's alpha_P at `known`
  double residual = kNaN;  ///< alpha_p - fitted
  double normalised_residual = kNaN;  ///< studentised (used) or prediction residual / its std (flagged)
  bool flagged = false;  ///< left out of the fit: residual too large
};

struct CalibrationResult {
  AccelerationModel model;  ///< the fitted model with the covariance of (bias, scale_factor, k2)
  std::vector<PositionResult> positions;
  double chi2 = kNaN;  ///< over the positions used
  int dof = 0;  ///< positions used - parameters
  double p_value = kNaN;  ///< P(chi^2(dof) >= chi2)
  double chi2_threshold = kNaN;  ///< chi^2(dof) quantile at 1 - false_alarm
  double flag_threshold = kNaN;  ///< |w| above this flags a position
  std::string status;  ///< "ok", "positions_flagged" or "fit_rejected"
  std::size_t flagged_count() const noexcept;
};

/// The whole procedure of the header comment. Throws std::invalid_argument for bad options and
/// CalibrationError for bad data.
CalibrationResult calibrate(const std::vector<CalibrationSample>& rows, const CalibrationOptions& options);

/// Step "Fit" alone, on positions whose known, alpha_p and alpha_p_std are filled in (for tests and for
/// alpha_P values obtained elsewhere).
CalibrationResult fit_positions(std::vector<PositionResult> positions, const CalibrationOptions& options);

/// Quantiles used by the goodness-of-fit test (exposed so tests derive their bounds the same way).
double normal_quantile(double p);
double chi_square_quantile(double p, double dof);

}  // namespace accelid
