// accelid/io/csv_writer.hpp: a buffered CSV writer with shortest round-trip number formatting.
//
// NaN is written as an empty cell (a gap, or a value that does not exist yet); +-Inf as "inf"/"-inf".
// Numbers are written as std::to_chars writes them (the shortest text that reads back exactly, fixed unless the
// scientific form is shorter), byte for byte, by a faster formatter (Dragonbox's digits; csv_test compares).
// Why each of the first kCachedColumns columns remembers its last number and where its text is: formatting a
// double is most of the cost of a CSV row, and estimator outputs repeat across
// rows (alpha_p_std of a full LSQ window is a constant, a converged Kalman filter's often is): a repeated value
// (same bits) copies the text it had. The output is byte-for-byte what formatting every number gives.
// With `flush_each_row` every row reaches the reader at once (live streams, `--follow`). A write to a
// closed pipe (EPIPE; the CLI ignores SIGPIPE) throws BrokenPipe so the program can end quietly.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace accelid {

class BrokenPipe : public std::runtime_error {
 public:
  BrokenPipe() : std::runtime_error("output closed (broken pipe)") {}
};

/// A failed write (not a closed pipe): stream() is the FILE the write went to, so that the caller, which knows
/// its name, can report it; error() is the errno value.
class WriteError : public std::runtime_error {
 public:
  WriteError(std::FILE* stream, int error);
  std::FILE* stream() const noexcept { return stream_; }
  int error() const noexcept { return error_; }

 private:
  std::FILE* stream_;
  int error_;
};

class CsvWriter {
 public:
  /// Longest text of one number: "-1.2345678901234567e-308" fits.
  static constexpr std::size_t kMaxNumberChars = 32;
  /// Room the formatter needs past a number's start (it writes fixed-size blocks past the number's end).
  static constexpr std::size_t kNumberRoom = 48;

  /// Writes to `out` (not owned). Throws WriteError / BrokenPipe when a write fails.
  explicit CsvWriter(std::FILE* out, bool flush_each_row = false);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  void write_header(const std::vector<std::string>& names);
  CsvWriter& add(double value);  ///< one numeric cell (shortest round-trip; NaN -> empty)
  CsvWriter& add(std::string_view text);  ///< one text cell, written as is
  void end_row();  ///< ends the row; flushes when asked to
  void flush();

 private:
  static constexpr std::size_t kCachedColumns = 16;
  // Where a column's last number was written in the buffer: its text is copied from there while the buffer
  // still holds it (`flushes` unchanged), so a repeated number is neither formatted nor kept twice.
  struct CachedNumber {
    std::uint64_t bits = 0;
    std::uint64_t flushes = ~std::uint64_t{0};  // flushes_ when written; never equal before the first
    std::size_t offset = 0;
    std::size_t size = 0;
  };

  void separator();
  void reserve(std::size_t bytes);
  void format(double value);

  std::FILE* out_;
  bool flush_each_row_;
  std::size_t column_ = 0;  // cells written in the current row (> 0: the next cell needs a separator)
  std::array<CachedNumber, kCachedColumns> cache_{};
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  std::uint64_t flushes_ = 0;  // flush() calls: the buffer's earlier text is gone
};

/// Formats `value` with the shortest representation that reads back exactly: std::to_chars' text.
std::string format_number(double value);
/// Formats `value` with `digits` significant digits (std::ostream's default notation), for messages.
std::string format_significant(double value, int digits);

}  // namespace accelid
