// CsvLayout (csv_reader.hpp): a logger's preamble (skip_lines) and headerless data (no_header), through
// CsvReader and SignalReader; messages keep naming the file's own line numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "accelid/io/csv_reader.hpp"
#include "accelid/io/signal_reader.hpp"

namespace accelid {
namespace {

TEST(CsvLayout, SkipLinesThenHeader) {
  std::istringstream in("logger v1, 1000 Hz\nwhatever: 3\nt,alpha\n0,1\n0.5,2\n");
  CsvReader reader(in, "in.csv", CsvLayout{.skip_lines = 2});
  EXPECT_EQ(reader.header(), (std::vector<std::string>{"t", "alpha"}));
  reader.select({reader.require_column("t"), reader.require_column("alpha")});
  ASSERT_TRUE(reader.read_row());
  EXPECT_EQ(reader.line(), 4u);
  EXPECT_EQ(reader.value(1), 1.0);
}

TEST(CsvLayout, HeaderlessColumnsByPositionFirstLineIsARow) {
  std::istringstream in(
      "trigger_start_deg, sample_rate, duration_sec\n90, 1000, 5 \n-90.36\n\n# note\n-90.64\n");
  CsvReader reader(in, "raw.txt", CsvLayout{.skip_lines = 2, .no_header = true});
  EXPECT_EQ(reader.header(), (std::vector<std::string>{"1"}));
  reader.select({0});
  std::vector<double> values;
  std::vector<std::size_t> lines;
  while (reader.read_row()) {
    values.push_back(reader.value(0));
    lines.push_back(reader.line());
  }
  EXPECT_EQ(values, (std::vector<double>{-90.36, -90.64}));
  EXPECT_EQ(lines, (std::vector<std::size_t>{3, 6}));
}

TEST(CsvLayout, ErrorsNameTheFilesLine) {
  const auto error = [](const std::string& text, CsvLayout layout) -> std::string {
    try {
      std::istringstream in(text);
      CsvReader reader(in, "raw.txt", layout);
      reader.select({0});
      while (reader.read_row()) {}
    } catch (const CsvError& e) { return e.what(); }
    return {};
  };
  EXPECT_NE(error("a\nb\n1\nx\n", {.skip_lines = 2, .no_header = true}).find("raw.txt:4:"),
            std::string::npos);
  EXPECT_NE(error("a\nb\nx\n", {.skip_lines = 2, .no_header = true}).find("raw.txt:3:"), std::string::npos);
  EXPECT_NE(error("1\n2\n1,2\n", {.no_header = true}).find("raw.txt:3: too many fields"), std::string::npos);
  EXPECT_NE(error("only one\n", {.skip_lines = 2}).find("lines to skip"), std::string::npos);
  EXPECT_NE(error("a\nb\n", {.skip_lines = 2, .no_header = true}).find("no data line"), std::string::npos);
}

std::vector<SignalSample> read_signal(const std::string& text, CsvLayout layout, std::optional<double> dt) {
  std::istringstream in(text);
  SignalColumns columns;
  columns.layout = layout;
  SignalReader reader(in, "raw.txt", columns, dt);
  std::vector<SignalSample> samples;
  SignalSample sample;
  while (reader.next(sample)) samples.push_back(sample);
  return samples;
}

TEST(CsvLayout, HeaderlessSignalOneColumnIsOnTheDtGrid) {
  const auto samples = read_signal("pre\n1\n2\nnan\n4\n", {.skip_lines = 1, .no_header = true}, 0.001);
  ASSERT_EQ(samples.size(), 4u);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    EXPECT_DOUBLE_EQ(samples[k].t, 0.001 * static_cast<double>(k));
    EXPECT_EQ(samples[k].missing_before, 0u);
    EXPECT_EQ(samples[k].line, k + 2);
  }
  EXPECT_TRUE(std::isnan(samples[2].alpha));  // a gap stays a gap
  EXPECT_EQ(samples[3].alpha, 4.0);
  // Without dt the grid is unknown: refused (the CLI says "give --dt").
  EXPECT_THROW(read_signal("1\n2\n", {.no_header = true}, std::nullopt), std::invalid_argument);
}

TEST(CsvLayout, HeaderlessSignalTwoColumnsAreTimeAndSignal) {
  const auto samples = read_signal("0,5\n0.1,6\n0.3,7\n", {.no_header = true}, std::nullopt);
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_EQ(samples[2].t, 0.3);
  EXPECT_EQ(samples[2].alpha, 7.0);
  EXPECT_EQ(samples[2].missing_before, 1u);  // the time rules hold as with a header
  try {
    read_signal("pre\n0,1,2\n", {.skip_lines = 1, .no_header = true}, std::nullopt);
    FAIL() << "three headerless columns must be refused";
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("raw.txt:2: a headerless input has one column"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace accelid
