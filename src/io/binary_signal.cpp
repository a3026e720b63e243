#include "accelid/io/binary_signal.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

#include "accelid/io/csv_writer.hpp"
#include "write_error.hpp"

namespace accelid {
namespace {

constexpr std::size_t kBufferBytes = 1 << 16;
constexpr char kNpyMagic[] = "\x93NUMPY";
constexpr std::size_t kNpyMagicBytes = 6;

// The files are little-endian; on a big-endian host every value is byte-swapped on the way in and out.
std::uint64_t to_little_endian(std::uint64_t bits) noexcept {
  if constexpr (std::endian::native == std::endian::little) {
    return bits;
  } else {
    std::uint64_t out = 0;
    for (int i = 0; i < 8; ++i) out |= ((bits >> (8 * i)) & 0xffu) << (8 * (7 - i));
    return out;
  }
}

double load_double(const char* bytes) noexcept {
  std::uint64_t bits = 0;
  std::memcpy(&bits, bytes, sizeof bits);
  return std::bit_cast<double>(to_little_endian(bits));
}

void store_double(double value, char* bytes) noexcept {
  const std::uint64_t bits = to_little_endian(std::bit_cast<std::uint64_t>(value));
  std::memcpy(bytes, &bits, sizeof bits);
}

// ---- the .npy header dict: {'descr': '<f8', 'fortran_order': False, 'shape': (N, C), } -------------------
class NpyDictParser {
 public:
  NpyDictParser(std::string_view text, std::uint64_t base, std::string_view source)
      : text_(text), base_(base), source_(source) {}

  NpyHeader parse() {
    NpyHeader header;
    bool have_descr = false, have_order = false, have_shape = false;
    expect('{');
    while (true) {
      skip_blanks();
      if (peek() == '}') break;
      const std::size_t key_at = pos_;
      const std::string key = quoted();
      expect(':');
      skip_blanks();
      if (key == "descr") {
        const std::size_t at = pos_;
        const std::string descr = quoted();
        if (descr != "<f8" && descr != "<d") {
          fail(at,
               "dtype '" + descr +
                   "' is not supported: only float64 little-endian ('<f8'); convert with "
                   "numpy's astype('<f8')");
        }
        have_descr = true;
      } else if (key == "fortran_order") {
        const std::size_t at = pos_;
        const std::string word = identifier();
        if (word == "True")
          fail(at,
               "fortran_order True (column-major) is not supported: save a C-order array "
               "(numpy.ascontiguousarray)");
        if (word != "False") fail(at, "fortran_order must be True or False, not '" + word + "'");
        have_order = true;
      } else if (key == "shape") {
        parse_shape(header);
        have_shape = true;
      } else {
        fail(key_at, "unexpected key '" + key + "' in the header (expected descr, fortran_order, shape)");
      }
      skip_blanks();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() != '}') fail(pos_, "expected ',' or '}' in the header dict");
    }
    if (!have_descr) fail(pos_, "the header has no 'descr' (dtype)");
    if (!have_order) fail(pos_, "the header has no 'fortran_order'");
    if (!have_shape) fail(pos_, "the header has no 'shape'");
    return header;
  }

 private:
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void skip_blanks() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\n')) ++pos_;
  }
  void expect(char c) {
    skip_blanks();
    if (peek() != c) fail(pos_, std::string("expected '") + c + "' in the header dict");
    ++pos_;
  }
  std::string quoted() {
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail(pos_, "expected a quoted key or string in the header dict");
    const std::size_t end = text_.find(quote, pos_ + 1);
    if (end == std::string_view::npos) fail(pos_, "unterminated string in the header dict");
    std::string out(text_.substr(pos_ + 1, end - pos_ - 1));
    pos_ = end + 1;
    return out;
  }
  std::string identifier() {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && std::isalpha(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return std::string(text_.substr(start, pos_ - start));
  }
  std::uint64_t integer() {
    skip_blanks();
    const std::size_t start = pos_;
    std::uint64_t value = 0;
    while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') {
      const auto digit = static_cast<std::uint64_t>(text_[pos_] - '0');
      if (value > (std::numeric_limits<std::uint64_t>::max() - digit) / 10)
        fail(start, "shape entry too large");
      value = value * 10 + digit;
      ++pos_;
    }
    if (pos_ == start) fail(start, "expected a non-negative integer in 'shape'");
    if (peek() == 'L') ++pos_;  // Python 2 long literal, as old numpy wrote
    return value;
  }
  void parse_shape(NpyHeader& header) {
    const std::size_t at = pos_;
    expect('(');
    std::vector<std::uint64_t> dims;
    while (true) {
      skip_blanks();
      if (peek() == ')') break;
      dims.push_back(integer());
      skip_blanks();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() != ')') fail(pos_, "expected ',' or ')' in 'shape'");
    }
    ++pos_;
    if (dims.empty() || dims.size() > 2) {
      fail(at, "shape with " + std::to_string(dims.size()) + " dimensions: expected (N,) or (N, C)");
    }
    header.rows = dims[0];
    header.one_dimensional = dims.size() == 1;
    header.columns = header.one_dimensional ? 1 : dims[1];
    if (header.columns == 0) fail(at, "shape (N, 0): a table needs at least one column");
  }
  [[noreturn]] void fail(std::size_t at, const std::string& problem) const {
    throw BinaryFormatError(source_, base_ + at, problem);
  }

  std::string_view text_;
  std::uint64_t base_;
  std::string_view source_;
  std::size_t pos_ = 0;
};

}  // namespace

BinaryFormatError::BinaryFormatError(std::string_view source, std::uint64_t offset, std::string_view problem)
    : std::runtime_error(std::string(source) + ": byte " + std::to_string(offset) + ": " +
                         std::string(problem)),
      offset_(offset) {}

NpyHeader read_npy_header(std::istream& in, std::string_view source) {
  char prefix[kNpyMagicBytes + 2];
  in.read(prefix, sizeof prefix);
  const auto got = static_cast<std::size_t>(in.gcount());
  const std::size_t magic_seen = std::min(got, kNpyMagicBytes);
  if (std::memcmp(prefix, kNpyMagic, magic_seen) != 0 || got < kNpyMagicBytes) {
    throw BinaryFormatError(source, 0, "not an .npy file (no \\x93NUMPY magic at the start)");
  }
  if (got < sizeof prefix) throw BinaryFormatError(source, got, "file ends inside the .npy preamble");
  const int major = static_cast<unsigned char>(prefix[6]);
  const int minor = static_cast<unsigned char>(prefix[7]);
  if (major < 1 || major > 3 || minor != 0) {
    throw BinaryFormatError(source, 6,
                            ".npy format version " + std::to_string(major) + "." + std::to_string(minor) +
                                " is not supported (1.0, 2.0 and 3.0 are)");
  }
  const std::size_t length_bytes = major == 1 ? 2 : 4;
  unsigned char length_field[4] = {0, 0, 0, 0};
  in.read(reinterpret_cast<char*>(length_field), static_cast<std::streamsize>(length_bytes));
  if (static_cast<std::size_t>(in.gcount()) != length_bytes) {
    throw BinaryFormatError(source, sizeof prefix, "file ends inside the .npy header length");
  }
  std::uint64_t header_length = 0;
  for (std::size_t i = 0; i < length_bytes; ++i) header_length |= std::uint64_t{length_field[i]} << (8 * i);
  const std::uint64_t text_offset = sizeof prefix + length_bytes;
  if (header_length == 0 || header_length > (1u << 20)) {
    throw BinaryFormatError(source, sizeof prefix,
                            "implausible .npy header length " + std::to_string(header_length));
  }
  std::string text(static_cast<std::size_t>(header_length), '\0');
  in.read(text.data(), static_cast<std::streamsize>(header_length));
  const auto text_got = static_cast<std::uint64_t>(in.gcount());
  if (text_got != header_length) {
    throw BinaryFormatError(
        source, text_offset + text_got,
        "file ends inside the .npy header (" + std::to_string(header_length) + " bytes declared)");
  }
  NpyHeader header = NpyDictParser(text, text_offset, source).parse();
  header.data_offset = text_offset + header_length;
  return header;
}

std::string npy_header(std::uint64_t rows, std::uint64_t columns, bool one_dimensional) {
  std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (" + std::to_string(rows) +
      (one_dimensional ? std::string(",") : ", " + std::to_string(columns)) + "), }";
  const std::size_t preamble = kNpyMagicBytes + 2 + 2;
  // Room for any uint64 row and column counts; the total is a multiple of 64 (numpy's alignment).
  std::string out(kNpyMagic, kNpyMagicBytes);
  out += '\x01';
  out += '\x00';
  const std::size_t header_length = kNpyHeaderBytes - preamble;
  out += static_cast<char>(header_length & 0xff);
  out += static_cast<char>(header_length >> 8);
  dict.resize(header_length - 1, ' ');
  out += dict;
  out += '\n';
  return out;
}

// ---- reading ------------------------------------------------------------------------------------------------

BinaryTableReader::BinaryTableReader(std::istream& in, std::string source, BinaryLayout layout,
                                     std::size_t raw_columns)
    : in_(in), source_(std::move(source)), buffer_(kBufferBytes) {
  if (layout == BinaryLayout::kNpy) {
    const NpyHeader header = read_npy_header(in_, source_);
    // A row is buffered whole: a header alone must not make us allocate (or overflow computing) its size.
    if (header.columns > kMaxColumns) {
      throw BinaryFormatError(source_, header.data_offset,
                              "shape has " + std::to_string(header.columns) + " columns (more than " +
                                  std::to_string(kMaxColumns) + ")");
    }
    columns_ = static_cast<std::size_t>(header.columns);
    rows_ = header.rows;
    one_dimensional_ = header.one_dimensional;
    offset_ = header.data_offset;
  } else {
    if (raw_columns == 0 || raw_columns > kMaxColumns) {
      throw std::invalid_argument("raw_columns = " + std::to_string(raw_columns) + ": must be 1 to " +
                                  std::to_string(kMaxColumns));
    }
    columns_ = raw_columns;
  }
  if (columns_ * sizeof(double) > buffer_.size()) buffer_.resize(columns_ * sizeof(double));
}

void BinaryTableReader::fail(std::uint64_t offset, const std::string& problem) const {
  throw BinaryFormatError(source_, offset, problem);
}

// Makes at least `bytes` available from begin_; false if the input ends first (what there is stays buffered).
bool BinaryTableReader::fill(std::size_t bytes) {
  if (end_ - begin_ >= bytes) return true;
  std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
  end_ -= begin_;
  begin_ = 0;
  while (end_ < bytes) {
    in_.read(buffer_.data() + end_, static_cast<std::streamsize>(buffer_.size() - end_));
    const auto got = static_cast<std::size_t>(in_.gcount());
    if (got == 0) return false;
    end_ += got;
  }
  return true;
}

bool BinaryTableReader::read_row(std::span<double> row) {
  if (row.size() != columns_)
    throw std::invalid_argument("BinaryTableReader::read_row: row size != columns()");
  const std::size_t row_bytes = columns_ * sizeof(double);
  if (rows_ && rows_read_ == *rows_) {
    if (fill(1))
      fail(offset_, "bytes after the " + std::to_string(*rows_) + " rows the .npy header declares");
    return false;
  }
  if (!fill(row_bytes)) {
    const std::size_t left = end_ - begin_;
    if (left == 0 && !rows_) return false;
    const std::string where = "row " + std::to_string(rows_read_ + 1) + ": ";
    if (left == 0) {
      fail(offset_,
           where + "file ends after " + std::to_string(rows_read_) + " of the " + std::to_string(*rows_) +
               " rows the .npy header declares (truncated)");
    }
    fail(offset_ + left,
         where + "file ends inside the row (" + std::to_string(left) + " of " + std::to_string(row_bytes) +
             " bytes; truncated)");
  }
  const char* bytes = buffer_.data() + begin_;
  for (std::size_t i = 0; i < columns_; ++i) row[i] = load_double(bytes + i * sizeof(double));
  begin_ += row_bytes;
  offset_ += row_bytes;
  ++rows_read_;
  return true;
}

BinarySignalReader::BinarySignalReader(std::istream& in, std::string source, BinaryLayout layout,
                                       std::optional<double> dt)
    : table_(in, std::move(source), layout, 1), clock_(dt) {
  if (table_.columns() > 2) {
    throw BinaryFormatError(table_.source(), 0,
                            std::to_string(table_.columns()) +
                                " columns: expected 1 (the samples, with dt) or 2 "
                                "(t, alpha)");
  }
  if (table_.columns() == 1 && !dt) {
    throw std::invalid_argument(
        "dt: a single-column binary input holds no time stamps; the sampling interval "
        "must be given");
  }
}

bool BinarySignalReader::next(SignalSample& sample) {
  const std::span<double> row(row_, table_.columns());
  const std::uint64_t offset = table_.rows_read();  // the row's 0-based index
  const std::uint64_t byte = table_.offset();
  if (!table_.read_row(row)) return false;
  sample.line = static_cast<std::size_t>(table_.rows_read());
  sample.reference.fill(std::numeric_limits<double>::quiet_NaN());
  sample.missing_before = 0;
  sample.step = std::numeric_limits<double>::quiet_NaN();
  if (table_.columns() == 1) {
    sample.t = static_cast<double>(offset) * *clock_.dt();
    sample.alpha = row_[0];
  } else {
    sample.t = row_[0];
    sample.alpha = row_[1];
    const std::optional<std::size_t> missing = clock_.advance(sample.t);
    if (!missing) {
      throw BinaryFormatError(table_.source(), byte,
                              "row " + std::to_string(sample.line) + ": " + clock_.problem());
    }
    sample.missing_before = *missing;
    sample.step = clock_.step();
  }
  if (!std::isfinite(sample.alpha)) sample.alpha = std::numeric_limits<double>::quiet_NaN();
  return true;
}

// ---- writing ------------------------------------------------------------------------------------------------

BinaryTableWriter::BinaryTableWriter(std::FILE* out, BinaryLayout layout, std::size_t columns,
                                     bool flush_each_row)
    : out_(out),
      layout_(layout),
      columns_(columns),
      flush_each_row_(flush_each_row && layout == BinaryLayout::kRawF64) {
  if (columns_ == 0) throw std::invalid_argument("columns = 0: a table needs at least one column");
  buffer_.resize(std::max(kBufferBytes, columns_ * sizeof(double)));
  if (layout_ == BinaryLayout::kNpy) {
    // A regular file can take the header now and the row count later; a pipe cannot be rewound.
    seekable_ = std::ftell(out_) == 0 && std::fseek(out_, 0, SEEK_SET) == 0;
    if (seekable_) {
      const std::string header = npy_header(0, columns_);
      write(header.data(), header.size());
    }
  }
}

BinaryTableWriter::~BinaryTableWriter() {
  try {
    if (!finished_) finish();
  } catch (...) {
    // A destructor must not throw; an explicit finish() reports the failure.
  }
}

using detail::raise_write_error;

void BinaryTableWriter::write(const char* data, std::size_t size) {
  if (size > 0 && std::fwrite(data, 1, size, out_) != size) raise_write_error(out_);
}

void BinaryTableWriter::flush_buffer() {
  write(buffer_.data(), used_);
  used_ = 0;
  if (std::fflush(out_) != 0) raise_write_error(out_);
}

BinaryTableWriter& BinaryTableWriter::add(double value) {
  if (in_row_ == columns_)
    throw std::logic_error("BinaryTableWriter::add: more values than columns in a row");
  // end_row() leaves room for a whole row, so a value always fits.
  store_double(value, buffer_.data() + used_);
  used_ += sizeof(double);
  ++in_row_;
  return *this;
}

void BinaryTableWriter::end_row() {
  if (in_row_ != columns_) {
    throw std::logic_error("BinaryTableWriter::end_row: " + std::to_string(in_row_) + " values for " +
                           std::to_string(columns_) + " columns");
  }
  in_row_ = 0;
  ++rows_;
  if (flush_each_row_) flush_buffer();
  // Room for the next row: write the block out, or (an .npy to a pipe, which keeps everything until finish())
  // grow the buffer.
  if (used_ + columns_ * sizeof(double) > buffer_.size()) {
    if (layout_ == BinaryLayout::kNpy && !seekable_) {
      buffer_.resize(2 * buffer_.size());
    } else {
      flush_buffer();
    }
  }
}

void BinaryTableWriter::finish() {
  finished_ = true;
  if (layout_ == BinaryLayout::kNpy && !seekable_) {
    const std::string header = npy_header(rows_, columns_);
    write(header.data(), header.size());
  }
  flush_buffer();
  if (layout_ == BinaryLayout::kNpy && seekable_) {
    const std::string header = npy_header(rows_, columns_);
    if (std::fseek(out_, 0, SEEK_SET) != 0) raise_write_error(out_);
    write(header.data(), header.size());
    if (std::fseek(out_, 0, SEEK_END) != 0 || std::fflush(out_) != 0) raise_write_error(out_);
  }
}

}  // namespace accelid
