#include "accelid/io/csv_reader.hpp"

#include <fast_float/fast_float.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "accelid/io/number_parse.hpp"

namespace accelid {
namespace {

constexpr std::size_t kBufferSize = 1 << 16;

bool skippable(std::string_view line) {
  const std::string_view content = trim(line);
  return content.empty() || content.front() == '#';
}

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// A plain numeral ("-12.5e-3": a digit or '-' first, a digit last, so no blanks, quotes, words or signs to
// strip) that reads whole as a finite number: what the general path (unquote, parse_field) would give it, for
// less. False sends the field to the general path, which also makes the error messages.
bool parse_plain(std::string_view text, double& value) {
  if (text.empty() || !(is_digit(text.front()) || text.front() == '-') || !is_digit(text.back()))
    return false;
  const auto result = fast_float::from_chars(text.data(), text.data() + text.size(), value);
  return result.ec == std::errc() && result.ptr == text.data() + text.size() && std::isfinite(value);
}

bool is_nan_word(std::string_view text) {
  return text == "nan" || text == "NaN" || text == "NAN" || text == "-nan";
}

// A control byte other than tab (and the '\r' of CRLF) in the header: a binary file, whose "column names"
// would otherwise be echoed to the terminal in the missing-column message.
std::size_t control_byte(std::string_view line) {
  for (std::size_t i = 0; i < line.size(); ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if ((c < 0x20 && c != '\t' && !(c == '\r' && i + 1 == line.size())) || c == 0x7f) return i;
  }
  return std::string_view::npos;
}

// Why a header would not split into the columns asked for: a delimiter forced that the file does not use.
std::string header_hint(const std::vector<std::string>& header) {
  if (header.size() != 1) return {};
  const char found = detect_delimiter(header[0]);
  if (found == ',') return {};
  return std::string("; the header is one column that holds ") + delimiter_name(found) +
      ": drop --delimiter to have it detected, or give --delimiter " + delimiter_name(found);
}

// Trims a field and drops the quotes around it ("Time ( s )").
std::string_view unquote(std::string_view field) {
  field = trim(field);
  if (field.size() >= 2 &&
      ((field.front() == '"' && field.back() == '"') || (field.front() == '\'' && field.back() == '\''))) {
    field = trim(field.substr(1, field.size() - 2));
  }
  return field;
}

// The fields of a line, one by one, at `delimiter` (' ': runs of spaces and tabs, ends ignored).
class FieldSplitter {
 public:
  FieldSplitter(std::string_view line, char delimiter) : line_(line), delimiter_(delimiter) {
    if (delimiter_ == ' ') line_ = trim(line_);
  }
  bool next(std::string_view& field) {
    if (done_) return false;
    const std::size_t stop =
        delimiter_ == ' ' ? line_.find_first_of(" \t", position_) : line_.find(delimiter_, position_);
    field = line_.substr(position_, stop == std::string_view::npos ? line_.npos : stop - position_);
    if (stop == std::string_view::npos) {
      done_ = true;
    } else {
      position_ = delimiter_ == ' ' ? line_.find_first_not_of(" \t", stop) : stop + 1;
      if (position_ == std::string_view::npos) position_ = line_.size();
    }
    return true;
  }

 private:
  std::string_view line_;
  char delimiter_;
  std::size_t position_ = 0;
  bool done_ = false;
};

std::size_t count_fields(std::string_view line, char delimiter) {
  FieldSplitter fields(line, delimiter);
  std::string_view field;
  std::size_t count = 0;
  while (fields.next(field)) ++count;
  return count;
}

}  // namespace

const char* delimiter_name(char delimiter) noexcept {
  switch (delimiter) {
    case ';': return "semicolon";
    case '\t': return "tab";
    case ' ': return "spaces";
    default: return "comma";
  }
}

char detect_delimiter(std::string_view line) noexcept {
  line = trim(line);
  // A tab is the delimiter unless every tab only pads a ',' or ';' before it ("t,\talpha").
  bool tab_delimits = false;
  for (std::size_t at = line.find('\t'); at != std::string_view::npos; at = line.find('\t', at + 1)) {
    const std::size_t before = line.find_last_not_of(" \t", at);
    if (before == std::string_view::npos || (line[before] != ',' && line[before] != ';')) tab_delimits = true;
  }
  if (tab_delimits) return '\t';
  if (line.find(';') != std::string_view::npos) return ';';
  if (line.find(',') != std::string_view::npos) return ',';
  if (line.find(' ') != std::string_view::npos) return ' ';
  return ',';
}

CsvError::CsvError(const std::string& source, std::size_t line, const std::string& problem)
    : std::runtime_error(source + ":" + std::to_string(line) + ": " + problem),
      line_(line),
      problem_(problem) {}

CsvReader::CsvReader(std::istream& in, std::string source) : CsvReader(in, std::move(source), CsvLayout{}) {}

CsvReader::CsvReader(std::istream& in, std::string source, const CsvLayout& layout)
    : in_(in), source_(std::move(source)), buffer_(kBufferSize) {
  std::string_view line;
  for (std::size_t skipped = 0; skipped < layout.skip_lines; ++skipped) {
    if (!next_line(line)) {
      throw CsvError(
          source_, std::max<std::size_t>(line_, 1),
          "the input ends within the " + std::to_string(layout.skip_lines) + " lines to skip (--skip-lines)");
    }
  }
  if (layout.no_header) {
    do {
      if (!next_line(line)) {
        throw CsvError(
            source_, std::max<std::size_t>(line_, 1),
            "empty input: no data line" +
                (layout.skip_lines > 0 ? " after the " + std::to_string(layout.skip_lines) + " skipped lines"
                                       : std::string()));
      }
    } while (skippable(line));
    if (line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    delimiter_ = layout.delimiter != '\0' ? layout.delimiter : detect_delimiter(line);
    // The columns are named by position; the line itself is the first row (read_row()).
    const std::size_t fields = count_fields(line, delimiter_);
    for (std::size_t i = 0; i < fields; ++i) header_.push_back(std::to_string(i + 1));
    pending_.assign(line);
    has_pending_ = true;
    slot_of_column_.assign(header_.size(), -1);
    return;
  }
  do {
    if (!next_line(line)) {
      throw CsvError(source_, std::max<std::size_t>(line_, 1),
                     "empty input: expected a header line such as 't,alpha'");
    }
  } while (skippable(line));
  if (line.substr(0, 3) == "\xEF\xBB\xBF")
    line.remove_prefix(3);  // a UTF-8 byte-order mark (spreadsheet exports)
  if (const std::size_t at = control_byte(line); at != std::string_view::npos) {
    fail("binary data (control byte " + std::to_string(static_cast<unsigned char>(line[at])) + " at column " +
         std::to_string(at + 1) + " of the header): not a CSV text file");
  }
  delimiter_ = layout.delimiter != '\0' ? layout.delimiter : detect_delimiter(line);
  FieldSplitter fields(line, delimiter_);
  std::string_view field;
  while (fields.next(field)) {
    const std::string_view name = unquote(field);
    if (name.empty())
      fail("empty column name in the header (field " + std::to_string(header_.size() + 1) + ")");
    if (parse_number(name))
      fail("the header line holds a number ('" + excerpt(name) +
           "'); the first line must name the columns, e.g. 't,alpha'");
    for (std::size_t i = 0; i < header_.size(); ++i) {
      if (header_[i] == name) {
        fail("column name '" + excerpt(name) + "' appears twice in the header (fields " +
             std::to_string(i + 1) + " and " + std::to_string(header_.size() + 1) +
             "): which one is meant cannot be told");
      }
    }
    header_.emplace_back(name);
  }
  slot_of_column_.assign(header_.size(), -1);
}

int CsvReader::find_column(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return static_cast<int>(i);
  return -1;
}

int CsvReader::require_column(std::string_view name) const {
  const int index = find_column(name);
  if (index >= 0) return index;
  // A column number, 1-based (a header of long or spaced names, or none).
  if (!name.empty() && name.size() <= 9 && name.find_first_not_of("0123456789") == std::string_view::npos) {
    const std::size_t number = std::stoul(std::string(name));
    if (number >= 1 && number <= header_.size()) return static_cast<int>(number - 1);
    throw CsvError(source_, line_ > 0 ? line_ : 1,
                   "no column number " + std::string(name) + ": the input has " +
                       std::to_string(header_.size()) + " column(s) (numbers count from 1)");
  }
  // The list is bounded: a header of a million names (or one huge name) is not echoed whole.
  constexpr std::size_t kListed = 20;
  std::string known;
  for (std::size_t i = 0; i < header_.size() && i < kListed; ++i)
    known += (i == 0 ? "" : ", ") + excerpt(header_[i], 40);
  if (header_.size() > kListed) known += ", ... (" + std::to_string(header_.size() - kListed) + " more)";
  throw CsvError(source_, 1,
                 "no column named '" + excerpt(name) + "' (columns: " + known + ")" + header_hint(header_));
}

void CsvReader::select(std::vector<int> columns) {
  selected_ = std::move(columns);
  slot_of_column_.assign(header_.size(), -1);
  for (std::size_t i = 0; i < selected_.size(); ++i) {
    int& slot = slot_of_column_.at(static_cast<std::size_t>(selected_[i]));
    if (slot >= 0)
      throw std::invalid_argument("CsvReader::select: column selected twice: " + header_[selected_[i]]);
    slot = static_cast<int>(i);
  }
  values_.assign(selected_.size(), std::numeric_limits<double>::quiet_NaN());
}

void CsvReader::fail(const std::string& problem) const { throw CsvError(source_, line_, problem); }

void CsvReader::fill_buffer() {
  // Wait for the first byte only, then take what the stream already holds: istream::read would block until
  // the whole buffer is full, so a live stream's rows would wait for 64 KiB of followers.
  std::streambuf* source = in_.rdbuf();
  begin_ = 0;
  end_ = 0;
  if (source == nullptr ||
      std::char_traits<char>::eq_int_type(source->sgetc(), std::char_traits<char>::eof())) {
    eof_ = true;
    return;
  }
  const std::streamsize available = std::max<std::streamsize>(source->in_avail(), 1);
  end_ = static_cast<std::size_t>(
      source->sgetn(buffer_.data(), std::min(available, static_cast<std::streamsize>(buffer_.size()))));
  if (end_ == 0) eof_ = true;
}

bool CsvReader::next_line(std::string_view& line) {
  carry_.clear();
  while (true) {
    if (begin_ == end_) {
      if (eof_) break;
      fill_buffer();
      if (end_ == 0) break;
    }
    const char* start = buffer_.data() + begin_;
    const void* newline = std::memchr(start, '\n', end_ - begin_);
    if (newline != nullptr) {
      const std::size_t length = static_cast<const char*>(newline) - start;
      begin_ += length + 1;
      ++line_;
      if (carry_.empty()) {
        line = std::string_view(start, length);
      } else {
        carry_.append(start, length);
        line = carry_;
      }
      return true;
    }
    if (carry_.size() + (end_ - begin_) > kMaxLineBytes) {
      throw CsvError(source_, line_ + 1,
                     "a line longer than " + std::to_string(kMaxLineBytes >> 20) +
                         " MiB (no line end): not a CSV text file of numbers");
    }
    carry_.append(start, end_ - begin_);
    begin_ = end_;
  }
  if (carry_.empty()) return false;
  if (stopped_ && stopped_()) {  // stopped in the middle of a line: a fragment, not a row
    fragment_dropped_ = true;
    carry_.clear();
    return false;
  }
  ++line_;  // a last line without a newline (a truncated file) is still read and checked
  unterminated_ = true;
  line = carry_;
  return true;
}

std::optional<double> CsvReader::parse_field(std::string_view text) {
  if (auto number = parse_number(text)) return number;
  // A decimal comma (European spreadsheets) where ',' is not the delimiter: "0,25" is 0.25.
  const std::size_t comma = text.find(',');
  if (delimiter_ == ',' || comma == std::string_view::npos || text.size() > 64 ||
      text.find_first_of(".,", comma + 1) != std::string_view::npos ||
      text.find('.') != std::string_view::npos) {
    return std::nullopt;
  }
  char copy[64];
  std::memcpy(copy, text.data(), text.size());
  copy[comma] = '.';
  auto number = parse_number(std::string_view(copy, text.size()));
  if (number) decimal_comma_ = true;
  return number;
}

void CsvReader::parse_row(std::string_view line) {
  if (std::memchr(line.data(), '\0', line.size()) != nullptr)
    fail("binary data (a NUL byte): not a CSV text file");
  std::size_t field = 0;
  FieldSplitter fields(line, delimiter_);
  std::string_view cell;
  while (fields.next(cell)) {
    if (field >= header_.size()) {
      fail("too many fields: expected " + std::to_string(header_.size()) +
           " (the header's count; fields are " + "separated by " + delimiter_name(delimiter_) + ")" +
           (delimiter_ == ','
                ? "; numbers with a decimal comma need another delimiter: ';' (--delimiter semicolon)"
                : ""));
    }
    const int slot = slot_of_column_[field];
    if (slot >= 0) {
      if (parse_plain(cell, values_[slot])) {
        ++field;
        continue;
      }
      const std::string_view text = unquote(cell);
      if (text.empty() || is_nan_word(text)) {
        values_[slot] = std::numeric_limits<double>::quiet_NaN();
      } else if (auto number = parse_field(text)) {
        values_[slot] = *number;
      } else {
        fail("column '" + excerpt(header_[field], 40) + "' (field " + std::to_string(field + 1) + "): '" +
             excerpt(text) + "' is not a number" +
             (text.find(',') != std::string_view::npos
                  ? " (a decimal comma is read as in '0,25'; thousands separators are not)"
                  : ""));
      }
    } else if (static_cast<int>(field) == text_column_) {
      text_.assign(unquote(cell));
    }
    ++field;
  }
  if (field != header_.size()) {
    fail("too few fields: " + std::to_string(field) + " of " + std::to_string(header_.size()) +
         " (a short or truncated row)" +
         (delimiter_ == ',' && header_.size() > 1 && line.find(';') != std::string_view::npos
              ? std::string("; the row holds ';': a decimal comma under ',' delimiters cannot be told from "
                            "a delimiter: separate the fields with ';' (--delimiter semicolon)")
              : std::string()));
  }
}

bool CsvReader::read_row() {
  if (has_pending_) {
    // The headerless input's first data line, read by the constructor (so line_ is still its number).
    has_pending_ = false;
    parse_row(pending_);
    return true;
  }
  std::string_view line;
  do {
    if (!next_line(line)) return false;
  } while (skippable(line));
  parse_row(line);
  return true;
}

}  // namespace accelid
