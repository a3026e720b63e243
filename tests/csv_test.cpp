#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/io/number_parse.hpp"
#include "accelid/io/signal_reader.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

// Writes rows through CsvWriter into memory (open_memstream) and returns the text.
template <typename Fill>
std::string write_to_string(Fill fill) {
  char* data = nullptr;
  std::size_t size = 0;
  std::FILE* memory = open_memstream(&data, &size);
  {
    CsvWriter writer(memory);
    fill(writer);
    writer.flush();
  }
  std::fclose(memory);
  std::string text(data, size);
  std::free(data);
  return text;
}

std::string reader_error(const std::string& text) {
  try {
    std::istringstream in(text);
    CsvReader reader(in, "in.csv");
    reader.select({reader.require_column("t"), reader.require_column("alpha")});
    while (reader.read_row()) {}
  } catch (const CsvError& e) { return e.what(); }
  return {};
}

TEST(Csv, RoundTripIsExactIncludingGaps) {
  const std::uint64_t seed = test::test_seed(3);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1e3);
  std::vector<double> values(2000);
  for (auto& v : values) v = normal(rng) * std::pow(10.0, static_cast<double>(rng() % 40) - 20.0);
  values[5] = std::numeric_limits<double>::quiet_NaN();
  values[6] = std::numeric_limits<double>::denorm_min();
  values[7] = -0.0;
  const std::string text = write_to_string([&](CsvWriter& w) {
    w.write_header({"t", "alpha"});
    for (std::size_t i = 0; i < values.size(); ++i)
      w.add(static_cast<double>(i) * 0.1).add(values[i]).end_row();
  });
  std::istringstream in(text);
  CsvReader reader(in, "memory");
  reader.select({0, 1});
  std::size_t i = 0;
  while (reader.read_row()) {
    ASSERT_LT(i, values.size());
    EXPECT_EQ(reader.value(0), static_cast<double>(i) * 0.1);
    if (std::isnan(values[i]))
      EXPECT_TRUE(std::isnan(reader.value(1)));
    else
      EXPECT_EQ(reader.value(1), values[i]) << "row " << i;
    EXPECT_EQ(reader.line(), i + 2);
    ++i;
  }
  EXPECT_EQ(i, values.size());
}

TEST(Csv, CommentsBlankLinesCrlfAndColumnsByName) {
  std::istringstream in(
      "# a comment\r\n\r\nalpha, t ,extra\r\n1.5,0,x\r\n\r\n# mid comment\n,0.1,y\nnan,0.2,z");
  CsvReader reader(in, "memory");
  reader.select({reader.require_column("t"), reader.require_column("alpha")});
  ASSERT_TRUE(reader.read_row());
  EXPECT_EQ(reader.value(0), 0.0);
  EXPECT_EQ(reader.value(1), 1.5);
  EXPECT_EQ(reader.line(), 4u);
  ASSERT_TRUE(reader.read_row());
  EXPECT_TRUE(std::isnan(reader.value(1)));  // empty cell = gap, kept
  EXPECT_EQ(reader.line(), 7u);
  ASSERT_TRUE(reader.read_row());  // a last line without newline is still read
  EXPECT_TRUE(std::isnan(reader.value(1)));
  EXPECT_FALSE(reader.read_row());
}

TEST(Csv, EveryMalformedCaseNamesTheLine) {
  EXPECT_NE(reader_error("t,alpha\n0,1\n0.1,abc\n").find("in.csv:3"), std::string::npos);
  EXPECT_NE(reader_error("t,alpha\n0,1\n0.1,abc\n").find("'alpha'"), std::string::npos);
  EXPECT_NE(reader_error("t,alpha\n0,1\n0.1\n").find("in.csv:3: too few fields"), std::string::npos);
  EXPECT_NE(reader_error("t,alpha\n0,1,2\n").find("in.csv:2: too many fields"), std::string::npos);
  EXPECT_NE(reader_error("t,alpha\n0,1\n0.1,1.0e\n").find("in.csv:3"), std::string::npos);
  EXPECT_NE(reader_error("t,alpha\n0,1\n0.1,1\xff\n").find("in.csv:3"), std::string::npos);
  EXPECT_NE(reader_error(std::string("t,alpha\n0,1\n0.1,\0\0\n", 19)).find("binary"), std::string::npos);
  EXPECT_NE(reader_error("").find("empty input"), std::string::npos);
  EXPECT_NE(reader_error("# only a comment\n").find("empty input"), std::string::npos);
  EXPECT_NE(reader_error("time,signal\n0,1\n").find("no column named 't'"), std::string::npos);
  EXPECT_NE(reader_error("0,1\n0.1,2\n").find("header"), std::string::npos);
  EXPECT_NE(reader_error("t,,alpha\n").find("empty column name"), std::string::npos);
  EXPECT_NE(reader_error("t,alpha\n0,1\n0.1,2\n0.2").find("in.csv:4: too few fields"), std::string::npos);
}

TEST(Csv, LongLinesAcrossBufferBoundaries) {
  // A row longer than the reader's 64 KiB buffer is still one row.
  std::string header = "t,alpha,pad\n";
  std::string row = "0,1," + std::string(200000, '7') + "\n";
  std::istringstream in(header + row + row);
  CsvReader reader(in, "memory");
  reader.select({0, 1});
  int rows = 0;
  while (reader.read_row()) ++rows;
  EXPECT_EQ(rows, 2);
}

TEST(Csv, WriterFormatsShortestRoundTripAndEmptyForNaN) {
  const std::string text = write_to_string([](CsvWriter& w) {
    w.add(0.1).add(std::numeric_limits<double>::quiet_NaN()).add(1e300).add(-2.0).add("ok").end_row();
  });
  EXPECT_EQ(text, "0.1,,1e+300,-2,ok\n");
}

// The writer's formatter (csv_writer.hpp) must write exactly std::to_chars' text: every class of double where the
// notation or the digits could differ (random bit patterns: subnormals, huge and tiny exponents; estimator-like
// values; integers up to and past 2^53, where std::to_chars writes the exact value; m 10^k and its neighbours
// at every decimal exponent, where fixed and scientific trade places; signed zeros and the special values).
TEST(Csv, NumbersAreStdToCharsTextByteForByte) {
  const std::uint64_t seed = test::test_seed(28);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  int compared = 0, differing = 0;
  auto check = [&](double value) {
    if (std::isnan(value)) return;  // written empty
    char text[64];
    const std::string expected(text, std::to_chars(text, text + sizeof text, value).ptr);
    const std::string written = format_number(value);
    ++compared;
    if (written != expected && ++differing <= 10)
      ADD_FAILURE() << "bits " << std::hex << std::bit_cast<std::uint64_t>(value) << std::dec
                    << ": std::to_chars '" << expected << "', the writer '" << written << "'";
  };
  std::normal_distribution<double> normal(100.0, 30.0);
  for (int i = 0; i < 100000; ++i) {
    check(std::bit_cast<double>(rng()));
    const double v = normal(rng);
    check(v);
    check(std::ldexp(v, static_cast<int>(rng() % 200) - 100));
    check(std::round(v * 10.0) / 10.0);
    const auto integer = static_cast<double>(static_cast<std::int64_t>(rng() >> (rng() % 64)));
    check(integer);
    check(-integer * std::pow(10.0, static_cast<double>(rng() % 44) - 22.0));
  }
  for (int k = -325; k <= 308; ++k) {
    for (const int m : {1, 2, 5, 9, 12, 99, 123, 999, 4567, 99999}) {
      const double v = m * std::pow(10.0, k);
      for (const double u : {v, std::nextafter(v, 0.0), std::nextafter(v, HUGE_VAL)}) {
        check(u);
        check(-u);
      }
    }
  }
  for (double v = 9007199254740992.0 / 1024; v < 1e24; v *= 1.0009765625) check(v);  // across 2^53
  for (const double v :
       {0.0, -0.0, std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
        std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::min(),
        std::numeric_limits<double>::max(), 0.1, 0.3, 1e21, 1e22, 1e23, 9007199254740993.0})
    check(v);
  std::printf("compared %d numbers with std::to_chars, %d differ\n", compared, differing);
  EXPECT_EQ(differing, 0);
}

// The writer reuses a column's text when its number repeats (csv_writer.hpp): the output must be exactly the
// cells formatted one by one, whatever repeats, changes, gaps, text cells, signed zeros and columns beyond the
// cached ones a stream holds.
TEST(Csv, RepeatedNumbersAreWrittenAsIfFormattedAgain) {
  const std::uint64_t seed = accelid::test::test_seed(99);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const std::vector<double> pool = {0.1,
                                    -0.0,
                                    0.0,
                                    1e300,
                                    -2.0,
                                    123456.0,
                                    5e-324,
                                    std::numeric_limits<double>::quiet_NaN(),
                                    std::numeric_limits<double>::infinity(),
                                    299.8};
  std::uniform_int_distribution<std::size_t> pick(0, pool.size() - 1);
  std::uniform_int_distribution<int> columns(1, 20), text_cell(0, 9);
  std::string expected;
  const std::string text = write_to_string([&](CsvWriter& w) {
    for (int row = 0; row < 500; ++row) {
      const int n = columns(rng);
      for (int c = 0; c < n; ++c) {
        if (c > 0) expected += ',';
        if (text_cell(rng) == 0) {
          w.add("ok");
          expected += "ok";
        } else {
          const double value = pool[pick(rng)];
          w.add(value);
          expected += format_number(value);
        }
      }
      w.end_row();
      expected += '\n';
    }
  });
  EXPECT_EQ(text, expected);
}

TEST(NumberParse, StrictWholeField) {
  EXPECT_EQ(parse_number(" 1.25 "), 1.25);
  EXPECT_EQ(parse_number("+3"), 3.0);
  EXPECT_EQ(parse_number("-1e-3"), -1e-3);
  EXPECT_FALSE(parse_number("1.2.3"));
  EXPECT_FALSE(parse_number(""));
  EXPECT_FALSE(parse_number("0x10"));
  EXPECT_FALSE(parse_number("++1"));
  EXPECT_FALSE(parse_number("1e999"));  // out of range: not silently infinite
  EXPECT_EQ(parse_number("-inf"), -std::numeric_limits<double>::infinity());
  EXPECT_THROW(parse_number_or_throw("abc", "--omega0"), std::invalid_argument);
}

std::string signal_error(const std::string& text, std::optional<double> dt = std::nullopt) {
  try {
    std::istringstream in(text);
    SignalReader reader(in, "s.csv", SignalColumns{}, dt);
    SignalSample sample;
    while (reader.next(sample)) {}
  } catch (const std::exception& e) { return e.what(); }
  return {};
}

TEST(SignalReader, TimeMustIncreaseAndSampleRegularly) {
  EXPECT_NE(signal_error("t,alpha\n0,1\n0.1,2\n0.1,3\n").find("s.csv:4: time 0.1 repeats"),
            std::string::npos);
  EXPECT_NE(signal_error("t,alpha\n0,1\n0.1,2\n0.05,3\n").find("s.csv:4: time 0.05 goes backwards"),
            std::string::npos);
  EXPECT_NE(signal_error("t,alpha\n0,1\n0.1,2\n0.25,3\n").find("s.csv:4: irregular sampling"),
            std::string::npos);
  EXPECT_NE(signal_error("t,alpha\n0,1\n,2\n").find("s.csv:3: time is missing"), std::string::npos);
  EXPECT_NE(signal_error("t,alpha\n0,1\n", -1.0).find("dt"), std::string::npos);
  EXPECT_EQ(signal_error("t,alpha\n0,1\n0.1,2\n0.20001,3\n"), "");  // 1e-4 dt jitter is accepted
  // Regression (libFuzzer, csv_reader): a time jump of 4e30 s overflowed the missing-sample count.
  EXPECT_NE(signal_error("t,alpha,alpha_p_true\r\n0,1,40\r\n01.,3e2,00\r\n.4e30,,210\r\n")
                .find("s.csv:4: time jumps"),
            std::string::npos);
}

TEST(SignalReader, MissingRowsAreCountedNotInvented) {
  std::istringstream in("t,alpha,alpha_p_true\n0,1,5\n0.1,2,5\n0.4,3,5\n0.5,inf,5\n");
  SignalColumns columns;
  columns.reference = {"alpha_p_true", "alpha_c_true", ""};
  SignalReader reader(in, "s.csv", columns, std::nullopt);
  SignalSample sample;
  std::vector<std::size_t> missing;
  std::vector<double> alpha;
  while (reader.next(sample)) {
    missing.push_back(sample.missing_before);
    alpha.push_back(sample.alpha);
    EXPECT_EQ(sample.reference[0], 5.0);
    EXPECT_TRUE(std::isnan(sample.reference[1]));
  }
  EXPECT_EQ(missing, (std::vector<std::size_t>{0, 0, 2, 0}));
  EXPECT_TRUE(reader.has_reference(0));
  EXPECT_FALSE(reader.has_reference(1));
  EXPECT_TRUE(std::isnan(alpha[3]));  // Inf is a gap too
  EXPECT_DOUBLE_EQ(*reader.dt(), 0.1);
}

}  // namespace
}  // namespace accelid

namespace accelid {
namespace {

// The values of the columns `names` (names or 1-based numbers) of `text`.
std::vector<std::vector<double>> read_columns(const std::string& text, const std::vector<std::string>& names,
                                              const CsvLayout& layout = {}) {
  std::istringstream in(text);
  CsvReader reader(in, "x", layout);
  std::vector<int> columns;
  for (const auto& name : names) columns.push_back(reader.require_column(name));
  reader.select(columns);
  std::vector<std::vector<double>> rows;
  while (reader.read_row()) {
    rows.emplace_back();
    for (std::size_t i = 0; i < names.size(); ++i) rows.back().push_back(reader.value(i));
  }
  return rows;
}

TEST(CsvLayouts, DelimitersAreDetectedOnTheFirstLine) {
  EXPECT_EQ(detect_delimiter("t,alpha"), ',');
  EXPECT_EQ(detect_delimiter("t;alpha"), ';');
  EXPECT_EQ(detect_delimiter("Time ( s )\tVoltage ( V )"), '\t');  // a tab wins over the spaces in names
  EXPECT_EQ(detect_delimiter("  t   alpha  \r"), ' ');
  EXPECT_EQ(detect_delimiter("alpha"), ',');  // one column
  EXPECT_EQ(detect_delimiter("t,\talpha"), ',');  // a tab that pads a comma
  const std::vector<std::vector<double>> expected = {{0.0, 1.5}, {0.1, -2.25}};
  EXPECT_EQ(read_columns("t;alpha\n0;1,5\n0,1;-2,25\n", {"t", "alpha"}), expected);  // decimal commas
  EXPECT_EQ(read_columns("  t  alpha\n 0   1.5 \n0.1\t-2.25\n", {"t", "alpha"}), expected);
  EXPECT_EQ(read_columns("\"Time ( s )\"\t\"alpha\"\r\n0\t1.5\r\n0.1\t-2.25\r\n", {"Time ( s )", "2"}),
            expected);
  EXPECT_EQ(read_columns("9 0 1.5\n9 0.1 -2.25\n", {"2", "3"}, {.no_header = true}), expected);
  // Forced: a space-separated header read with ',' is one column, and the message says what it holds.
  try {
    read_columns("t alpha\n0 1\n", {"t"}, {.delimiter = ','});
    ADD_FAILURE() << "no error";
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("--delimiter spaces"), std::string::npos) << e.what();
  }
  // Column numbers beyond the columns are an error naming the count.
  EXPECT_THROW(read_columns("t,alpha\n0,1\n", {"3"}), CsvError);
  std::istringstream in("t;alpha\n0;1,5\n");
  CsvReader reader(in, "x");
  EXPECT_EQ(reader.delimiter(), ';');
  reader.select({1});
  ASSERT_TRUE(reader.read_row());
  EXPECT_TRUE(reader.decimal_comma());
}

}  // namespace
}  // namespace accelid
