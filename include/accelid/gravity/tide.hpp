// accelid/gravity/tide.hpp: the solid-Earth tide correction of Longman (1959).
//
// Longman, I. M. (1959), Formulas for computing the tidal accelerations due to the moon and the sun,
// J. Geophys. Res. 64(12), 2351-2355. With T the Julian centuries since 1899-12-31 12:00 UT, the mean
// longitudes of the moon s, of lunar perigee p, of the sun h, of the moon's ascending node N and of solar
// perigee p1 (his eqs. 10-14 with the eccentricity e1 of the Earth's orbit), the inclination I of the moon's
// orbit to the equator and the angles nu, xi, sigma, l, chi, chi1, l1 (his eqs. 15-26), the zenith distances
// of moon and sun are
//   cos(theta)  = sin(phi) sin(I) sin(l) + cos(phi) (cos^2(I/2) cos(l - chi) + sin^2(I/2) cos(l + chi))
//   cos(theta1) = sin(phi) sin(omega) sin(l1) + cos(phi) (cos^2(omega/2) cos(l1 - chi1)
//                 + sin^2(omega/2) cos(l1 + chi1))
// and the upward tidal accelerations (his eqs. 1 and 2, r the distance to the Earth's centre, d and D those of
// the moon and sun)
//   g_m = mu M r / d^3 (3 cos^2 theta - 1) + 3/2 mu M r^2 / d^4 (5 cos^3 theta - 3 cos theta)
//   g_s = mu S r / D^3 (3 cos^2 theta1 - 1)
// The correction is 1.16 (g_m + g_s) (the gravimetric factor 1 + h2 - 3/2 k2 of an elastic Earth), positive
// when the tide pulls up: it is added to observed gravity.
#pragma once

namespace accelid {

/// The tide models of `accelid gravity --tide`.
enum class TideModel { kNone, kLongman };

/// Longman's correction (m/s2, added to observed gravity) at `unix_time` s (UTC seconds since 1970-01-01),
/// geodetic latitude and east longitude (degrees) and ellipsoidal height (m).
double longman_tide(double unix_time, double lat_deg, double lon_deg, double h) noexcept;

}  // namespace accelid
