// accelid/gravity/eotvos.hpp: the Eötvös correction, full form.
//
// A meter moving with velocity (v_N, v_E, v_U) over the rotating ellipsoid senses, along the local vertical
// (up), the specific force (the velocity equation in the local-level frame: Jekeli 2001, Inertial
// Navigation Systems with Geodetic Applications, ch. 4; Groves 2013, Principles of GNSS, Inertial, and
// Multisensor Integrated Navigation Systems, 2nd ed., sec. 5.4)
//     f_up = g + h'' - E,
//     E = 2 w v_E cos(phi) + v_E^2 / (N + h) + v_N^2 / (M + h),
// the vertical part of the Coriolis term (2 w_ie + w_en) x v, with w the Earth's rate and M, N the radii of
// curvature (normal_gravity.hpp). Hence observed gravity g = f_up - h'' + E: E is added.
// E is exact for the geodetic coordinates (no series in h/a or f). Expanding 1/(N + h) and 1/(M + h) to first
// order in h/a and f gives Harlan's full form (Harlan 1968, J. Geophys. Res. 73(14), 4675-4679) for
// the v^2 term:
//     E ~ v^2/a [1 - h/a - f (1 - cos^2 phi (3 - 2 sin^2 alpha))] + 2 w v cos(phi) sin(alpha),
// alpha the heading from north, v the horizontal speed; the tests check both and the closed-form cases of
// docs/gravity.md (east-west and north-south lines, a stationary meter).
// Units: degrees, metres, m/s; the result in m/s2.
#pragma once

namespace accelid {

/// E (m/s2) at geodetic latitude `lat_deg`, ellipsoidal height `h` m, velocities north and east (m/s).
double eotvos(double lat_deg, double h, double v_north, double v_east) noexcept;
/// Harlan's first-order expansion (see above), for comparison: heading `heading_deg` from north, speed `v`.
double eotvos_harlan(double lat_deg, double h, double speed, double heading_deg) noexcept;

}  // namespace accelid
