// tests/binary_signal_test.cpp: the raw float64 and .npy tables (io/binary_signal.hpp) and the time-grid rules
// of their (t, alpha) reader (io/sample_clock.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "accelid/io/binary_signal.hpp"
#include "accelid/io/sample_clock.hpp"

namespace accelid {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Writes rows through BinaryTableWriter into a temporary FILE (seekable) or, with `pipe`, a FILE that cannot
// be rewound (a pipe: the .npy writer must buffer), and returns the bytes.
std::string write_table(BinaryLayout layout, const std::vector<std::vector<double>>& rows,
                        std::size_t columns, bool pipe = false) {
  std::string bytes;
  if (!pipe) {
    std::FILE* file = std::tmpfile();
    {
      BinaryTableWriter writer(file, layout, columns);
      for (const auto& row : rows) {
        for (const double v : row) writer.add(v);
        writer.end_row();
      }
      writer.finish();
    }
    std::rewind(file);
    char chunk[4096];
    std::size_t got = 0;
    while ((got = std::fread(chunk, 1, sizeof chunk, file)) > 0) bytes.append(chunk, got);
    std::fclose(file);
    return bytes;
  }
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  std::FILE* writer_end = ::fdopen(fds[1], "wb");
  {
    BinaryTableWriter writer(writer_end, layout, columns);
    for (const auto& row : rows) {
      for (const double v : row) writer.add(v);
      writer.end_row();
    }
    writer.finish();
  }
  std::fclose(writer_end);
  char chunk[4096];
  ssize_t got = 0;
  while ((got = ::read(fds[0], chunk, sizeof chunk)) > 0) bytes.append(chunk, static_cast<std::size_t>(got));
  ::close(fds[0]);
  return bytes;
}

std::vector<std::vector<double>> read_table(const std::string& bytes, BinaryLayout layout,
                                            std::size_t columns = 1) {
  std::istringstream in(bytes);
  BinaryTableReader reader(in, "t.bin", layout, columns);
  std::vector<std::vector<double>> rows;
  std::vector<double> row(reader.columns());
  while (reader.read_row(row)) rows.push_back(row);
  return rows;
}

// The message of the BinaryFormatError `f` throws, or "" (with a failure) if it throws none.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const BinaryFormatError& e) { return e.what(); }
  ADD_FAILURE() << "no BinaryFormatError";
  return "";
}

std::string npy_bytes(const std::string& dict, const std::string& payload = "", char major = '\x01') {
  std::string header = dict;
  const std::size_t preamble = major == '\x01' ? 10 : 12;
  while ((preamble + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out("\x93NUMPY", 6);
  out += major;
  out += '\x00';
  const std::size_t n = header.size();
  out += static_cast<char>(n & 0xff);
  out += static_cast<char>((n >> 8) & 0xff);
  if (major != '\x01') out += std::string(2, '\0');
  return out + header + payload;
}

std::string doubles(const std::vector<double>& values) {
  std::string out(values.size() * 8, '\0');
  for (std::size_t i = 0; i < values.size(); ++i) std::memcpy(out.data() + 8 * i, &values[i], 8);  // x86: LE
  return out;
}

const std::vector<std::vector<double>> kRows{{0.0, 1.5, -2.25}, {0.1, kNaN, 1e300}, {0.2, -0.0, 5e-324}};

// ---- round trips ---------------------------------------------------------------------------------------------

TEST(BinaryTable, RawAndNpyRoundTripsAreBitExact) {
  for (const BinaryLayout layout : {BinaryLayout::kRawF64, BinaryLayout::kNpy}) {
    for (const bool pipe : {false, true}) {
      SCOPED_TRACE((layout == BinaryLayout::kNpy ? "npy" : "raw") + std::string(pipe ? " pipe" : " file"));
      const std::string bytes = write_table(layout, kRows, 3, pipe);
      const auto back = read_table(bytes, layout, 3);
      ASSERT_EQ(back.size(), kRows.size());
      for (std::size_t r = 0; r < kRows.size(); ++r) {
        for (std::size_t c = 0; c < 3; ++c) {
          EXPECT_EQ(std::memcmp(&back[r][c], &kRows[r][c], 8), 0)
              << r << "," << c;  // NaN, -0 and subnormals too
        }
      }
      if (layout == BinaryLayout::kRawF64) EXPECT_EQ(bytes.size(), 9u * 8u);
    }
  }
}

TEST(BinaryTable, NpyHeaderIsNumpysVersion1LayoutAlignedTo64) {
  const std::string bytes = write_table(BinaryLayout::kNpy, kRows, 3);
  ASSERT_GE(bytes.size(), kNpyHeaderBytes);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  const std::size_t length =
      static_cast<unsigned char>(bytes[8]) + 256u * static_cast<unsigned char>(bytes[9]);
  EXPECT_EQ((10 + length) % 64, 0u);
  EXPECT_EQ(bytes[10 + length - 1], '\n');
  EXPECT_NE(bytes.find("'descr': '<f8', 'fortran_order': False, 'shape': (3, 3), }"), std::string::npos);
  EXPECT_EQ(bytes.size(), kNpyHeaderBytes + 9 * 8);
  // The file-then-patch and the buffered-pipe writers give the same bytes.
  EXPECT_EQ(bytes, write_table(BinaryLayout::kNpy, kRows, 3, true));
}

TEST(BinaryTable, ReadsNumpyFilesOfVersions1To3AndOneDimensionalShapes) {
  for (const char major : {'\x01', '\x02', '\x03'}) {
    std::istringstream in(
        npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", doubles({4.0, 5.0}), major));
    BinaryTableReader reader(in, "v.npy", BinaryLayout::kNpy);
    EXPECT_EQ(reader.columns(), 1u);
    EXPECT_TRUE(reader.one_dimensional());
    EXPECT_EQ(reader.rows(), 2u);
    double v = 0.0;
    ASSERT_TRUE(reader.read_row({&v, 1}));
    EXPECT_EQ(v, 4.0);
    ASSERT_TRUE(reader.read_row({&v, 1}));
    EXPECT_EQ(v, 5.0);
    EXPECT_FALSE(reader.read_row({&v, 1}));
  }
  // Key order, double quotes, Python 2 longs and '<d' are all numpy's own spellings.
  const auto rows = read_table(
      npy_bytes("{\"shape\": (1L, 2L), \"fortran_order\": False, \"descr\": \"<d\"}", doubles({1.0, 2.0})),
      BinaryLayout::kNpy);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0], (std::vector<double>{1.0, 2.0}));
}

// ---- malformed files: the error names the file, the byte offset and the problem -----------------------------

TEST(BinaryTable, MalformedNpyHeadersAreNamedWithTheirOffset) {
  auto open = [](const std::string& bytes) {
    return error_of([&] {
      std::istringstream in(bytes);
      BinaryTableReader reader(in, "bad.npy", BinaryLayout::kNpy);
    });
  };
  EXPECT_EQ(open("PK\x03\x04 not numpy"),
            "bad.npy: byte 0: not an .npy file (no \\x93NUMPY magic at the start)");
  EXPECT_EQ(open(std::string("\x93NUM", 4)),
            "bad.npy: byte 0: not an .npy file (no \\x93NUMPY magic at the start)");
  EXPECT_NE(
      open(std::string("\x93NUMPY\x04\x00", 8)).find("byte 6: .npy format version 4.0 is not supported"),
      std::string::npos);
  EXPECT_NE(
      open(std::string("\x93NUMPY\x01\x00\x40", 9)).find("byte 8: file ends inside the .npy header length"),
      std::string::npos);
  EXPECT_NE(open(std::string("\x93NUMPY\x01\x00\x40\x00{'descr'", 17))
                .find("byte 17: file ends inside the .npy header"),
            std::string::npos);
  const std::string f4 = open(npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }"));
  EXPECT_NE(f4.find("bad.npy: byte 20: dtype '<f4' is not supported"), std::string::npos) << f4;
  EXPECT_NE(open(npy_bytes("{'descr': '>f8', 'fortran_order': False, 'shape': (2,), }")).find("dtype '>f8'"),
            std::string::npos);
  const std::string fortran = open(npy_bytes("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 2), }"));
  EXPECT_NE(fortran.find("byte 44: fortran_order True (column-major) is not supported"), std::string::npos)
      << fortran;
  EXPECT_NE(open(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2, 2), }"))
                .find("shape with 3 dimensions: expected (N,) or (N, C)"),
            std::string::npos);
  EXPECT_NE(open(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (), }"))
                .find("shape with 0 dimensions"),
            std::string::npos);
  EXPECT_NE(
      open(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 0), }")).find("shape (N, 0)"),
      std::string::npos);
  EXPECT_NE(open(npy_bytes("{'descr': '<f8', 'shape': (2,), }")).find("the header has no 'fortran_order'"),
            std::string::npos);
  EXPECT_NE(open(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), 'x': 1}"))
                .find("unexpected key 'x'"),
            std::string::npos);
  EXPECT_NE(open(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (a,), }"))
                .find("expected a non-negative integer"),
            std::string::npos);
}

TEST(BinaryTable, TruncatedAndOverlongPayloadsNameTheRowAndByte) {
  const std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 2), }";
  const std::size_t h = npy_bytes(dict).size();  // the data starts here; rows are 16 bytes
  ASSERT_EQ(h % 64, 0u);
  auto read_all = [](const std::string& bytes, BinaryLayout layout, std::size_t columns) {
    return error_of([&] { read_table(bytes, layout, columns); });
  };
  auto at = [](std::size_t byte) { return "t.bin: byte " + std::to_string(byte) + ": "; };
  // 2.5 of 3 rows: the file ends inside row 3, 8 bytes into it.
  EXPECT_EQ(read_all(npy_bytes(dict, doubles({1, 2, 3, 4, 5})), BinaryLayout::kNpy, 2),
            at(h + 40) + "row 3: file ends inside the row (8 of 16 bytes; truncated)");
  // 2 whole rows of 3.
  EXPECT_EQ(read_all(npy_bytes(dict, doubles({1, 2, 3, 4})), BinaryLayout::kNpy, 2),
            at(h + 32) + "row 3: file ends after 2 of the 3 rows the .npy header declares (truncated)");
  // One value too many.
  EXPECT_EQ(read_all(npy_bytes(dict, doubles({1, 2, 3, 4, 5, 6, 7})), BinaryLayout::kNpy, 2),
            at(h + 48) + "bytes after the 3 rows the .npy header declares");
  // Raw: 5 values in rows of 2, and a value cut to 3 bytes.
  EXPECT_EQ(read_all(doubles({1, 2, 3, 4, 5}), BinaryLayout::kRawF64, 2),
            at(40) + "row 3: file ends inside the row (8 of 16 bytes; truncated)");
  EXPECT_EQ(read_all(doubles({1, 2}).substr(0, 11), BinaryLayout::kRawF64, 1),
            at(11) + "row 2: file ends inside the row (3 of 8 bytes; truncated)");
  EXPECT_TRUE(read_table("", BinaryLayout::kRawF64, 1).empty());
}

// ---- the (t, alpha) reader --------------------------------------------------------------------------------

TEST(BinarySignal, OneColumnIsSamplesOnTheDtGridAndNeedsDt) {
  std::istringstream in(doubles({1.0, kNaN, 3.0}));
  BinarySignalReader reader(in, "s.f64", BinaryLayout::kRawF64, 0.5);
  SignalSample s;
  std::vector<double> t, alpha;
  while (reader.next(s)) {
    t.push_back(s.t);
    alpha.push_back(s.alpha);
    EXPECT_EQ(s.missing_before, 0u);
    EXPECT_TRUE(std::isnan(s.reference[0]));
  }
  EXPECT_EQ(t, (std::vector<double>{0.0, 0.5, 1.0}));
  EXPECT_EQ(alpha[0], 1.0);
  EXPECT_TRUE(std::isnan(alpha[1]));  // a gap
  std::istringstream again(doubles({1.0}));
  EXPECT_THROW(BinarySignalReader(again, "s.f64", BinaryLayout::kRawF64, std::nullopt),
               std::invalid_argument);
}

TEST(BinarySignal, TwoColumnsFollowTheCsvTimeRules) {
  const std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (4, 2), }";
  // t = 0, 0.1, 0.4 (two missing), 0.5; dt from the first step.
  std::istringstream in(npy_bytes(dict, doubles({0.0, 10.0, 0.1, 11.0, 0.4, 14.0, 0.5, 15.0})));
  BinarySignalReader reader(in, "ta.npy", BinaryLayout::kNpy, std::nullopt);
  SignalSample s;
  std::vector<std::size_t> missing;
  while (reader.next(s)) missing.push_back(s.missing_before);
  EXPECT_EQ(missing, (std::vector<std::size_t>{0, 0, 2, 0}));
  ASSERT_TRUE(reader.dt());
  EXPECT_DOUBLE_EQ(*reader.dt(), 0.1);
  // A step back, and an irregular step: named by row and byte (64 + 16 per row), the CSV reader's words.
  auto failure = [&](const std::vector<double>& values) {
    return error_of([&] {
      std::istringstream bad(npy_bytes(dict, doubles(values)));
      BinarySignalReader r(bad, "ta.npy", BinaryLayout::kNpy, std::nullopt);
      SignalSample x;
      while (r.next(x)) {}
    });
  };
  const std::size_t h = npy_bytes(dict).size();
  const std::string row3 = "ta.npy: byte " + std::to_string(h + 32) + ": row 3: ";
  EXPECT_EQ(failure({0.0, 1.0, 0.1, 1.0, 0.05, 1.0, 0.3, 1.0}),
            row3 + "time 0.05 goes backwards (previous row: 0.1); time must increase");
  EXPECT_EQ(failure({0.0, 1.0, 0.1, 1.0, 0.25, 1.0, 0.3, 1.0}).rfind(row3 + "irregular sampling", 0), 0u);
  EXPECT_EQ(failure({0.0, 1.0, kNaN, 1.0, 0.2, 1.0, 0.3, 1.0}),
            "ta.npy: byte " + std::to_string(h + 16) + ": row 2: time is missing or not finite");
  // Three columns are refused.
  EXPECT_NE(error_of([&] {
              std::istringstream three(npy_bytes(
                  "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 3), }", doubles({0, 1, 2})));
              BinarySignalReader r(three, "x.npy", BinaryLayout::kNpy, 0.1);
            }).find("3 columns: expected 1"),
            std::string::npos);
}

TEST(SampleClock, MissingSamplesJitterAndLimits) {
  SampleClock clock(0.1);
  EXPECT_EQ(clock.advance(0.0), 0u);
  EXPECT_EQ(clock.advance(0.1), 0u);
  EXPECT_EQ(clock.advance(0.40002), 2u);  // 3 dt within the 1e-3 jitter
  EXPECT_FALSE(clock.advance(0.46));
  EXPECT_NE(clock.problem().find("irregular sampling"), std::string::npos);
  EXPECT_FALSE(clock.advance(0.40002 + 0.1 * 2e7));
  EXPECT_NE(clock.problem().find("more than 1e7"), std::string::npos);
  EXPECT_EQ(clock.advance(0.50002), 0u);  // a rejected stamp does not move the clock
  EXPECT_THROW(SampleClock(0.0), std::invalid_argument);
  EXPECT_THROW(SampleClock{kNaN}, std::invalid_argument);
}

TEST(BinarySignal, AHeaderCannotAskForAHugeRow) {
  // 2^61 columns would overflow the row's byte count (8 bytes each); anything over kMaxColumns is refused.
  for (const std::uint64_t columns : {kMaxColumns + 1, std::uint64_t{1} << 61}) {
    std::istringstream in(npy_header(1, columns) + std::string(64, '\0'));
    try {
      BinaryTableReader reader(in, "h.npy", BinaryLayout::kNpy);
      ADD_FAILURE() << "accepted " << columns << " columns";
    } catch (const BinaryFormatError& e) {
      EXPECT_NE(std::string(e.what()).find("columns (more than 65536)"), std::string::npos) << e.what();
    }
  }
  std::istringstream in(npy_header(1, 3) + std::string(24, '\0'));
  BinaryTableReader reader(in, "h.npy", BinaryLayout::kNpy);
  EXPECT_EQ(reader.columns(), 3u);
}

}  // namespace
}  // namespace accelid
