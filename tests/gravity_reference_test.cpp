// Normal gravity, free air, Eötvös and the Longman tide against closed forms and published values.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "accelid/gravity/eotvos.hpp"
#include "accelid/gravity/normal_gravity.hpp"
#include "accelid/gravity/tide.hpp"

namespace accelid {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMicroMilliGal = 1e-6 * kMgal;  // the target: 1e-6 mGal

TEST(NormalGravity, EqualsSomiglianasClosedFormWithGeographicLibsConstants) {
  const Wgs84& e = wgs84();
  const double b = e.a * (1.0 - e.f);
  for (double lat = -90.0; lat <= 90.0; lat += 7.5) {
    const double c = std::cos(lat * kDeg), s = std::sin(lat * kDeg);
    const double closed =
        (e.a * e.gamma_e * c * c + b * e.gamma_p * s * s) / std::sqrt(e.a * e.a * c * c + b * b * s * s);
    EXPECT_LE(std::abs(normal_gravity(lat) - closed), kMicroMilliGal) << "lat " << lat;
    // At h = 0 the field at height is the surface value.
    EXPECT_LE(std::abs(normal_gravity_at_height(lat, 0.0) - closed), kMicroMilliGal) << "lat " << lat;
  }
}

TEST(NormalGravity, EqualsTheWgs84FormulaWithTheConstantsOfNimaTr8350) {
  // NIMA TR8350.2 (2000), eq. 4-1 and Table 3.4: gamma = gamma_e (1 + k sin^2) / sqrt(1 - e^2 sin^2) with
  // k = 0.00193185265241, e^2 = 0.00669437999013 (14 digits: their rounding moves gamma by < 1e-13 m/s2).
  constexpr double k = 0.00193185265241, e2 = 0.00669437999013;
  for (double lat : {0.0, 45.0, 90.0, -30.0, 60.0}) {
    const double s = std::sin(lat * kDeg);
    const double formula = wgs84().gamma_e * (1.0 + k * s * s) / std::sqrt(1.0 - e2 * s * s);
    EXPECT_LE(std::abs(normal_gravity(lat) - formula), kMicroMilliGal) << "lat " << lat;
  }
}

TEST(NormalGravity, UsualValuesAtTheEquatorAt45DegreesAndAtThePoles) {
  // TR8350.2 prints gamma_e = 9.7803253359 and gamma_p = 9.8321849378 m/s2: 1e-10 m/s2 = 1e-5 mGal is all
  // the precision a printed value has, so they are compared to one unit of their last digit.
  const double printed = 1e-10;
  EXPECT_LE(std::abs(normal_gravity(0.0) - 9.7803253359), printed);
  EXPECT_LE(std::abs(normal_gravity(90.0) - 9.8321849378), printed);
  EXPECT_LE(std::abs(normal_gravity(-90.0) - 9.8321849378), printed);
  // 45 degrees: sin^2 = cos^2 = 1/2 in the closed form, gamma = (a ge + b gp) / sqrt(2 (a^2 + b^2)).
  const Wgs84& e = wgs84();
  const double b = e.a * (1.0 - e.f);
  const double g45 = (e.a * e.gamma_e + b * e.gamma_p) / std::sqrt(2.0 * (e.a * e.a + b * b));
  EXPECT_LE(std::abs(normal_gravity(45.0) - g45), kMicroMilliGal);
  EXPECT_LE(std::abs(normal_gravity(45.0) - 9.8061977694), printed);
}

TEST(FreeAir, SecondOrderSeriesAgreesWithTheExactFieldToItsNeglectedOrders) {
  const Wgs84& e = wgs84();
  for (double lat : {0.0, 30.0, 45.0, 60.0, 90.0}) {
    for (double h : {-100.0, 10.0, 100.0, 1000.0, 5000.0, 10000.0}) {
      const double x = std::abs(h) / e.a, gamma = normal_gravity(lat);
      const double exact = normal_gravity(lat) - normal_gravity_at_height(lat, h);
      EXPECT_LE(std::abs(free_air_correction(lat, h) - exact), kMicroMilliGal);
      // Neglected: O(f^2 x), O(f x^2), O(x^3) of gamma; coefficients 10 are headroom over the measured ~6.
      const double bound = gamma * (10.0 * e.f * e.f * x + 10.0 * e.f * x * x + 5.0 * x * x * x);
      EXPECT_LE(std::abs(free_air_second_order(lat, h) - exact), bound) << "lat " << lat << " h " << h;
      // The leading term: 0.3086 mGal/m at the equator.
      if (lat == 0.0 && h == 10.0) EXPECT_NEAR(exact / h / kMgal, 0.30877, 1e-4);
    }
  }
}

TEST(Ellipsoid, RadiiOfCurvatureAtTheEquatorAndThePole) {
  const Wgs84& e = wgs84();
  const double b = e.a * (1.0 - e.f);
  EXPECT_NEAR(ellipsoid_radii(0.0).prime_vertical, e.a, 1e-6);
  EXPECT_NEAR(ellipsoid_radii(0.0).meridian, b * b / e.a, 1e-6);
  EXPECT_NEAR(ellipsoid_radii(90.0).meridian, e.a * e.a / b, 1e-6);
  EXPECT_NEAR(ellipsoid_radii(90.0).prime_vertical, e.a * e.a / b, 1e-6);
}

TEST(Eotvos, StationaryMeterHasNone) {
  for (double lat : {-80.0, 0.0, 33.0}) EXPECT_EQ(eotvos(lat, 120.0, 0.0, 0.0), 0.0);
}

TEST(Eotvos, EastWestLineAtConstantSpeedAndLatitude) {
  const Wgs84& e = wgs84();
  const double e2 = e.f * (2.0 - e.f);
  for (double lat : {0.0, 30.0, 60.0}) {
    for (double v : {5.0, 100.0}) {
      const double h = 300.0, s = std::sin(lat * kDeg);
      const double n = e.a / std::sqrt(1.0 - e2 * s * s);
      const double coriolis = 2.0 * e.omega * v * std::cos(lat * kDeg);
      const double east = coriolis + v * v / (n + h), west = -coriolis + v * v / (n + h);
      EXPECT_NEAR(eotvos(lat, h, 0.0, v), east, 1e-12 * std::abs(east) + 1e-15);
      EXPECT_NEAR(eotvos(lat, h, 0.0, -v), west, 1e-12 * std::abs(west) + 1e-15);
    }
  }
  // 10 m/s east on the equator at sea level: 147.41 mGal (2 w v = 145.84, v^2/a = 1.57).
  EXPECT_NEAR(eotvos(0.0, 0.0, 0.0, 10.0) / kMgal, 147.410, 0.001);
}

TEST(Eotvos, NorthSouthLineIsTheMeridianCurvatureTermOnly) {
  const Wgs84& e = wgs84();
  const double e2 = e.f * (2.0 - e.f);
  for (double lat : {-45.0, 0.0, 70.0}) {
    const double v = 60.0, h = 2000.0, s = std::sin(lat * kDeg);
    const double m = e.a * (1.0 - e2) / std::pow(1.0 - e2 * s * s, 1.5);
    for (double vn : {v, -v}) EXPECT_NEAR(eotvos(lat, h, vn, 0.0), v * v / (m + h), 1e-12 * v * v / m);
  }
}

TEST(Eotvos, AgreesWithHarlansFirstOrderFormToItsNeglectedOrders) {
  const Wgs84& e = wgs84();
  for (double lat : {0.0, 30.0, 60.0, -75.0}) {
    for (double heading : {0.0, 37.0, 90.0, 180.0, 250.0}) {
      for (double h : {0.0, 5000.0}) {
        const double v = 120.0;
        const double vn = v * std::cos(heading * kDeg), ve = v * std::sin(heading * kDeg);
        const double x = h / e.a;
        const double bound = v * v / e.a * 10.0 * (e.f * e.f + x * x + e.f * x) + 1e-15;
        EXPECT_LE(std::abs(eotvos(lat, h, vn, ve) - eotvos_harlan(lat, h, v, heading)), bound)
            << "lat " << lat << " heading " << heading << " h " << h;
      }
    }
  }
}

TEST(Eotvos, CoriolisPartIsOddInTheEastVelocity) {
  for (double lat : {0.0, 41.0}) {
    const double d = eotvos(lat, 0.0, 3.0, 20.0) - eotvos(lat, 0.0, 3.0, -20.0);
    const double expected = 4.0 * wgs84().omega * 20.0 * std::cos(lat * kDeg);
    EXPECT_LE(std::abs(d - expected), 1e-15);
  }
}

TEST(LongmanTide, EqualsAnIndependentImplementationAtAPublishedPoint) {
  // LongmanTide (J. Leeman, Python) tests 40.7914 N, 282.1414 E, 370 m, 2015-04-23 00:00:00 UTC: total
  // 0.00353474727722 mGal. Its constants differ in the last digits (mu = 6.673e-8, the sign of one T^2 term of
  // the perigee), which moves the value by ~1e-6 mGal; 1e-5 mGal is 3e-4 of the lunar term's 0.032 mGal.
  const double unix_time = 1429747200.0;
  EXPECT_NEAR(longman_tide(unix_time, 40.7914, 282.1414, 370.0) / kMgal, 0.00353474727722, 1e-5);
}

TEST(LongmanTide, AmplitudeAndPeriodOverALunarMonth) {
  // A month at 45 N, hourly: the body tide of gravity spans about 0.2-0.3 mGal and never exceeds 0.35 mGal
  // (the moon 0.11 x 1.16 plus the sun 0.05 x 1.16 at most, times 1 + 3/2 r/d for the octupole).
  double lo = 1e9, hi = -1e9;
  const double start = 1700000000.0;
  for (int hour = 0; hour < 30 * 24; ++hour) {
    const double g = longman_tide(start + 3600.0 * hour, 45.0, 10.0, 0.0) / kMgal;
    lo = std::min(lo, g), hi = std::max(hi, g);
  }
  EXPECT_LE(std::abs(hi), 0.35);
  EXPECT_LE(std::abs(lo), 0.35);
  EXPECT_GE(hi - lo, 0.15);
  EXPECT_LE(hi - lo, 0.40);
}

}  // namespace
}  // namespace accelid
