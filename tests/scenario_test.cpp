#include "accelid/formats/scenario_toml.hpp"
#include "accelid/simulate/scenario.hpp"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

namespace accelid {
namespace {

std::string error_of(std::string_view toml) {
  try {
    parse_scenario_toml(toml, "test.toml");
  } catch (const std::exception& e) { return e.what(); }
  return {};
}

TEST(Scenario, TomlSetsKeysAndStartsFromABase) {
  const Scenario s =
      parse_scenario_toml("base = \"hard\"\nsigma = 0.5\nunits = \"deg\"\nduration = 100\n", "x.toml");
  EXPECT_EQ(s.sigma, 0.5);
  EXPECT_EQ(s.units, AngleUnit::kDeg);
  EXPECT_EQ(s.duration, 100.0);
  EXPECT_EQ(s.harmonic_amp, 20.0);  // from the hard base
}

TEST(Scenario, EveryKeyRoundTripsThroughSet) {
  Scenario s;
  for (const auto& key : Scenario::keys()) {
    if (Scenario::is_text_key(key)) continue;
    EXPECT_NO_THROW(set_scenario_key(s, key, "0.5")) << key;
  }
}

// number() reads back what set() wrote, for every numeric key and only for those; all keys are set first
// and read after, each to its own value, so two keys sharing (or swapping) a field would show.
TEST(Scenario, NumberReadsBackEveryNumericKey) {
  Scenario s;
  std::vector<std::pair<std::string, double>> written;
  for (const auto& key : Scenario::keys()) {
    if (Scenario::is_text_key(key)) {
      EXPECT_FALSE(s.number(key).has_value()) << key;
      continue;
    }
    const double value = 0.25 + 0.125 * static_cast<double>(written.size());  // exact in binary and decimal
    set_scenario_key(s, key, std::to_string(value));
    written.emplace_back(key, value);
  }
  for (const auto& [key, value] : written) {
    ASSERT_TRUE(s.number(key).has_value()) << key;
    EXPECT_EQ(*s.number(key), value) << key;
  }
  EXPECT_FALSE(s.number("no_such_key").has_value());
}

TEST(Scenario, ErrorsNameTheFileLineAndKey) {
  EXPECT_NE(error_of("sigma = 1\nsigmaa = 2\n").find("test.toml:2"), std::string::npos);
  EXPECT_NE(error_of("sigma = 1\nsigmaa = 2\n").find("sigmaa"), std::string::npos);
  EXPECT_NE(error_of("omega0 = -1\n").find("omega0"), std::string::npos);
  EXPECT_NE(error_of("units = \"furlong\"\n").find("units"), std::string::npos);
  EXPECT_NE(error_of("sigma = [1, 2]\n").find("sigma"), std::string::npos);
  EXPECT_NE(error_of("sigma = \n").find("test.toml:1"), std::string::npos);  // TOML syntax error
  EXPECT_NE(error_of("base = \"easy\"\n").find("base"), std::string::npos);
  EXPECT_NE(error_of("dropout_rate = 1.5\n").find("dropout_rate"), std::string::npos);
  EXPECT_NE(error_of("assumed_omega0 = 0\n").find("assumed"), std::string::npos);
}

TEST(Scenario, UnknownFileIsReported) {
  try {
    load_scenario("/nonexistent/scenario.toml");
    FAIL();
  } catch (const ScenarioFileError& e) {  // a file that cannot be opened, not a content error
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scenario.toml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos);
  }
}

TEST(Scenario, SampleCount) {
  Scenario s;
  EXPECT_EQ(s.sample_count(), 6001u);  // t = 0, 0.1, ..., 600
}

}  // namespace
}  // namespace accelid
