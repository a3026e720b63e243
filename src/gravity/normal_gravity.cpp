#include "accelid/gravity/normal_gravity.hpp"

#include <GeographicLib/NormalGravity.hpp>

#include <cmath>
#include <numbers>

namespace accelid {

const Wgs84& wgs84() noexcept {
  static const Wgs84 constants = [] {
    const GeographicLib::NormalGravity& g = GeographicLib::NormalGravity::WGS84();
    return Wgs84{.a = g.EquatorialRadius(),
                 .f = g.Flattening(),
                 .gm = g.MassConstant(),
                 .omega = g.AngularVelocity(),
                 .gamma_e = g.EquatorialGravity(),
                 .gamma_p = g.PolarGravity()};
  }();
  return constants;
}

double normal_gravity(double lat_deg) noexcept {
  return GeographicLib::NormalGravity::WGS84().SurfaceGravity(lat_deg);
}

double normal_gravity_at_height(double lat_deg, double h) noexcept {
  double gamma_y = 0.0, gamma_z = 0.0;
  GeographicLib::NormalGravity::WGS84().Gravity(lat_deg, h, gamma_y, gamma_z);
  return std::hypot(gamma_y, gamma_z);
}

double free_air_correction(double lat_deg, double h) noexcept {
  return normal_gravity(lat_deg) - normal_gravity_at_height(lat_deg, h);
}

double free_air_second_order(double lat_deg, double h) noexcept {
  const Wgs84& e = wgs84();
  const double b = e.a * (1.0 - e.f);
  const double m = e.omega * e.omega * e.a * e.a * b / e.gm;
  const double s = std::sin(lat_deg * std::numbers::pi / 180.0);
  return normal_gravity(lat_deg) *
      (2.0 / e.a * (1.0 + e.f + m - 2.0 * e.f * s * s) * h - 3.0 / (e.a * e.a) * h * h);
}

EllipsoidRadii ellipsoid_radii(double lat_deg) noexcept {
  const Wgs84& e = wgs84();
  const double e2 = e.f * (2.0 - e.f);
  const double s = std::sin(lat_deg * std::numbers::pi / 180.0);
  const double w = std::sqrt(1.0 - e2 * s * s);
  return {.meridian = e.a * (1.0 - e2) / (w * w * w), .prime_vertical = e.a / w};
}

}  // namespace accelid
