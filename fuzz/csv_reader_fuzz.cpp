// Fuzzes the CSV reader and the signal checks behind `accelid estimate`: any input either reads or throws
// CsvError / std::invalid_argument; nothing else (no crash, no hang, no other exception) is acceptable.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "accelid/io/csv_reader.hpp"
#include "accelid/io/signal_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The first byte picks the layout (delimiter detected or forced, header or not, columns by number).
  const unsigned char mode = size > 0 ? data[0] : 0;
  const std::string text(reinterpret_cast<const char*>(data) + (size > 0 ? 1 : 0), size > 0 ? size - 1 : 0);
  try {
    std::istringstream in(text);
    accelid::SignalColumns columns;
    columns.reference = {"alpha_p_true", "", ""};
    constexpr char kDelimiters[] = {'\0', ',', ';', '\t', ' '};
    columns.layout.delimiter = kDelimiters[mode % 5];
    columns.layout.no_header = (mode & 0x08) != 0;
    columns.layout.skip_lines = (mode >> 6) & 1;
    if ((mode & 0x10) != 0) columns.signal = "2";
    if ((mode & 0x20) != 0) columns.time = "1";
    accelid::SignalReader reader(in, "fuzz", columns,
                                 (mode & 0x80) != 0 ? std::optional<double>(0.1) : std::nullopt);
    accelid::SignalSample sample;
    while (reader.next(sample)) {}
  } catch (const accelid::CsvError&) {
  } catch (const std::invalid_argument&) {}
  return 0;
}
