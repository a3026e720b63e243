#include "accelid/model/parameters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace accelid {
namespace {

std::string message_of(const OscillatorParameters& p) {
  try {
    p.validate();
  } catch (const std::invalid_argument& e) { return e.what(); }
  return {};
}

TEST(Parameters, DefaultsAreValid) { EXPECT_NO_THROW(OscillatorParameters{}.validate()); }

TEST(Parameters, InvalidValuesNameTheParameter) {
  EXPECT_NE(message_of({.omega0 = 0.0}).find("omega0"), std::string::npos);
  EXPECT_NE(message_of({.omega0 = -1.0}).find("> 0"), std::string::npos);
  EXPECT_NE(message_of({.xi = -0.1}).find("xi"), std::string::npos);
  EXPECT_NE(message_of({.dt = 0.0}).find("dt"), std::string::npos);
  EXPECT_NE(message_of({.omega0 = 0.1, .xi = 0.2}).find("xi"), std::string::npos);
  EXPECT_NE(message_of({.omega0 = std::numeric_limits<double>::quiet_NaN()}).find("omega0"),
            std::string::npos);
  // Over-damping is fine near the unstable equilibrium (the motion is hyperbolic anyway).
  EXPECT_EQ(message_of({.omega0 = 0.1, .xi = 0.2, .equilibrium = Equilibrium::kUnstable}), "");
}

TEST(Parameters, UnitsAndEquilibriumParse) {
  EXPECT_EQ(parse_angle_unit("arcsec"), AngleUnit::kArcsec);
  EXPECT_DOUBLE_EQ(radians_per_unit(AngleUnit::kArcsec) * 3600.0, radians_per_unit(AngleUnit::kDeg));
  EXPECT_DOUBLE_EQ(radians_per_unit(AngleUnit::kDeg) * 180.0, std::numbers::pi);
  EXPECT_THROW(parse_angle_unit("grad"), std::invalid_argument);
  try {
    parse_angle_unit("grad", "--units");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--units"), std::string::npos);
  }
  EXPECT_EQ(parse_equilibrium("unstable"), Equilibrium::kUnstable);
  EXPECT_THROW(parse_equilibrium("neutral"), std::invalid_argument);
}

TEST(Parameters, DampedRate) {
  const OscillatorParameters stable{.omega0 = 0.1, .xi = 0.005};
  EXPECT_DOUBLE_EQ(stable.damped_rate(), std::sqrt(0.01 - 0.000025));
  const OscillatorParameters unstable{.omega0 = 0.1, .xi = 0.005, .equilibrium = Equilibrium::kUnstable};
  EXPECT_DOUBLE_EQ(unstable.damped_rate(), std::sqrt(0.01 + 0.000025));
}

TEST(Parameters, WindowFromPeriodsIsOneRuleForBothEquilibria) {
  // Stable: the damped period 2 pi / sqrt(w0^2 - xi^2) = 62.9105 s at dt 0.1 s, so 2 periods are 1258.21
  // samples -> 1258.
  const OscillatorParameters stable{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  EXPECT_DOUBLE_EQ(stable.window_period(), stable.period());
  EXPECT_EQ(window_from_periods(stable, 2.0), 1258);
  EXPECT_EQ(window_from_periods(stable, 2.0),
            static_cast<int>(std::lround(2.0 * stable.samples_per_period())));
  // Unstable: no period; windows count in 2 pi / w0.
  const OscillatorParameters unstable{
      .omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = Equilibrium::kUnstable};
  EXPECT_DOUBLE_EQ(unstable.window_period(), 2.0 * std::numbers::pi / 0.1);
  EXPECT_EQ(window_from_periods(unstable, 1.0), 628);
  // Too short a window, or a non-positive count, names the field given.
  EXPECT_THROW(window_from_periods(stable, 0.0), std::invalid_argument);
  EXPECT_THROW(window_from_periods(stable, 4.0 / 629.1, 5), std::invalid_argument);
  EXPECT_EQ(window_from_periods(stable, 5.0 / 629.1, 5), 5);
  try {
    window_from_periods(stable, -1.0, 3, "--window-periods");
    ADD_FAILURE() << "a negative window was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--window-periods"), std::string::npos);
  }
}

}  // namespace
}  // namespace accelid
