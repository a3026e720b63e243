// accelid/io/csv_writer.hpp: a buffered CSV writer with shortest round-trip number formatting.
//
// NaN is written as an empty cell (a gap, or a value that does not exist yet); +-Inf as "inf"/"-inf".
// With `flush_each_row` every row reaches the reader at once (live streams, `--follow`). A write to a
// closed pipe (EPIPE; the CLI ignores SIGPIPE) throws BrokenPipe so the program can end quietly.
#pragma once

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

class CsvWriter {
 public:
  /// Writes to `out` (not owned). Throws std::runtime_error / BrokenPipe when a write fails.
  explicit CsvWriter(std::FILE* out, bool flush_each_row = false);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  void write_header(const std::vector<std::string>& names);
  CsvWriter& add(double value);      ///< one numeric cell (shortest round-trip; NaN -> empty)
  CsvWriter& add(std::string_view text);  ///< one text cell, written as is
  void end_row();                    ///< ends the row; flushes when asked to
  void flush();

 private:
  void separator();
  void reserve(std::size_t bytes);

  std::FILE* out_;
  bool flush_each_row_;
  bool row_started_ = false;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
};

/// Formats `value` with the shortest representation that reads back exactly (std::to_chars).
std::string format_number(double value);

}  // namespace accelid
