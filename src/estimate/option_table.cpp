#include "accelid/estimate/option_table.hpp"

#include <charconv>

namespace accelid {

std::string option_number_text(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0.0 ? "inf" : "-inf";
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

std::string OptionRange::text() const {
  OptionRange interval_only = *this;
  interval_only.zero_ok = false;
  std::string out;
  if (nan_ok) out += "NaN or ";
  if (zero_ok && !interval_only.contains(0.0)) out += "0 or ";
  out += min_open ? "(" : "[";
  out += option_number_text(min) + ", " + option_number_text(max);
  out += max_open ? ")" : "]";
  return out;
}

}  // namespace accelid
