// Fuzzes the scenario TOML loader: any input parses or throws std::invalid_argument naming the place.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "accelid/formats/scenario_toml.hpp"
#include "accelid/simulate/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)accelid::parse_scenario_toml(std::string_view(reinterpret_cast<const char*>(data), size),
                                       "fuzz.toml");
  } catch (const std::invalid_argument&) {}
  return 0;
}
