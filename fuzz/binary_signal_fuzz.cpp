// Fuzzes the binary readers behind `accelid estimate --input-format npy|f64` (binary_signal.hpp): any input
// either reads or throws BinaryFormatError / std::invalid_argument; nothing else (no crash, no hang, no
// other exception, no allocation the file's header alone asks for) is acceptable.
// The first byte chooses what is read: bit 0 the layout (1 = .npy, 0 = raw float64), bit 1 whether a dt is
// given, bits 2-3 the raw table's column count - 1 (for BinaryTableReader); the rest is the file.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>

#include "accelid/io/binary_signal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t mode = data[0];
  const std::string file(reinterpret_cast<const char*>(data) + 1, size - 1);
  const auto layout = (mode & 1u) != 0 ? accelid::BinaryLayout::kNpy : accelid::BinaryLayout::kRawF64;
  const std::optional<double> dt = (mode & 2u) != 0 ? std::optional<double>(0.1) : std::nullopt;
  try {
    std::istringstream in(file);
    accelid::BinarySignalReader reader(in, "fuzz", layout, dt);
    accelid::SignalSample sample;
    while (reader.next(sample)) {}
  } catch (const accelid::BinaryFormatError&) {
  } catch (const std::invalid_argument&) {}
  try {
    std::istringstream in(file);
    const std::size_t columns = 1 + ((mode >> 2) & 3u);
    accelid::BinaryTableReader table(in, "fuzz", layout, columns);
    if (table.columns() <= 64) {
      std::array<double, 64> row{};
      while (table.read_row(std::span<double>(row.data(), table.columns()))) {}
    }
  } catch (const accelid::BinaryFormatError&) {
  } catch (const std::invalid_argument&) {}
  return 0;
}
