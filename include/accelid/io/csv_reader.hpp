// accelid/io/csv_reader.hpp: a streaming CSV reader (constant memory whatever the file size).
//
// Format: the first non-comment, non-blank line is the header (column names); then one row per line with
// exactly as many fields as the header. The delimiter is detected on that first line (CsvLayout::delimiter
// forces one): a tab if it holds one (not one that only pads a ',' or ';'), else ';', else ',', else runs of spaces (a whitespace-aligned table);
// a line without any of them is one column. Fields and names are trimmed and may be quoted ("Time ( s )";
// a quoted field cannot hold the delimiter). Under a ';', tab or space delimiter a number with a decimal
// comma ("0,25") is read as 0.25 (decimal_comma() tells); under ',' it cannot be told from two fields. Lines starting with '#' and blank lines are
// skipped; CRLF is accepted. An empty field or "nan" is a gap (NaN), kept, never dropped. Anything else that
// is not a number is an error naming the source, line and column. A NUL byte in a row, or a control byte in
// the header, means a binary file (error). A last line without a line end is read as a row like any other
// (a row cut short is "too few fields"; a row cut inside its last number cannot be detected, so
// last_line_unterminated() lets the caller warn). Only the selected columns are parsed; the others are
// counted, so unknown columns cost almost nothing. The stream is read as its data arrives (a live pipe
// hands over each row at once, never waiting for a full buffer); memory stays constant: a line longer than
// kMaxLineBytes is an error, and messages quote at most 80 bytes of the input (excerpt()). Column names
// must be distinct. A stream that ends because the caller stopped it (stop_check, e.g. SIGINT) ends its
// last, unterminated line in the middle of a row: that fragment is not a row and is dropped.
//
// Layout (CsvLayout), for the text files loggers write: `skip_lines` leading lines are skipped whatever they
// hold (a logger's own preamble, e.g. "trigger_start_deg, sample_rate, duration_sec" and its values), and
// with `no_header` the first line after them is data: the columns are named by position, "1", "2", ...
// (the count is the first data line's). Line numbers in messages stay those of the file. require_column()
// also takes a 1-based column number ("3") when no column has that name, headerless or not.
#pragma once

#include <cstddef>
#include <functional>
#include <istream>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace accelid {

/// A malformed input file: what() is "<source>:<line>[:<column name>]: <problem>".
class CsvError : public std::runtime_error {
 public:
  CsvError(const std::string& source, std::size_t line, const std::string& problem);
  std::size_t line() const noexcept { return line_; }
  /// The problem alone, without "<source>:<line>: ".
  const std::string& problem() const noexcept { return problem_; }

 private:
  std::size_t line_;
  std::string problem_;
};

/// Where the data start (see the header comment).
struct CsvLayout {
  std::size_t skip_lines = 0;  ///< leading lines skipped unread
  bool no_header = false;  ///< no header line: columns named "1", "2", ... by position
  /// ',', ';', '\t', ' ' (runs of spaces and tabs), or '\0' (default): detected on the first line read.
  char delimiter = '\0';
};

/// The delimiter's name for messages and summaries: "comma", "semicolon", "tab", "spaces".
const char* delimiter_name(char delimiter) noexcept;
/// The delimiter of `line` (the rule of the header comment).
char detect_delimiter(std::string_view line) noexcept;

class CsvReader {
 public:
  /// The longest line accepted (a file without line ends is not a CSV of numbers; memory stays bounded).
  static constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;

  /// Reads up to and including the header line; throws CsvError for an empty file or a bad header.
  CsvReader(std::istream& in, std::string source);
  /// The same with a layout: skips `layout.skip_lines` lines first; with `layout.no_header` reads the first
  /// data line (kept as the first row) only to count its fields. Throws CsvError for an input that ends first.
  CsvReader(std::istream& in, std::string source, const CsvLayout& layout);

  const std::vector<std::string>& header() const noexcept { return header_; }
  const std::string& source() const noexcept { return source_; }
  /// The delimiter in use (detected or forced).
  char delimiter() const noexcept { return delimiter_; }
  /// True once a field with a decimal comma was read as a number.
  bool decimal_comma() const noexcept { return decimal_comma_; }
  /// Index of the column called `name`, or -1.
  int find_column(std::string_view name) const noexcept;
  /// Index of `name`, or of column number `name` (1-based) when no column has that name; throws CsvError
  /// listing the columns that exist.
  int require_column(std::string_view name) const;
  /// Chooses the columns `read_row` parses and `value` returns (by position in `columns`).
  void select(std::vector<int> columns);
  /// Also keeps the text of one column that is not selected as a number (e.g. the `status` word of an
  /// estimate), trimmed, for text(); -1 keeps none.
  void select_text(int column) noexcept { text_column_ = column; }
  /// The text of the select_text() column in the current row.
  const std::string& text() const noexcept { return text_; }

  /// Reads the next data row; false at the end of the input. Throws CsvError on a malformed row.
  bool read_row();
  /// Value of the i-th selected column of the current row (NaN for a gap).
  double value(std::size_t i) const noexcept { return values_[i]; }
  /// 1-based line number of the current row.
  std::size_t line() const noexcept { return line_; }
  /// True once the last line was read and had no line end (a truncated file, or a missing final newline).
  bool last_line_unterminated() const noexcept { return unterminated_; }
  /// Asked when the stream ends in the middle of a line: true (the input was stopped, not at its end) drops
  /// that fragment instead of reading it as a row. Unset: the fragment is a row (last_line_unterminated()).
  void set_stop_check(std::function<bool()> stopped) { stopped_ = std::move(stopped); }
  /// True once a fragment was dropped because stop_check said the input was stopped.
  bool fragment_dropped() const noexcept { return fragment_dropped_; }

 private:
  bool next_line(std::string_view& line);
  void fill_buffer();
  void parse_row(std::string_view line);
  std::optional<double> parse_field(std::string_view text);
  [[noreturn]] void fail(const std::string& problem) const;

  std::istream& in_;
  std::string source_;
  char delimiter_ = ',';
  bool decimal_comma_ = false;
  std::vector<std::string> header_;
  std::vector<int> selected_;  // column indices, in the caller's order
  std::vector<int> slot_of_column_;  // column index -> position in selected_, or -1
  std::vector<double> values_;
  int text_column_ = -1;
  std::string text_;
  std::vector<char> buffer_;
  std::size_t begin_ = 0, end_ = 0;
  std::string carry_;  // a line that straddles two buffer fills
  std::string pending_;  // no_header: the first data line, read to count its fields, not yet a row
  bool has_pending_ = false;
  std::size_t line_ = 0;
  bool eof_ = false;
  bool unterminated_ = false;
  bool fragment_dropped_ = false;
  std::function<bool()> stopped_;
};

}  // namespace accelid
