// accelid/io/binary_signal.hpp: float64 tables in binary, for estimator input and output faster than CSV.
//
// Layouts. Row-major tables of little-endian IEEE-754 float64 (8 bytes per value, `columns` per row):
//   kRawF64 (".f64"): the values and nothing else; the reader is told the number of columns.
//   kNpy    (".npy"): NumPy's format (numpy.save / numpy.load): the magic "\x93NUMPY", the format version (1.0
//           is written; 1.0, 2.0 and 3.0 are read), the header length (2 bytes for 1.0, 4 after), a header
//           that is a Python dict literal, {'descr': '<f8', 'fortran_order': False, 'shape': (N, C), }, padded
//           with spaces and a newline so that the data starts at a multiple of 64 bytes, then the data.
//           shape (N,) is a single column.
// What is checked on reading, each failure a BinaryFormatError "<source>: byte <offset>: <problem>" at the
// offset where the file stops making sense: the magic and version, the header length, the header's syntax,
// its three keys and nothing else, descr '<f8' (float64, little-endian; '<d' is the same), fortran_order
// False, a shape of one or two dimensions; a payload shorter than the header says (truncated: the row it ends
// in is named) or longer (trailing bytes). A raw file that ends inside a row is reported the same way.
// NaN values are kept (an estimator reads them as gaps).
//
// Writing. BinaryTableWriter streams rows. The npy header needs the row count: a seekable output (a regular
// file) gets a header with room for any count, rewritten by finish(); a pipe gets the rows buffered in memory
// and written, after the header, by finish(). A failed write throws std::runtime_error (BrokenPipe, as for the
// CSV writer, when the reader has gone away).
#pragma once

#include <cstdint>
#include <cstdio>
#include <istream>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/io/sample_clock.hpp"
#include "accelid/io/signal_reader.hpp"

namespace accelid {

enum class BinaryLayout : std::uint8_t {
  kRawF64,  ///< little-endian float64 values, nothing else
  kNpy  ///< NumPy .npy, dtype '<f8', C order
};

/// A malformed binary file: what() is "<source>: byte <offset>: <problem>".
class BinaryFormatError : public std::runtime_error {
 public:
  BinaryFormatError(std::string_view source, std::uint64_t offset, std::string_view problem);
  std::uint64_t offset() const noexcept { return offset_; }

 private:
  std::uint64_t offset_;
};

/// What an .npy header declares.
struct NpyHeader {
  std::uint64_t rows = 0;
  std::uint64_t columns = 1;
  bool one_dimensional = false;  ///< shape (N,) rather than (N, C)
  std::uint64_t data_offset = 0;  ///< bytes before the first value
};

/// Reads and checks an .npy header from the start of `in` (left at the first value).
NpyHeader read_npy_header(std::istream& in, std::string_view source);
/// The version 1.0 header of a rows x columns float64 C-order array (shape (rows,) if one_dimensional), padded
/// to kNpyHeaderBytes whatever the numbers, so that a header written before the row count was known can be
/// replaced in place.
std::string npy_header(std::uint64_t rows, std::uint64_t columns, bool one_dimensional = false);
inline constexpr std::size_t kNpyHeaderBytes = 128;
/// The most columns a table read may have (a row is buffered whole; a malformed header cannot ask for more).
inline constexpr std::uint64_t kMaxColumns = std::uint64_t{1} << 16;

/// Streams the rows of a binary table.
class BinaryTableReader {
 public:
  /// kNpy reads the header here (BinaryFormatError if it is malformed); kRawF64 takes `raw_columns` (>= 1).
  BinaryTableReader(std::istream& in, std::string source, BinaryLayout layout, std::size_t raw_columns = 1);

  std::size_t columns() const noexcept { return columns_; }
  /// The row count an .npy header declares; nullopt for raw data (known only at the end).
  std::optional<std::uint64_t> rows() const noexcept { return rows_; }
  bool one_dimensional() const noexcept { return one_dimensional_; }
  const std::string& source() const noexcept { return source_; }
  /// Rows read so far (the 1-based number of the current row).
  std::uint64_t rows_read() const noexcept { return rows_read_; }
  /// Byte offset in the file of the next row.
  std::uint64_t offset() const noexcept { return offset_; }

  /// Reads the next row into `row` (size columns()); false at the end. Throws BinaryFormatError for a row cut
  /// off by the end of the file, and for .npy for fewer rows than declared or bytes after the last one.
  bool read_row(std::span<double> row);

 private:
  bool fill(std::size_t bytes);
  [[noreturn]] void fail(std::uint64_t offset, const std::string& problem) const;

  std::istream& in_;
  std::string source_;
  std::size_t columns_ = 1;
  std::optional<std::uint64_t> rows_;
  bool one_dimensional_ = false;
  std::uint64_t offset_ = 0;  // file offset of buffer_[begin_]
  std::uint64_t rows_read_ = 0;
  std::vector<char> buffer_;
  std::size_t begin_ = 0, end_ = 0;
};

/// Writes rows of `columns` float64 values.
class BinaryTableWriter {
 public:
  /// Writes to `out` (not owned). `flush_each_row` (raw only: an .npy stream cannot be read before its end)
  /// hands every row to the reader at once.
  BinaryTableWriter(std::FILE* out, BinaryLayout layout, std::size_t columns, bool flush_each_row = false);
  ~BinaryTableWriter();
  BinaryTableWriter(const BinaryTableWriter&) = delete;
  BinaryTableWriter& operator=(const BinaryTableWriter&) = delete;

  BinaryTableWriter& add(double value);  ///< one value of the current row
  void end_row();  ///< exactly columns() values must have been added
  /// Writes what is buffered; for .npy completes the file (header with the row count). Call once at the end.
  void finish();

 private:
  void write(const char* data, std::size_t size);
  void flush_buffer();

  std::FILE* out_;
  BinaryLayout layout_;
  std::size_t columns_;
  bool flush_each_row_;
  bool seekable_ = false;  // npy: header rewritten in place at finish()
  bool finished_ = false;
  std::size_t in_row_ = 0;
  std::uint64_t rows_ = 0;
  std::vector<char> buffer_;  // always room for one more row
  std::size_t used_ = 0;
};

/// The (t, alpha) stream an estimator consumes, from a binary table: one column is the samples at
/// t = i dt (i = 0, 1, ...; `dt` required); two columns are rows (t, alpha), checked by SampleClock (the CSV
/// rules: time increasing, regular within --time-jitter, a step of m dt = m - 1 missing samples; the actual
/// step in SignalSample::step) with `dt` optional. Other column
/// counts are refused. Errors are BinaryFormatError naming the row and its byte offset.
class BinarySignalReader {
 public:
  BinarySignalReader(std::istream& in, std::string source, BinaryLayout layout, std::optional<double> dt);

  /// Next sample; false at the end (SignalSample::line is the 1-based row, reference NaN).
  bool next(SignalSample& sample);
  std::optional<double> dt() const noexcept { return clock_.dt(); }
  /// The time-grid rules of two-column input: set_jitter() before the first row (sample_clock.hpp).
  SampleClock& clock() noexcept { return clock_; }
  const SampleClock& clock() const noexcept { return clock_; }
  const std::string& source() const noexcept { return table_.source(); }
  std::uint64_t rows_read() const noexcept { return table_.rows_read(); }

 private:
  BinaryTableReader table_;
  SampleClock clock_;
  double row_[2] = {0.0, 0.0};
};

}  // namespace accelid
