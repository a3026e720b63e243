#include "accelid/io/number_parse.hpp"

#include <fast_float/fast_float.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <system_error>

namespace accelid {

std::string_view trim(std::string_view text) noexcept {
  std::size_t begin = 0;
  std::size_t end = text.size();
  while (begin < end && (text[begin] == ' ' || text[begin] == '\t')) ++begin;
  while (end > begin && (text[end - 1] == ' ' || text[end - 1] == '\t' || text[end - 1] == '\r')) --end;
  return text.substr(begin, end - begin);
}

std::optional<double> parse_number(std::string_view text) noexcept {
  text = trim(text);
  if (text.empty()) return std::nullopt;
  // fast_float rejects a leading '+', which people (and some loggers) write.
  if (text.front() == '+' && text.size() > 1 && text[1] != '-') text.remove_prefix(1);
  double value = 0.0;
  const auto result = fast_float::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return std::nullopt;
  // Out of range ("1e999"): this fast_float returns +-inf without an error. Only the words inf/infinity
  // (which contain an 'i') stand for infinity; a numeral that overflows is not a number.
  if (std::isinf(value) && text.find_first_of("iI") == std::string_view::npos) return std::nullopt;
  return value;
}

std::string excerpt(std::string_view text, std::size_t limit) {
  const bool cut = text.size() > limit;
  std::string out(text.substr(0, limit));
  for (char& c : out) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) c = '?';
  }
  if (cut) out += "...";
  return out;
}

double parse_number_or_throw(std::string_view text, std::string_view what) {
  if (auto value = parse_number(text)) return *value;
  throw std::invalid_argument(std::string(what) + " = '" + excerpt(text) + "' is not a number");
}

}  // namespace accelid
