// accelid/model/acceleration.hpp: from the equilibrium reading alpha_P to the linear acceleration a, and back.
//
// alpha_P is in the signal's units (rad, deg or arcsec); a in m/s2, mGal (1e-5 m/s2), ug (micro-g,
// 1e-6 g0) or g (g0 = 9.80665 m/s2, the standard gravity). With d = alpha_P - bias (docs/acceleration.md):
//   linear:    d = K a + K2 a^2              K = scale_factor, signal units per acceleration unit;
//                                            K2 = k2, signal units per acceleration unit^2 (0: first order)
//              inverse: a = 2 d / (K + sign(K) sqrt(K^2 + 4 K2 d))   (the root that tends to d / K as K2 -> 0;
//              this form has no cancellation whatever the sign of d; no real root when K^2 + 4 K2 d < 0)
//   pendulum:  d = K atan(a / g)             K = scale_factor, signal units per radian (nominal: the
//                                            unit's 1 / radians_per_unit, e.g. 206264.806 arcsec/rad);
//              inverse: a = g tan(d / K), valid for |d / K| < pi/2 (|alpha_P - bias| < 90 deg); g in m/s2.
// The paper's proportionality a = (alpha_P - alpha_P0) / K_a is the linear model with K2 = 0 and
// bias = alpha_P0; the pendulum is tan(alpha_P - alpha_P0) = a / g (docs/theory.md 4.3).
//
// Uncertainty (first order): with J the derivatives of a with respect to (alpha_P, bias, K, K2),
//   var(a) = (da/dalpha_P)^2 alpha_p_std^2 + J_theta C J_theta^T,
// where C is the 3 x 3 covariance of theta = (bias, scale_factor, k2) from the calibration (zero when the
// model is given by its numbers alone, e.g. --accel-scale). alpha_P's estimate and the calibration are
// independent (different records), so there is no cross term. g is taken as exact.
#pragma once

#include <string_view>

#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

enum class AccelModelKind { kLinear, kPendulum };
enum class AccelUnit { kMetrePerSecond2, kMilliGal, kMicroG, kG };

/// Standard gravity g0, m/s2 (the g of the `g` and `ug` units, and the pendulum's default g).
inline constexpr double kStandardGravity = 9.80665;

/// m/s2 in one unit of `unit`.
double metres_per_second2_per_unit(AccelUnit unit) noexcept;
/// "m/s2" (or "m/s^2"), "mGal", "ug" (or "micro-g"), "g"; throws std::invalid_argument naming `what` and the
/// accepted words.
AccelUnit parse_accel_unit(std::string_view text, std::string_view what = "accel_units");
/// "linear" or "pendulum"; throws std::invalid_argument naming `what`.
AccelModelKind parse_accel_model(std::string_view text, std::string_view what = "accel_model");
std::string_view to_string(AccelUnit unit) noexcept;
std::string_view to_string(AccelModelKind kind) noexcept;

/// One acceleration value and its first-order standard deviation (acceleration units).
struct AccelEstimate {
  double accel = kNaN;
  double accel_std = kNaN;
  bool in_range = true;  ///< false: alpha_P outside the model's range (pendulum >= 90 deg, no real root)
};

/// The acceleration model: construct with designated initialisers, then validate().
struct AccelerationModel {
  AccelModelKind kind = AccelModelKind::kLinear;
  double scale_factor = 1.0;  ///< K (header comment); != 0. Pendulum: NaN = the nominal 1 / radians_per_unit
  double bias = 0.0;  ///< alpha_P at a = 0, signal units
  double k2 = 0.0;  ///< linear only: second-order term, signal units per unit^2
  double g = kStandardGravity;  ///< pendulum only: local gravity, m/s2; > 0
  AccelUnit units = AccelUnit::kMetrePerSecond2;  ///< units of a
  AngleUnit signal_units = AngleUnit::kArcsec;  ///< units of alpha_P, bias, K
  /// Covariance of (bias, scale_factor, k2), from a calibration; zero = the numbers are exact.
  Matrix3 covariance = Matrix3::Zero();

  /// Throws std::invalid_argument naming the field (scale_factor, g, k2, covariance).
  void validate() const;
  /// The pendulum's nominal K resolved; the numbers used by angle() and convert().
  double resolved_scale_factor() const noexcept;

  /// a -> alpha_P (signal units). Throws std::domain_error for a pendulum |a| that is not finite.
  double angle(double accel) const;
  /// alpha_P -> a; throws std::domain_error naming the range when alpha_P is outside it.
  double acceleration(double alpha_p) const;
  /// alpha_P and its std -> a and its std (first order, header comment). Never throws: out of range gives
  /// NaN and in_range = false; a NaN alpha_P (e.g. warm-up) gives NaN with in_range = true.
  AccelEstimate convert(double alpha_p, double alpha_p_std) const noexcept;
  /// The largest |alpha_P - bias| the model accepts (pendulum: 90 deg in signal units; linear: +inf).
  double angle_range() const noexcept;
};

}  // namespace accelid
