// The acceleration model (model/acceleration.hpp): exact round trips, the range, units, the first-order std.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "accelid/formats/scenario_toml.hpp"
#include "accelid/model/acceleration.hpp"
#include "accelid/simulate/simulator.hpp"

namespace accelid {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// Rounding bound of the linear round trip a -> alpha_P -> a. alpha_P = bias + (K + K2 a) a carries ~3 roundings
// of its largest terms; d = alpha_P - bias one more of |alpha_P|; the root ~4 of |a|. An error e in d moves a by
// e / |D|, D = K + 2 K2 a. Factor 4 on each for slack.
double linear_bound(const AccelerationModel& m, double a, double alpha) {
  const double d_error = 4.0 * kEps *
      (std::abs(m.bias) + std::abs(alpha) + std::abs(m.scale_factor * a) + std::abs(m.k2 * a * a));
  return d_error / std::abs(m.scale_factor + 2.0 * m.k2 * a) + 8.0 * kEps * std::abs(a);
}

TEST(Acceleration, LinearRoundTripIsExactToRoundingOverTheRange) {
  for (const double k : {100.0, -3.7, 2.0e5, 1e-3}) {
    for (const double k2 : {0.0, 0.25, -0.01, 3.0}) {
      for (const double bias : {0.0, 50.0, -1e4}) {
        const AccelerationModel m{.kind = AccelModelKind::kLinear, .scale_factor = k, .bias = bias, .k2 = k2};
        m.validate();
        // The valid branch: D = K + 2 K2 a keeps the sign of K, i.e. a on K's side of -K / (2 K2).
        const double edge = k2 == 0.0 ? 1e6 : std::abs(k / (2.0 * k2));
        double worst = 0.0;
        for (int i = -1000; i <= 1000; ++i) {
          const double s = static_cast<double>(i) / 1000.0;
          const double a = s * std::min(edge * 0.999, 1e6);
          const double alpha = m.angle(a);
          // At the parabola's vertex da/dd is infinite: within D^2 < 16 |K2| e of it (e the rounding of d) the
          // reading's rounding alone can cross the vertex, so no first-order bound holds there.
          const double d_error = linear_bound(m, a, alpha) * std::abs(k + 2.0 * k2 * a);
          if (std::pow(k + 2.0 * k2 * a, 2) < 16.0 * std::abs(k2) * d_error) continue;
          const double back = m.acceleration(alpha);
          const double bound = linear_bound(m, a, alpha);
          ASSERT_LE(std::abs(back - a), bound) << "K " << k << " K2 " << k2 << " bias " << bias << " a " << a;
          worst = std::max(worst, std::abs(back - a) / bound);
        }
        EXPECT_LE(worst, 1.0);
      }
    }
  }
}

TEST(Acceleration, PendulumRoundTripIsExactToRoundingUpTo90Degrees) {
  for (const AccelUnit unit :
       {AccelUnit::kMetrePerSecond2, AccelUnit::kMilliGal, AccelUnit::kMicroG, AccelUnit::kG}) {
    for (const AngleUnit signal : {AngleUnit::kArcsec, AngleUnit::kRad, AngleUnit::kDeg}) {
      const AccelerationModel m{.kind = AccelModelKind::kPendulum,
                                .scale_factor = kNaN,
                                .bias = 0.01 / radians_per_unit(signal),
                                .g = 9.81,
                                .units = unit,
                                .signal_units = signal};
      m.validate();
      const double per_unit = metres_per_second2_per_unit(unit);
      const double k = m.resolved_scale_factor();
      for (int i = -2000; i <= 2000; ++i) {
        // x = atan(a / g) over (-pi/2, pi/2), 1e-7 rad short of the ends.
        const double x = (std::numbers::pi / 2.0 - 1e-7) * static_cast<double>(i) / 2000.0;
        const double a = m.g * std::tan(x) / per_unit;
        const double alpha = m.angle(a);
        const double back = m.acceleration(alpha);
        // An error e (rad) in x = (alpha - bias) / K moves a by e g (1 + tan^2 x) / unit; e carries ~4 roundings
        // of |bias| + |alpha| (in rad) and of x; tan and the unit conversions ~4 of |a|.
        const double t = std::tan(x);
        const double x_error =
            4.0 * kEps * ((std::abs(m.bias) + std::abs(alpha)) / std::abs(k) + std::abs(x));
        const double bound = x_error * m.g * (1.0 + t * t) / per_unit + 8.0 * kEps * std::abs(a);
        ASSERT_LE(std::abs(back - a), bound) << to_string(unit) << " " << to_string(signal) << " x " << x;
      }
    }
  }
}

TEST(Acceleration, PendulumBeyond90DegreesIsAClearError) {
  const AccelerationModel m{.kind = AccelModelKind::kPendulum, .scale_factor = kNaN, .bias = 100.0};
  const double quarter = 324000.0;  // 90 deg in arcsec
  EXPECT_NO_THROW((void)m.acceleration(100.0 + quarter * (1.0 - 1e-9)));
  for (const double alpha : {100.0 + quarter, 100.0 - quarter, 100.0 + 2.0 * quarter, 1e300}) {
    try {
      (void)m.acceleration(alpha);
      FAIL() << "no error for alpha_P " << alpha;
    } catch (const std::domain_error& e) {
      EXPECT_NE(std::string(e.what()).find("90 deg"), std::string::npos) << e.what();
    }
    const AccelEstimate c = m.convert(alpha, 1.0);
    EXPECT_FALSE(c.in_range);
    EXPECT_TRUE(std::isnan(c.accel));
  }
  const AccelEstimate warmup = m.convert(kNaN, kNaN);  // no alpha_P yet: empty, not out of range
  EXPECT_TRUE(warmup.in_range);
  EXPECT_TRUE(std::isnan(warmup.accel));
}

TEST(Acceleration, QuadraticWithoutARealRootIsAnError) {
  const AccelerationModel m{.kind = AccelModelKind::kLinear, .scale_factor = 2.0, .bias = 0.0, .k2 = 1.0};
  // K^2 + 4 K2 d < 0 for d < -1.
  EXPECT_NO_THROW((void)m.acceleration(-1.0));
  EXPECT_THROW((void)m.acceleration(-1.0001), std::domain_error);
  EXPECT_FALSE(m.convert(-2.0, 0.1).in_range);
}

TEST(Acceleration, UnitsAndParsing) {
  EXPECT_EQ(metres_per_second2_per_unit(AccelUnit::kMilliGal), 1e-5);
  EXPECT_EQ(metres_per_second2_per_unit(AccelUnit::kG), 9.80665);
  EXPECT_DOUBLE_EQ(metres_per_second2_per_unit(AccelUnit::kMicroG), 9.80665e-6);
  for (const AccelUnit u :
       {AccelUnit::kMetrePerSecond2, AccelUnit::kMilliGal, AccelUnit::kMicroG, AccelUnit::kG}) {
    EXPECT_EQ(parse_accel_unit(to_string(u)), u);
  }
  EXPECT_THROW((void)parse_accel_unit("furlong/s2"), std::invalid_argument);
  EXPECT_THROW((void)parse_accel_model("spring"), std::invalid_argument);
  const AccelerationModel zero{.kind = AccelModelKind::kLinear, .scale_factor = 0.0};
  try {
    zero.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("scale_factor"), std::string::npos);
  }
  // A linear model in mGal and the same in m/s2 give the same physical acceleration.
  const AccelerationModel mgal{
      .kind = AccelModelKind::kLinear, .scale_factor = 0.5, .bias = 3.0, .units = AccelUnit::kMilliGal};
  const AccelerationModel si{.kind = AccelModelKind::kLinear, .scale_factor = 0.5 / 1e-5, .bias = 3.0};
  EXPECT_NEAR(mgal.acceleration(1003.0) * 1e-5, si.acceleration(1003.0), 1e-15);
}

// The first-order std against a central-difference Jacobian of the same inverse (a second formulation).
TEST(Acceleration, StdIsTheFirstOrderPropagationOfAlphaPAndTheCalibrationCovariance) {
  Matrix3 l;
  l << 0.3, 0, 0, 0.02, 0.05, 0, -0.01, 0.004, 0.002;
  const Matrix3 cov = l * l.transpose();
  for (const AccelModelKind kind : {AccelModelKind::kLinear, AccelModelKind::kPendulum}) {
    AccelerationModel m{.kind = kind,
                        .scale_factor = kind == AccelModelKind::kLinear ? 12.0 : 2.0e5,
                        .bias = 40.0,
                        .k2 = kind == AccelModelKind::kLinear ? 0.3 : 0.0};
    m.covariance = cov;
    if (kind == AccelModelKind::kPendulum) m.covariance.row(2).setZero(), m.covariance.col(2).setZero();
    m.validate();
    const double alpha_p = kind == AccelModelKind::kLinear ? 250.0 : 9.0e4;
    const double alpha_std = 0.7;
    const AccelEstimate e = m.convert(alpha_p, alpha_std);
    // Numerical Jacobian with respect to (alpha_P, bias, K, K2).
    auto a_of = [&](double ap, double b, double k, double k2) {
      AccelerationModel v = m;
      v.bias = b;
      v.scale_factor = k;
      v.k2 = k2;
      return v.acceleration(ap);
    };
    const double h[4] = {1e-4, 1e-4, 1e-6 * std::abs(m.scale_factor), 1e-6};
    double j[4];
    for (int i = 0; i < 4; ++i) {
      double p[4] = {alpha_p, m.bias, m.scale_factor, m.k2}, q[4] = {alpha_p, m.bias, m.scale_factor, m.k2};
      p[i] += h[i];
      q[i] -= h[i];
      j[i] = (a_of(p[0], p[1], p[2], p[3]) - a_of(q[0], q[1], q[2], q[3])) / (2.0 * h[i]);
    }
    const RowVector3 jt(j[1], j[2], j[3]);
    const double expected =
        std::sqrt(j[0] * j[0] * alpha_std * alpha_std + (jt * m.covariance * jt.transpose())(0, 0));
    EXPECT_NEAR(e.accel_std, expected, 1e-6 * expected) << to_string(kind);
    EXPECT_EQ(e.accel, m.acceleration(alpha_p));
    // Without a calibration covariance only alpha_P's std is propagated.
    m.covariance.setZero();
    EXPECT_NEAR(m.convert(alpha_p, alpha_std).accel_std, std::abs(j[0]) * alpha_std,
                1e-6 * std::abs(j[0]) * alpha_std);
  }
}

TEST(Acceleration, SimulatorBuildsAlphaPFromTheAccelerationProfile) {
  Scenario s;
  s.duration = 40.0;
  s.accel_model = "linear";
  s.accel_units = "m/s2";
  s.accel_scale = 100.0;
  s.accel_bias = 25.0;
  s.accel_k2 = 0.2;
  set_scenario_key(s, "accel_positions", "9.80665, 0, -9.80665, 4.9");
  s.position_duration = 10.0;
  const SimulatedRecord r = simulate(s, 3);
  ASSERT_EQ(r.accel_true.size(), r.size());
  const AccelerationModel m = s.acceleration_model();
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double expected_a = i < 100 ? 9.80665 : i < 200 ? 0.0 : i < 300 ? -9.80665 : 4.9;
    ASSERT_EQ(r.accel_true[i], expected_a) << "row " << i;
    ASSERT_EQ(r.alpha_p_accel_true[i], m.angle(r.accel_true[i]));
    ASSERT_LE(std::abs(m.acceleration(r.alpha_p_accel_true[i]) - expected_a),
              linear_bound(m, expected_a, r.alpha_p_accel_true[i]));
  }
  // The default scenario has no acceleration column and the old alpha_P.
  const SimulatedRecord plain = simulate(default_scenario(), 3);
  EXPECT_TRUE(plain.accel_true.empty());
  EXPECT_EQ(plain.alpha_p_accel_true.front(), 100.0);
}

TEST(Acceleration, PendulumScenarioIsAnIdealPickOff) {
  Scenario s;
  s.duration = 5.0;
  s.accel_model = "pendulum";
  s.accel_units = "g";
  s.accel = 0.5;
  s.accel_bias = 10.0;
  const SimulatedRecord r = simulate(s, 1);
  const double expected = 10.0 + std::atan(0.5 * 9.80665 / 9.80665) * 648000.0 / std::numbers::pi;
  EXPECT_NEAR(r.alpha_p_accel_true.front(), expected, 1e-9);
  s.accel_k2 = 1.0;
  EXPECT_THROW(s.validate(), std::invalid_argument);
  s.accel_k2 = 0.0;
  EXPECT_THROW(set_scenario_key(s, "accel_model", "spring"), std::invalid_argument);
  EXPECT_THROW(set_scenario_key(s, "accel_units", "furlong"), std::invalid_argument);
  EXPECT_THROW(set_scenario_key(s, "accel_positions", "1,x"), std::invalid_argument);
}

}  // namespace
}  // namespace accelid
