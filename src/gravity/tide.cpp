#include "accelid/gravity/tide.hpp"

#include <cmath>
#include <numbers>

namespace accelid {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kArcsec = kPi / (180.0 * 3600.0);
constexpr double kDeg = kPi / 180.0;
constexpr double kRev = 2.0 * kPi;

}  // namespace

double longman_tide(double unix_time, double lat_deg, double lon_deg, double h) noexcept {
  // Longman's constants (cgs), his Table 1.
  constexpr double mu = 6.670e-8;  // gravitational constant
  constexpr double moon_mass = 7.3537e25, sun_mass = 1.993e33;  // g
  constexpr double e = 0.05490;  // eccentricity of the moon's orbit
  constexpr double m = 0.074804;  // ratio of the mean motions of sun and moon
  constexpr double c = 3.84402e10, c1 = 1.495e13;  // mean distances to moon and sun, cm
  constexpr double a = 6.378270e8;  // equatorial radius, cm
  constexpr double incl = 5.145 * kDeg;  // i: moon's orbit to the ecliptic
  constexpr double omega = 23.452 * kDeg;  // obliquity
  constexpr double love = 1.16;  // 1 + h2 - 3/2 k2 with h2 = 0.612, k2 = 0.303

  const double days = unix_time / 86400.0 + 2440587.5 - 2415020.0;  // since 1899-12-31 12:00 UT
  const double T = days / 36525.0;
  const double ut_hours = std::fmod(std::fmod(unix_time, 86400.0) + 86400.0, 86400.0) / 3600.0;
  const double T2 = T * T, T3 = T2 * T;
  // Mean longitudes, his eqs. 10-14 (degrees-minutes-seconds and revolutions per Julian century).
  const double s = (270.0 * 3600 + 26 * 60 + 11.72) * kArcsec + (1336 * kRev + 1108406.05 * kArcsec) * T +
      7.128 * kArcsec * T2 + 0.0072 * kArcsec * T3;
  const double p = (334.0 * 3600 + 19 * 60 + 46.42) * kArcsec + (11 * kRev + 392522.51 * kArcsec) * T -
      37.15 * kArcsec * T2 - 0.036 * kArcsec * T3;
  const double hs =
      (279.0 * 3600 + 41 * 60 + 48.05) * kArcsec + 129602768.11 * kArcsec * T + 1.080 * kArcsec * T2;
  const double N = (259.0 * 3600 + 10 * 60 + 57.12) * kArcsec - (5 * kRev + 482912.63 * kArcsec) * T +
      7.58 * kArcsec * T2 + 0.008 * kArcsec * T3;
  const double p1 = (281.0 * 3600 + 13 * 60 + 15.0) * kArcsec + 6189.03 * kArcsec * T + 1.63 * kArcsec * T2 +
      0.012 * kArcsec * T3;
  const double e1 = 0.01675104 - 0.00004180 * T - 0.000000126 * T2;

  // The moon's orbit against the equator, his eqs. 15-22.
  const double I =
      std::acos(std::cos(omega) * std::cos(incl) - std::sin(omega) * std::sin(incl) * std::cos(N));
  const double nu = std::asin(std::sin(incl) * std::sin(N) / std::sin(I));
  const double alpha = std::atan2(std::sin(omega) * std::sin(N) / std::sin(I),
                                  std::cos(N) * std::cos(nu) + std::sin(N) * std::sin(nu) * std::cos(omega));
  const double xi = N - alpha;
  const double sigma = s - xi;
  const double l = sigma + 2.0 * e * std::sin(s - p) + 1.25 * e * e * std::sin(2.0 * (s - p)) +
      3.75 * m * e * std::sin(s - 2.0 * hs + p) + 11.0 / 8.0 * m * m * std::sin(2.0 * (s - hs));
  // Hour angle of the mean sun, west from the place (east longitude: t = 15 (UT - 12) + lon).
  const double t = (15.0 * (ut_hours - 12.0) + lon_deg) * kDeg;
  const double chi = t + hs - nu;
  const double chi1 = t + hs;
  const double l1 = hs + 2.0 * e1 * std::sin(hs - p1);

  const double phi = lat_deg * kDeg;
  const double sp = std::sin(phi), cp = std::cos(phi);
  const double cos_theta = sp * std::sin(I) * std::sin(l) +
      cp *
          (std::pow(std::cos(0.5 * I), 2) * std::cos(l - chi) +
           std::pow(std::sin(0.5 * I), 2) * std::cos(l + chi));
  const double cos_theta1 = sp * std::sin(omega) * std::sin(l1) +
      cp *
          (std::pow(std::cos(0.5 * omega), 2) * std::cos(l1 - chi1) +
           std::pow(std::sin(0.5 * omega), 2) * std::cos(l1 + chi1));

  // Distances, his eqs. 29-34.
  const double r = a / std::sqrt(1.0 + 0.006738 * sp * sp) + h * 100.0;
  const double ap = 1.0 / (c * (1.0 - e * e));
  const double ap1 = 1.0 / (c1 * (1.0 - e1 * e1));
  const double inv_d = 1.0 / c + ap * e * std::cos(s - p) + ap * e * e * std::cos(2.0 * (s - p)) +
      15.0 / 8.0 * ap * m * e * std::cos(s - 2.0 * hs + p) + ap * m * m * std::cos(2.0 * (s - hs));
  const double inv_D = 1.0 / c1 + ap1 * e1 * std::cos(hs - p1);

  const double gm = mu * moon_mass * r * std::pow(inv_d, 3) * (3.0 * cos_theta * cos_theta - 1.0) +
      1.5 * mu * moon_mass * r * r * std::pow(inv_d, 4) * (5.0 * std::pow(cos_theta, 3) - 3.0 * cos_theta);
  const double gs = mu * sun_mass * r * std::pow(inv_D, 3) * (3.0 * cos_theta1 * cos_theta1 - 1.0);
  return love * (gm + gs) * 0.01;  // gal -> m/s2
}

}  // namespace accelid
