// tests/cli_binary_test.cpp: `accelid estimate` with binary input and output (--input-format, --output-format):
// the same record as CSV, raw float64 and .npy gives the same numbers, bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "accelid/io/binary_signal.hpp"
#include "accelid/io/csv_reader.hpp"
#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;  // status as its numeric code
};

double status_code(const std::string& word) {
  const char* words[] = {
      "ok", "warmup", "gap", "outlier", "rank_deficient", "numerical_failure", "model_mismatch"};
  for (int i = 0; i < 7; ++i)
    if (word == words[i]) return i;
  ADD_FAILURE() << "unknown status " << word;
  return -1;
}

// Our CSV output: numbers in shortest round-trip form (strtod reads them back exactly), empty = NaN.
Table parse_csv(const std::string& text) {
  Table t;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  for (std::stringstream h(line); std::getline(h, line, ',');) t.header.push_back(line);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::size_t start = 0;
    for (std::size_t c = 0; c < t.header.size(); ++c) {
      const std::size_t comma = line.find(',', start);
      const std::string field =
          line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      start = comma + 1;
      if (t.header[c] == "status") {
        row.push_back(status_code(field));
      } else {
        row.push_back(field.empty() ? kNaN : std::strtod(field.c_str(), nullptr));
      }
    }
    t.rows.push_back(row);
  }
  return t;
}

std::vector<std::vector<double>> read_binary(const std::filesystem::path& path, BinaryLayout layout,
                                             std::size_t columns) {
  std::ifstream in(path, std::ios::binary);
  BinaryTableReader reader(in, path.string(), layout, columns);
  std::vector<std::vector<double>> rows;
  std::vector<double> row(reader.columns());
  while (reader.read_row(row)) rows.push_back(row);
  return rows;
}

void write_binary(const std::filesystem::path& path, BinaryLayout layout,
                  const std::vector<std::vector<double>>& rows, std::size_t columns) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  ASSERT_NE(file, nullptr);
  {
    BinaryTableWriter writer(file, layout, columns);
    for (const auto& row : rows) {
      for (std::size_t c = 0; c < columns; ++c) writer.add(row[c]);
      writer.end_row();
    }
    writer.finish();
  }
  std::fclose(file);
}

bool same_bits(double a, double b) {
  return std::isnan(a) ? std::isnan(b) : std::memcmp(&a, &b, sizeof a) == 0;
}

void expect_same(const std::vector<std::vector<double>>& expected,
                 const std::vector<std::vector<double>>& actual, const std::string& what,
                 bool skip_time = false) {
  ASSERT_EQ(expected.size(), actual.size()) << what;
  for (std::size_t r = 0; r < expected.size(); ++r) {
    ASSERT_EQ(expected[r].size(), actual[r].size()) << what;
    for (std::size_t c = skip_time ? 1 : 0; c < expected[r].size(); ++c) {
      ASSERT_TRUE(same_bits(expected[r][c], actual[r][c]))
          << what << ": row " << r << " column " << c << ": " << expected[r][c] << " vs " << actual[r][c];
    }
  }
}

// A simulated record with dropouts (empty alpha cells) and its (t, alpha) columns.
struct Record {
  std::filesystem::path csv;
  std::vector<std::vector<double>> t_alpha;
};

const Record& record() {
  static const Record r = [] {
    Record out;
    out.csv = temp_dir() / "binary-input.csv";
    const CommandResult sim =
        run_accelid("simulate --duration 300 --set dropout_rate=0.02 --seed 11 -o " + out.csv.string());
    EXPECT_EQ(sim.exit_code, 0) << sim.err;
    std::ifstream in(out.csv);
    CsvReader csv(in, out.csv.string());
    csv.select({csv.require_column("t"), csv.require_column("alpha")});
    while (csv.read_row()) out.t_alpha.push_back({csv.value(0), csv.value(1)});
    return out;
  }();
  return r;
}

TEST(CliBinary, NpyAndRawInputAndOutputAgreeWithCsvBitForBit) {
  const Record& rec = record();
  ASSERT_GT(rec.t_alpha.size(), 2000u);
  const auto dir = temp_dir();
  const auto npy_in = dir / "binary-input.npy", f64_in = dir / "binary-input.f64";
  write_binary(npy_in, BinaryLayout::kNpy, rec.t_alpha, 2);
  std::vector<std::vector<double>> samples;
  for (const auto& row : rec.t_alpha) samples.push_back({row[1]});
  write_binary(f64_in, BinaryLayout::kRawF64, samples, 1);

  for (const std::string method : {"kalman --q-r 1e-4 --gate 30", "lsq --window-periods 1"}) {
    SCOPED_TRACE(method);
    const CommandResult csv = run_accelid("estimate --method " + method + kParams + rec.csv.string());
    ASSERT_EQ(csv.exit_code, 0) << csv.err;
    const Table expected = parse_csv(csv.out);
    ASSERT_EQ(expected.rows.size(), rec.t_alpha.size());
    const std::size_t columns = expected.header.size();

    // npy (t, alpha) in -> npy out, by extension.
    const auto npy_out = dir / "out.npy";
    CommandResult r =
        run_accelid("estimate --method " + method + kParams + npy_in.string() + " -o " + npy_out.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    expect_same(expected.rows, read_binary(npy_out, BinaryLayout::kNpy, 0), "npy -> npy");

    // CSV in -> raw float64 on stdout (a pipe to the shell's file), format by flag.
    r = run_accelid("estimate --output-format f64 --method " + method + kParams + rec.csv.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto raw_out = dir / "out.f64";
    write_file(raw_out, r.out);
    expect_same(expected.rows, read_binary(raw_out, BinaryLayout::kRawF64, columns), "csv -> f64");

    // .npy to stdout: not seekable, so buffered and written at the end; the same bytes as the file.
    r = run_accelid("estimate --output-format npy --method " + method + kParams + npy_in.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out, read_file(npy_out));

    // Raw samples from stdin with --dt: the time column is i dt, the estimates are the same bits.
    r = run_accelid("estimate --input-format f64 --dt 0.1 --output-format npy --method " + method + kParams +
                        "-o " + npy_out.string() + " -",
                    read_file(f64_in));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto from_raw = read_binary(npy_out, BinaryLayout::kNpy, 0);
    expect_same(expected.rows, from_raw, "f64 -> npy", /*skip_time=*/true);
    for (std::size_t i = 0; i < from_raw.size(); i += 997)
      EXPECT_NEAR(from_raw[i][0], expected.rows[i][0], 1e-9);
  }
}

TEST(CliBinary, BadBinaryInputIsNamedWithFileAndByte) {
  const Record& rec = record();
  const auto dir = temp_dir();
  const auto npy = dir / "truncated.npy";
  write_binary(npy, BinaryLayout::kNpy, rec.t_alpha, 2);
  std::string bytes = read_file(npy);
  bytes.resize(bytes.size() - 12);  // the last row loses 12 of its 16 bytes
  write_file(npy, bytes);
  CommandResult r = run_accelid("estimate --method kalman" + kParams + npy.string());
  EXPECT_EQ(r.exit_code, 1);
  const std::string where = npy.string() + ": byte " + std::to_string(bytes.size()) + ": row " +
      std::to_string(rec.t_alpha.size()) + ": file ends inside the row (4 of 16 bytes; truncated)";
  EXPECT_NE(r.err.find(where), std::string::npos) << r.err;
  // Every row before it was estimated and written.
  EXPECT_EQ(count_lines(r.out), rec.t_alpha.size());

  r = run_accelid("estimate --input-format f64 --method kalman" + kParams + "-", "");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("give --dt"), std::string::npos) << r.err;

  r = run_accelid("estimate --input-format npy --method kalman" + kParams + "-", "t,alpha\n0,1\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("<stdin>: byte 0: not an .npy file"), std::string::npos) << r.err;

  r = run_accelid("estimate --follow --output-format npy --method kalman" + kParams + "-",
                  read_file(rec.csv));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--follow with .npy output"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace accelid::test
