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
}  // namespace

WriteError::WriteError(std::FILE* stream, int error)
    : std::runtime_error(std::string("write failed: ") + std::strerror(error)),
      stream_(stream),
      error_(error) {}

std::string format_number(double value) {
  if (std::isnan(value)) return {};
  char text[kMaxNumberChars];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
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
  char* const cell = buffer_.data() + used_;
  const std::size_t column = column_ - 1;  // separator() has counted this cell
  if (column >= kCachedColumns) {
    used_ = static_cast<std::size_t>(std::to_chars(cell, cell + kMaxNumberChars, value).ptr - buffer_.data());
    return;
  }
  CachedNumber& cached = cache_[column];
  const auto bits = std::bit_cast<std::uint64_t>(value);
  if (cached.size == 0 || cached.bits != bits) {
    const char* end = std::to_chars(cached.text.data(), cached.text.data() + cached.text.size(), value).ptr;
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
