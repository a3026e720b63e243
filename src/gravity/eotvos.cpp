#include "accelid/gravity/eotvos.hpp"

#include <cmath>
#include <numbers>

#include "accelid/gravity/normal_gravity.hpp"

namespace accelid {

double eotvos(double lat_deg, double h, double v_north, double v_east) noexcept {
  const double phi = lat_deg * std::numbers::pi / 180.0;
  const EllipsoidRadii r = ellipsoid_radii(lat_deg);
  return 2.0 * wgs84().omega * v_east * std::cos(phi) + v_east * v_east / (r.prime_vertical + h) +
      v_north * v_north / (r.meridian + h);
}

double eotvos_harlan(double lat_deg, double h, double speed, double heading_deg) noexcept {
  const Wgs84& e = wgs84();
  const double phi = lat_deg * std::numbers::pi / 180.0;
  const double alpha = heading_deg * std::numbers::pi / 180.0;
  const double c = std::cos(phi), s = std::sin(alpha);
  return speed * speed / e.a * (1.0 - h / e.a - e.f * (1.0 - c * c * (3.0 - 2.0 * s * s))) +
      2.0 * e.omega * speed * c * s;
}

}  // namespace accelid
