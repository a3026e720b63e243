// accelid/gravity/normal_gravity.hpp: the WGS84 ellipsoid, its normal gravity and the free-air correction.
//
// Every value comes from GeographicLib (Karney), NormalGravity::WGS84() and Geocentric::WGS84():
//   normal gravity on the ellipsoid (Somigliana's closed form, Heiskanen & Moritz 1967, eq. 2-78):
//     gamma0(phi) = (a gamma_e cos^2 phi + b gamma_p sin^2 phi) / sqrt(a^2 cos^2 phi + b^2 sin^2 phi)
//   normal gravity at ellipsoidal height h: GeographicLib's closed form of the Somigliana-Pizzetti field
//     (NormalGravity::Gravity, the magnitude of grad U at (phi, h); exact, no series in h).
//   free-air correction FA(phi, h) = gamma0(phi) - gamma(phi, h), from the two above: exact.
//   second-order free-air correction (Heiskanen & Moritz 1967, eq. 2-124), the series the peers use:
//     FA2(phi, h) = gamma0(phi) [ (2/a)(1 + f + m - 2 f sin^2 phi) h - (3/a^2) h^2 ],   m = w^2 a^2 b / GM
//   It leaves out terms O(f^2 h/a, f h^2/a^2, h^3/a^3): against the exact FA it is off by 0.010 mGal at 1 km and
//   0.070 mGal at 10 km on the equator (gravity_reference_test), which is why the reduction uses the exact one.
//   radii of curvature: M = a(1 - e^2) / W^3 (meridian), N = a / W (prime vertical), W = sqrt(1 - e^2 sin^2 phi).
// Units: degrees (geodetic latitude), metres, m/s2. kMgal converts.
#pragma once

namespace accelid {

/// 1 mGal in m/s2.
inline constexpr double kMgal = 1e-5;

/// WGS84 constants as GeographicLib holds them.
struct Wgs84 {
  double a;  ///< equatorial radius, m
  double f;  ///< flattening
  double gm;  ///< geocentric gravitational constant GM, m^3/s^2
  double omega;  ///< angular velocity of the Earth, rad/s
  double gamma_e;  ///< normal gravity at the equator, m/s2
  double gamma_p;  ///< normal gravity at the poles, m/s2
};
const Wgs84& wgs84() noexcept;

/// Normal gravity on the ellipsoid at geodetic latitude `lat_deg`, m/s2 (NormalGravity::SurfaceGravity).
double normal_gravity(double lat_deg) noexcept;
/// Normal gravity at ellipsoidal height `h` m, m/s2 (NormalGravity::Gravity, exact closed form).
double normal_gravity_at_height(double lat_deg, double h) noexcept;
/// Free-air correction FA(phi, h) = gamma0 - gamma(phi, h), m/s2 (positive above the ellipsoid): added to
/// observed gravity at height h to compare it with gamma0, i.e. anomaly = g - gamma0 + FA = g - gamma(phi, h).
double free_air_correction(double lat_deg, double h) noexcept;
/// The second-order series FA2(phi, h) above, m/s2.
double free_air_second_order(double lat_deg, double h) noexcept;

/// Radii of curvature at `lat_deg`, m.
struct EllipsoidRadii {
  double meridian;  ///< M
  double prime_vertical;  ///< N
};
EllipsoidRadii ellipsoid_radii(double lat_deg) noexcept;

}  // namespace accelid
