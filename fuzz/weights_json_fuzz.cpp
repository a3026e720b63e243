// Fuzzes the ADALINE weights loader: any input loads or throws WeightsFileError naming the field.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "accelid/formats/weights_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)accelid::parse_weights_json(std::string_view(reinterpret_cast<const char*>(data), size),
                                      "fuzz.json", accelid::WeightsExpectation{.window = 0, .dt = 0.0});
  } catch (const accelid::WeightsFileError&) {}
  return 0;
}
