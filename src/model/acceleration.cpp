#include "accelid/model/acceleration.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

namespace accelid {

double metres_per_second2_per_unit(AccelUnit unit) noexcept {
  switch (unit) {
    case AccelUnit::kMetrePerSecond2: return 1.0;
    case AccelUnit::kMilliGal: return 1e-5;
    case AccelUnit::kMicroG: return 1e-6 * kStandardGravity;
    case AccelUnit::kG: return kStandardGravity;
  }
  return 1.0;
}

AccelUnit parse_accel_unit(std::string_view text, std::string_view what) {
  if (text == "m/s2" || text == "m/s^2") return AccelUnit::kMetrePerSecond2;
  if (text == "mGal") return AccelUnit::kMilliGal;
  if (text == "ug" || text == "micro-g") return AccelUnit::kMicroG;
  if (text == "g") return AccelUnit::kG;
  throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                              "' is not a unit of acceleration: use m/s2, mGal, ug or g");
}

AccelModelKind parse_accel_model(std::string_view text, std::string_view what) {
  if (text == "linear") return AccelModelKind::kLinear;
  if (text == "pendulum") return AccelModelKind::kPendulum;
  throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                              "' is not an acceleration model: use linear or pendulum");
}

std::string_view to_string(AccelUnit unit) noexcept {
  switch (unit) {
    case AccelUnit::kMetrePerSecond2: return "m/s2";
    case AccelUnit::kMilliGal: return "mGal";
    case AccelUnit::kMicroG: return "ug";
    case AccelUnit::kG: return "g";
  }
  return "m/s2";
}

std::string_view to_string(AccelModelKind kind) noexcept {
  return kind == AccelModelKind::kLinear ? "linear" : "pendulum";
}

void AccelerationModel::validate() const {
  if (kind == AccelModelKind::kPendulum) {
    require_parameter(std::isnan(scale_factor) || (std::isfinite(scale_factor) && scale_factor != 0.0),
                      "scale_factor", scale_factor,
                      "must be finite and != 0 (NaN: the nominal 1 rad per rad)");
    require_parameter(std::isfinite(g) && g > 0.0, "g", g, "must be > 0 m/s2");
    require_parameter(k2 == 0.0, "k2", k2, "must be 0 for the pendulum model (second order is linear only)");
  } else {
    require_parameter(std::isfinite(scale_factor) && scale_factor != 0.0, "scale_factor", scale_factor,
                      "must be finite and != 0 (signal units per acceleration unit)");
    require_parameter(std::isfinite(k2), "k2", k2, "must be finite");
  }
  require_parameter(std::isfinite(bias), "bias", bias, "must be finite");
  for (int i = 0; i < 3; ++i) {
    require_parameter(std::isfinite(covariance(i, i)) && covariance(i, i) >= 0.0, "covariance",
                      covariance(i, i), "diagonal must be finite and >= 0");
  }
  require_parameter(
      (covariance - covariance.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * covariance.cwiseAbs().maxCoeff(),
      "covariance", covariance(0, 1), "must be symmetric");
}

double AccelerationModel::resolved_scale_factor() const noexcept {
  if (kind == AccelModelKind::kPendulum && std::isnan(scale_factor))
    return 1.0 / radians_per_unit(signal_units);
  return scale_factor;
}

double AccelerationModel::angle_range() const noexcept {
  if (kind == AccelModelKind::kLinear) return std::numeric_limits<double>::infinity();
  return std::numbers::pi / 2.0 * std::abs(resolved_scale_factor());
}

double AccelerationModel::angle(double accel) const {
  const double k = resolved_scale_factor();
  if (kind == AccelModelKind::kLinear) return bias + (k + k2 * accel) * accel;
  if (!std::isfinite(accel)) throw std::domain_error("pendulum model: the acceleration must be finite");
  return bias + k * std::atan(accel * metres_per_second2_per_unit(units) / g);
}

namespace {

/// The inverse and da/d(alpha_P); NaN outside the range.
struct Inverse {
  double accel;
  double slope;  // da / d(alpha_P) = da / dd
};

Inverse invert(const AccelerationModel& m, double d) noexcept {
  const double k = m.resolved_scale_factor();
  if (m.kind == AccelModelKind::kLinear) {
    if (m.k2 == 0.0) return {d / k, 1.0 / k};
    double discriminant = k * k + 4.0 * m.k2 * d;
    // At the vertex of the parabola (the largest reading the model gives) rounding can push the
    // discriminant a few ulps below 0: that is the vertex, not a reading outside the range.
    const double rounding = 8.0 * std::numeric_limits<double>::epsilon() * (k * k + 4.0 * std::abs(m.k2 * d));
    if (discriminant < 0.0 && discriminant >= -rounding) discriminant = 0.0;
    if (!(discriminant >= 0.0)) return {kNaN, kNaN};
    // Stable root: K and the square root have the same sign, so the denominator never cancels.
    const double a = 2.0 * d / (k + std::copysign(std::sqrt(discriminant), k));
    return {a, 1.0 / (k + 2.0 * m.k2 * a)};
  }
  const double x = d / k;  // radians
  if (!(std::abs(x) < std::numbers::pi / 2.0)) return {kNaN, kNaN};
  const double per_unit = metres_per_second2_per_unit(m.units);
  const double t = std::tan(x);
  // da/dx = g (1 + tan^2 x), in acceleration units.
  return {m.g * t / per_unit, m.g * (1.0 + t * t) / per_unit / k};
}

}  // namespace

double AccelerationModel::acceleration(double alpha_p) const {
  const Inverse inv = invert(*this, alpha_p - bias);
  if (std::isnan(inv.accel) && !std::isnan(alpha_p)) {
    std::ostringstream message;
    message.precision(17);
    message << "alpha_P = " << alpha_p << " " << to_string(signal_units) << " is outside the "
            << to_string(kind) << " model's range: ";
    if (kind == AccelModelKind::kPendulum) {
      message << "|alpha_P - bias| must be < 90 deg (" << angle_range() << " " << to_string(signal_units)
              << ")";
    } else {
      message << "K^2 + 4 K2 (alpha_P - bias) < 0 (no real acceleration gives this reading)";
    }
    throw std::domain_error(message.str());
  }
  return inv.accel;
}

AccelEstimate AccelerationModel::convert(double alpha_p, double alpha_p_std) const noexcept {
  const double d = alpha_p - bias;
  const Inverse inv = invert(*this, d);
  if (std::isnan(inv.accel)) return {kNaN, kNaN, std::isnan(alpha_p)};
  const double k = resolved_scale_factor();
  // d(a)/d(bias, K, K2): bias enters as -d(alpha_P); K and K2 through d = f(a; K, K2) (implicit function).
  RowVector3 j;
  if (kind == AccelModelKind::kLinear) {
    j << -inv.slope, -inv.accel * inv.slope, -inv.accel * inv.accel * inv.slope;
  } else {
    j << -inv.slope, -inv.slope * d / k, 0.0;
  }
  const double variance =
      inv.slope * inv.slope * alpha_p_std * alpha_p_std + (j * covariance * j.transpose())(0, 0);
  return {inv.accel, std::sqrt(variance), true};
}

}  // namespace accelid
