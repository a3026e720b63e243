// Fuzzes the CSV reader and the signal checks behind `accelid estimate`: any input either reads or throws
// CsvError / std::invalid_argument; nothing else (no crash, no hang, no other exception) is acceptable.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "accelid/io/csv_reader.hpp"
#include "accelid/io/signal_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    std::istringstream in(text);
    accelid::SignalColumns columns;
    columns.reference = {"alpha_p_true", "", ""};
    accelid::SignalReader reader(in, "fuzz", columns, std::nullopt);
    accelid::SignalSample sample;
    while (reader.next(sample)) {}
  } catch (const accelid::CsvError&) {
  } catch (const std::invalid_argument&) {}
  return 0;
}
