#include "accelid/io/csv_writer.hpp"

#include "write_error.hpp"

#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>

namespace accelid {
namespace {
constexpr std::size_t kBufferSize = 1 << 16;
constexpr std::size_t kMaxNumberChars = CsvWriter::kMaxNumberChars;

using detail::raise_write_error;

// std::to_chars's text of `value` when it is a number in [1, 1e9) with at most 3 decimals (time stamps, mostly):
// the fixed notation of the one decimal of that many places in value's rounding interval (decimals 1e-3 apart,
// the interval below 2^-23 wide), which reads back as value, is shorter than any exponent form. Returns the
// end of the text, or nullptr (then to_chars). `out` has room for kMaxNumberChars.
char* format_short_decimal(double value, char* out) noexcept {
  const double a = std::abs(value);
  if (!(a >= 1.0 && a < 1e9)) return nullptr;
  const double scaled = a * 1000.0;
  // Round to the nearest integer (scaled < 2^52).
  const double nearest = (scaled + 0x1p52) - 0x1p52;
  if (!(std::abs(scaled - nearest) <= 0x1p-40 * scaled)) return nullptr;
  auto digits = static_cast<std::uint64_t>(nearest);
  int decimals = 3;
  while (decimals > 0 && digits % 10 == 0) {
    digits /= 10;
    --decimals;
  }
  // A multiple of 10 may print shorter in exponent form.
  if (decimals == 0 && digits % 10 == 0) return nullptr;
  constexpr double kPowers[] = {1.0, 10.0, 100.0, 1000.0};
  // Both exact: the correctly rounded quotient is what reading the decimal gives.
  if (static_cast<double>(digits) / kPowers[decimals] != a) return nullptr;
  char text[24];
  char* p = text + sizeof text;
  for (int i = 0; i < decimals; ++i) {
    *--p = static_cast<char>('0' + digits % 10);
    digits /= 10;
  }
  if (decimals > 0) *--p = '.';
  do {
    *--p = static_cast<char>('0' + digits % 10);
    digits /= 10;
  } while (digits > 0);
  if (value < 0.0) *--p = '-';
  const auto size = static_cast<std::size_t>(text + sizeof text - p);
  std::memcpy(out, p, size);
  return out + size;
}

char* format_double(double value, char* out) noexcept {
  if (char* end = format_short_decimal(value, out)) return end;
  return std::to_chars(out, out + kMaxNumberChars, value).ptr;
}
}  // namespace

WriteError::WriteError(std::FILE* stream, int error)
    : std::runtime_error(std::string("write failed: ") + std::strerror(error)),
      stream_(stream),
      error_(error) {}

std::string format_number(double value) {
  if (std::isnan(value)) return {};
  char text[kMaxNumberChars];
  return std::string(text, format_double(value, text));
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
  char* const cell = buffer_.data() + used_;
  const std::size_t column = column_ - 1;  // separator() has counted this cell
  if (column >= kCachedColumns) {
    used_ = static_cast<std::size_t>(format_double(value, cell) - buffer_.data());
    return;
  }
  CachedNumber& cached = cache_[column];
  const auto bits = std::bit_cast<std::uint64_t>(value);
  if (cached.size == 0 || cached.bits != bits) {
    const char* end = format_double(value, cached.text.data());
    cached.bits = bits;
    cached.size = static_cast<std::uint8_t>(end - cached.text.data());
  }
  std::memcpy(cell, cached.text.data(), cached.size);
  used_ += cached.size;
}

CsvWriter& CsvWriter::add(double value) {
  reserve(kMaxNumberChars + 1);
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
  if (pending > 0 && std::fwrite(buffer_.data(), 1, pending, out_) != pending) raise_write_error(out_);
  if (std::fflush(out_) != 0) raise_write_error(out_);
}

}  // namespace accelid
