// A signal that is not an angle (pipeline/signal_units.hpp): the linear scale against the closed form of a
// sinusoid's amplitude, the options converted by their unit power, and the refusals naming the settings.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/pipeline/signal_units.hpp"

namespace accelid {
namespace {

TEST(SignalUnits, LinearScaleMakesASinusoidsSwingOneMilliradian) {
  // Whole periods of A sin(w t) + c: the RMS about the mean is A / sqrt(2), so the scale is 1e-3 / A.
  for (const double amplitude : {0.02, 3.0, 250.0}) {
    std::vector<double> alpha;
    for (int i = 0; i < 1000; ++i)
      alpha.push_back(7.0 + amplitude * std::sin(2.0 * std::numbers::pi * i / 50.0));
    alpha[10] = std::nan("");  // a gap is skipped
    const double expected = 1e-3 / amplitude;
    // The gap removes one sample of 1000: the mean and RMS move by O(A / 1000).
    EXPECT_NEAR(linear_signal_scale(alpha), expected, 2e-3 * expected) << "A = " << amplitude;
  }
  EXPECT_EQ(linear_signal_scale(std::vector<double>{1.0}), 1.0);
  EXPECT_EQ(linear_signal_scale(std::vector<double>(10, 4.0)), 1.0);  // no spread
}

TEST(SignalUnits, OptionsInSignalUnitsScaleByTheirUnitPower) {
  EstimatorSettings settings;
  settings.kalman.sigma = 2.0;  // signal units
  settings.kalman.q_r = 3.0;  // signal units^2
  const double gamma = settings.adaline.gamma;  // no unit
  scale_signal_options(settings, 0.5);
  EXPECT_EQ(settings.kalman.sigma, 1.0);
  EXPECT_EQ(settings.kalman.q_r, 0.75);
  EXPECT_EQ(settings.adaline.gamma, gamma);
}

TEST(SignalUnits, RefusalsNameTheSettings) {
  const auto message = [](const std::string& units, std::optional<double> scale, bool sigma,
                          const std::string& method) {
    try {
      check_signal_units(units, scale, sigma, method);
    } catch (const std::invalid_argument& e) { return std::string(e.what()); }
    return std::string();
  };
  EXPECT_EQ(message("arcsec", std::nullopt, false, "kalman"), "");
  EXPECT_EQ(message("mV", 1e-6, true, "kalman"), "");
  EXPECT_EQ(message("linear", std::nullopt, false, "adaptive"), "");
  EXPECT_NE(message("deg", 2.0, true, "kalman").find("--signal-scale is for a signal"), std::string::npos);
  EXPECT_NE(message("mV", std::nullopt, true, "kalman").find("--signal-scale RAD_PER_UNIT"),
            std::string::npos);
  EXPECT_NE(message("linear", 1.0, true, "kalman").find("drop --signal-scale"), std::string::npos);
  EXPECT_NE(message("mV", -1.0, true, "kalman").find("must be > 0"), std::string::npos);
  EXPECT_NE(message("mV", 1e-6, false, "kalman").find("give --sigma"), std::string::npos);
  EXPECT_NE(message("mV", 1e-6, true, "adaline").find("ADALINE"), std::string::npos);
  const SignalUnitNames python{.units = "units", .signal_scale = "signal_scale", .sigma = "sigma"};
  try {
    check_signal_units("mV", std::nullopt, true, "kalman", python);
    ADD_FAILURE() << "not refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("give signal_scale"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace accelid
