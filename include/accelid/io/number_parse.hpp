// accelid/io/number_parse.hpp: strict parsing of one number from text (fast_float, locale-independent).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace accelid {

/// Parses the whole of `text` (surrounding blanks allowed) as a double. Accepts "nan", "inf" and
/// exponents; returns nullopt for empty text, trailing garbage or a number out of range.
std::optional<double> parse_number(std::string_view text) noexcept;

/// As parse_number, but throws std::invalid_argument "<what> = '<text>' is not a number".
double parse_number_or_throw(std::string_view text, std::string_view what);

/// At most `limit` bytes of `text` for an error message, "..." appended when cut, control bytes shown as '?':
/// a message never echoes a 50 MB field or binary bytes to the terminal.
std::string excerpt(std::string_view text, std::size_t limit = 80);

/// Removes leading and trailing spaces and tabs (and a trailing '\r').
std::string_view trim(std::string_view text) noexcept;

}  // namespace accelid
