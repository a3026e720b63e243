#include "accelid/io/csv_writer.hpp"

#include <dragonbox/dragonbox.h>

#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>

#include "write_error.hpp"

namespace accelid {
namespace {
constexpr std::size_t kBufferSize = 1 << 16;
constexpr std::size_t kMaxNumberChars = CsvWriter::kMaxNumberChars;
constexpr std::size_t kNumberRoom = CsvWriter::kNumberRoom;

using detail::raise_write_error;

constexpr std::uint64_t kPow10[] = {1ULL,
                                    10ULL,
                                    100ULL,
                                    1000ULL,
                                    10000ULL,
                                    100000ULL,
                                    1000000ULL,
                                    10000000ULL,
                                    100000000ULL,
                                    1000000000ULL,
                                    10000000000ULL,
                                    100000000000ULL,
                                    1000000000000ULL,
                                    10000000000000ULL,
                                    100000000000000ULL,
                                    1000000000000000ULL,
                                    10000000000000000ULL,
                                    100000000000000000ULL,
                                    1000000000000000000ULL,
                                    10000000000000000000ULL};

int decimal_digits(std::uint64_t v) noexcept {
  const int bits = 64 - std::countl_zero(v | 1);
  const int guess = (bits * 1233) >> 12;  // floor(bits * log10(2)): the count is guess or guess + 1
  return guess + (v >= kPow10[guess] ? 1 : 0);
}

// The 8 ASCII digits of x < 1e8, the first in the lowest byte, computed in 32- and 16-bit lanes of one word.
std::uint64_t eight_digits(std::uint32_t x) noexcept {
  std::uint64_t y = (static_cast<std::uint64_t>(x % 10000) << 32) | (x / 10000);
  const std::uint64_t hundreds = ((y * 10486) >> 20) & 0x0000007F0000007FULL;  // lane / 100, lanes < 1e4
  y -= hundreds * 100;
  std::uint64_t w = hundreds | (y << 16);
  const std::uint64_t tens = ((w * 103) >> 10) & 0x000F000F000F000FULL;  // lane / 10, lanes < 100
  w -= tens * 10;
  return (tens | (w << 8)) + 0x3030303030303030ULL;
}

// The 17 digits of s < 1e17, leading zeros included, to out[0, 17).
void seventeen_digits(char* out, std::uint64_t s) noexcept {
  const std::uint64_t top = s / 100000000;
  const auto low = static_cast<std::uint32_t>(s - top * 100000000);
  const auto first = static_cast<std::uint32_t>(top / 100000000);
  const auto middle = static_cast<std::uint32_t>(top - std::uint64_t{first} * 100000000);
  out[0] = static_cast<char>('0' + first);
  const std::uint64_t a = eight_digits(middle), b = eight_digits(low);
  std::memcpy(out + 1, &a, 8);
  std::memcpy(out + 9, &b, 8);
}

// Writes what std::to_chars(out, out + kMaxNumberChars, value) writes, at about half its cost, and returns the end;
// may write up to kNumberRoom bytes past `out`. The shortest round-trip digits are Dragonbox's (the
// closest to the value of the shortest, ties to even, as std::to_chars chooses them); the notation is
// std::to_chars' plain one: fixed unless scientific ("d.ddde+XX", at least two exponent digits) is shorter. Two
// cases go to std::to_chars itself: not finite or zero, and a fixed integer of 2^53 or more, which std::to_chars
// writes as its exact value rather than the shortest digits followed by zeros. csv_test compares the two.
char* write_shortest(char* out, double value) noexcept {
  const auto bits = std::bit_cast<std::uint64_t>(value);
  const std::uint64_t magnitude = bits & ~(std::uint64_t{1} << 63);
  if (magnitude == 0 || magnitude >= 0x7FF0000000000000ULL)
    return std::to_chars(out, out + kMaxNumberChars, value).ptr;
  const auto decimal = jkj::dragonbox::to_decimal(value);  // value = significand 10^exponent
  const int n = decimal_digits(decimal.significand);
  const int e = decimal.exponent;
  const int exponent10 = n - 1 + e;  // of the scientific form
  const int scientific = n + (n > 1 ? 1 : 0) + 2 + (exponent10 >= 100 || exponent10 <= -100 ? 3 : 2);
  const int fixed = e >= 0 ? n + e : (exponent10 >= 0 ? n + 1 : 1 - exponent10 + n);
  if (fixed <= scientific && e > 0 && magnitude >= 0x4340000000000000ULL)  // 2^53
    return std::to_chars(out, out + kMaxNumberChars, value).ptr;
  // The copies below are of fixed sizes (fast), past the digits: kNumberRoom leaves room for them.
  char digits[40] = {};
  seventeen_digits(digits, decimal.significand);
  const char* first = digits + 17 - n;
  char* p = out;
  *p = '-';
  p += decimal.is_negative ? 1 : 0;
  if (fixed <= scientific) {
    if (e >= 0) {  // ddd000, e <= 6
      std::memcpy(p, first, 17);
      std::memset(p + n, '0', 8);
      return p + n + e;
    }
    if (exponent10 >= 0) {  // ddd.ddd
      const int whole = exponent10 + 1;  // < n
      std::memcpy(p, first, 17);
      std::memcpy(p + whole + 1, first + whole, 16);
      p[whole] = '.';
      return p + n + 1;
    }
    // 0.000ddd: chosen only for exponent10 >= -4 (else the scientific form is not longer)
    std::memcpy(p, "0.000000", 8);
    p += 1 - exponent10;
    std::memcpy(p, first, 17);
    return p + n;
  }
  p[0] = first[0];
  p[1] = '.';
  std::memcpy(p + 2, first + 1, 16);
  p += n + (n > 1 ? 1 : 0);
  *p++ = 'e';
  int x = exponent10;
  *p++ = x < 0 ? '-' : '+';
  x = x < 0 ? -x : x;
  if (x >= 100) {
    *p++ = static_cast<char>('0' + x / 100);
    x %= 100;
  }
  p[0] = static_cast<char>('0' + x / 10);
  p[1] = static_cast<char>('0' + x % 10);
  return p + 2;
}

}  // namespace

WriteError::WriteError(std::FILE* stream, int error)
    : std::runtime_error(std::string("write failed: ") + std::strerror(error)),
      stream_(stream),
      error_(error) {}

std::string format_number(double value) {
  if (std::isnan(value)) return {};
  char text[kNumberRoom];
  return std::string(text, write_shortest(text, value));
}

std::string format_significant(double value, int digits) {
  std::ostringstream text;
  text.precision(digits);
  text << value;
  return text.str();
}

CsvWriter::CsvWriter(std::FILE* out, bool flush_each_row)
    : out_(out), flush_each_row_(flush_each_row), buffer_(kBufferSize) {}

CsvWriter::~CsvWriter() {
  // Nothing pending: an explicit flush() wrote it all, and the FILE may be closed since (an output file
  // committed before this writer goes out of scope).
  if (used_ == 0) return;
  try {
    flush();
  } catch (...) {
    // A destructor must not throw; a failed final flush was already reported by an explicit flush().
  }
}

void CsvWriter::reserve(std::size_t bytes) {
  if (used_ + bytes > buffer_.size()) flush();
  if (bytes > buffer_.size()) buffer_.resize(bytes);
}

void CsvWriter::separator() {
  if (column_ > 0) buffer_[used_++] = ',';
  ++column_;
}

void CsvWriter::format(double value) {
  char* const data = buffer_.data();
  char* const cell = data + used_;
  const std::size_t column = column_ - 1;  // separator() has counted this cell
  if (column >= kCachedColumns) {
    used_ = static_cast<std::size_t>(write_shortest(cell, value) - data);
    return;
  }
  CachedNumber& cached = cache_[column];
  const auto bits = std::bit_cast<std::uint64_t>(value);
  if (cached.bits == bits && cached.flushes == flushes_) {
    // A fixed-size copy (fast; the text is at most kMaxNumberChars, reserve() left kNumberRoom), as memmove: the
    // block may overlap this cell when the rows are short.
    std::memmove(cell, data + cached.offset, kMaxNumberChars);
    used_ += cached.size;
    return;
  }
  const std::size_t size = static_cast<std::size_t>(write_shortest(cell, value) - cell);
  cached = CachedNumber{.bits = bits, .flushes = flushes_, .offset = used_, .size = size};
  used_ += size;
}

CsvWriter& CsvWriter::add(double value) {
  reserve(kNumberRoom + 1);
  separator();
  if (!std::isnan(value)) format(value);
  return *this;
}

CsvWriter& CsvWriter::add(std::string_view text) {
  reserve(text.size() + 1);
  separator();
  std::memcpy(buffer_.data() + used_, text.data(), text.size());
  used_ += text.size();
  return *this;
}

void CsvWriter::end_row() {
  reserve(1);
  buffer_[used_++] = '\n';
  column_ = 0;
  if (flush_each_row_) flush();
}

void CsvWriter::write_header(const std::vector<std::string>& names) {
  for (const auto& name : names) add(std::string_view(name));
  end_row();
}

void CsvWriter::flush() {
  const std::size_t pending = used_;
  used_ = 0;
  ++flushes_;
  if (pending > 0 && std::fwrite(buffer_.data(), 1, pending, out_) != pending) raise_write_error(out_);
  if (std::fflush(out_) != 0) raise_write_error(out_);
}

}  // namespace accelid
