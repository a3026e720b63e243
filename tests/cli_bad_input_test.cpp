// tests/cli_bad_input_test.cpp: every bad-input class, end to end through the `accelid` CLI.
//
// Each test checks the exit code (docs/errors.md: 1 bad data, 2 bad parameter, 3 I/O) and that stderr
// names the place: "<file>:<line>: ..." (with the column where one applies) or the parameter. The classes
// already covered end to end elsewhere are listed in docs/errors.md; the tests here are the rest, plus the
// "nothing lost" side: gaps (NaN/Inf, missing rows) keep exactly one output row per input row for every method.
#include <gtest/gtest.h>

#include <random>
#include <sstream>
#include <vector>

#include "cli_test_util.hpp"
#include "test_util.hpp"

namespace accelid::test {
namespace {

const std::string kKalman = "estimate --method kalman --omega0 0.1 --xi 0.005 ";

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// Writes `text` to a file in the test directory and returns its path.
std::string input_file(const std::string& name, const std::string& text) {
  const auto path = temp_dir() / name;
  write_file(path, text);
  return path.string();
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) text += line + "\n";
  return text;
}

/// A column of a CSV by name (empty cells kept as "").
std::vector<std::string> column(const std::string& csv, const std::string& name) {
  const std::vector<std::string> lines = split_lines(csv);
  std::vector<std::string> out;
  if (lines.empty()) return out;
  const auto fields = [](const std::string& line) {
    std::vector<std::string> f;
    std::size_t start = 0;
    while (true) {
      const auto comma = line.find(',', start);
      f.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) return f;
      start = comma + 1;
    }
  };
  const auto header = fields(lines[0]);
  const auto index = static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = fields(lines[i]);
    out.push_back(index < f.size() ? f[index] : "<missing>");
  }
  return out;
}

/// Replaces field 2 (alpha) of data row `row` (0-based, header excluded).
void set_alpha(std::vector<std::string>& lines, std::size_t row, const std::string& value) {
  std::string& line = lines.at(row + 1);
  const auto first = line.find(','), second = line.find(',', first + 1);
  line = line.substr(0, first + 1) + value + line.substr(second);
}

// A dt = 0.5 s record (3001 rows), and ADALINE weights trained for it (K = 30): made once per test binary.
struct Fixtures {
  std::string record, weights;
};
const Fixtures& fixtures() {
  static const Fixtures f = [] {
    Fixtures out;
    out.record = (temp_dir() / "record05.csv").string();
    out.weights = (temp_dir() / "weights05.json").string();
    const CommandResult sim = run_accelid("simulate --set dt=0.5 --duration 1500 --seed 3 -o " + out.record);
    EXPECT_EQ(sim.exit_code, 0) << sim.err;
    const CommandResult train = run_accelid("train --calibration " + out.record +
                                            " --omega0 0.1 --xi 0.005 --window 30 -o " + out.weights);
    EXPECT_EQ(train.exit_code, 0) << train.err;
    return out;
  }();
  return f;
}

/// Every estimate method, as `accelid estimate` arguments for the dt = 0.5 s record.
std::vector<std::string> every_method() {
  return {"--method kalman --omega0 0.1 --xi 0.005",
          "--method lsq --omega0 0.1 --xi 0.005 --window 30",
          "--method lsq --omega0 0.1 --xi 0.005 --window 30 --form recursive",
          "--method adaline --weights " + fixtures().weights,
          "--method adaptive --omega0 0.1 --xi 0.005",
          "--method adaptive --smooth --omega0 0.1 --xi 0.005"};
}

// ---- malformed rows ------------------------------------------------------------------------------------

TEST(CliBadInput, MalformedNumberNamesLineAndColumn) {
  const std::string file = input_file("malformed.csv", "t,alpha\n0,1\n0.1,2\n0.2,1.5x\n0.3,4\n");
  const CommandResult r = run_accelid(kKalman + file);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, file + ":4: column 'alpha' (field 2): '1.5x' is not a number")) << r.err;
  // In the time column too, and a number out of double range is not a number either.
  const std::string time = input_file("malformed_t.csv", "t,alpha\n0,1\n0.1,2\n1e999,3\n");
  const CommandResult rt = run_accelid(kKalman + time);
  EXPECT_EQ(rt.exit_code, 1);
  EXPECT_TRUE(contains(rt.err, time + ":4: column 't' (field 1): '1e999' is not a number")) << rt.err;
}

TEST(CliBadInput, ShortRowNamesTheLine) {
  const std::string file = input_file("short.csv", "t,alpha\n0,1\n0.1,2\n0.2\n0.3,4\n");
  const CommandResult r = run_accelid(kKalman + file);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, file + ":4: too few fields: 1 of 2")) << r.err;
}

TEST(CliBadInput, LongRowNamesTheLine) {
  const std::string file = input_file("long.csv", "t,alpha\n0,1\n0.1,2,7\n0.2,3\n");
  const CommandResult r = run_accelid(kKalman + file);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, file + ":3: too many fields: expected 2")) << r.err;
}

TEST(CliBadInput, MissingColumnListsTheColumnsThatExist) {
  const std::string file = input_file("columns.csv", "time,angle\n0,1\n0.1,2\n");
  CommandResult r = run_accelid(kKalman + file);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, file + ":1: no column named 't' (columns: time, angle)")) << r.err;
  r = run_accelid(kKalman + "--time-col time " + file);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, file + ":1: no column named 'alpha' (columns: time, angle)")) << r.err;
  r = run_accelid(kKalman + "--time-col time --signal-col angle " + file);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// ---- time ----------------------------------------------------------------------------------------------

TEST(CliBadInput, TimeGoingBackwardsNamesTheLine) {
  const std::string file = input_file("backwards.csv", "t,alpha\n0,1\n0.1,2\n0.2,3\n0.1,4\n");
  const CommandResult r = run_accelid(kKalman + file);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, file + ":5: time 0.1 goes backwards (previous row: 0.2)")) << r.err;
}

TEST(CliBadInput, TimeRepeatingNamesTheLine) {
  const std::string file = input_file("repeat.csv", "t,alpha\n0,1\n0.1,2\n0.2,3\n0.2,4\n");
  const CommandResult r = run_accelid(kKalman + file);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, file + ":5: time 0.2 repeats")) << r.err;
  // A missing or non-finite time is an error too (a gap is for the signal, not for the clock).
  const std::string nan_time = input_file("nan_time.csv", "t,alpha\n0,1\nnan,2\n");
  const CommandResult rn = run_accelid(kKalman + nan_time);
  EXPECT_EQ(rn.exit_code, 1);
  EXPECT_TRUE(contains(rn.err, nan_time + ":3: time is missing or not finite")) << rn.err;
}

TEST(CliBadInput, IrregularSamplingNamesTheLineAndTheRule) {
  // dt from the first step (0.1 s); 0.15 s is not a whole multiple of it (tolerance 1e-3 of the step).
  const std::string file = input_file("irregular.csv", "t,alpha\n0,1\n0.1,2\n0.25,3\n0.3,4\n");
  CommandResult r = run_accelid(kKalman + file);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, file + ":4: irregular sampling: time step 0.15 s") &&
              contains(r.err, "is not a whole multiple of dt = 0.1 s"))
      << r.err;
  // With --dt the first step is checked too.
  r = run_accelid(kKalman + "--dt 0.2 " + file);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, file + ":3: irregular sampling")) << r.err;
}

TEST(CliBadInput, WholeMultipleStepsArePredictedThroughOneRowPerInputRow) {
  // Rows 2500..2502 removed: one step of 4 dt (3 missing samples, predicted through, no row invented), and
  // rows 100..101 removed (inside the warm-up of the slower estimators).
  std::vector<std::string> lines = split_lines(read_file(fixtures().record));
  lines.erase(lines.begin() + 1 + 2500, lines.begin() + 1 + 2503);
  lines.erase(lines.begin() + 1 + 100, lines.begin() + 1 + 102);
  const std::string file = input_file("holes.csv", join_lines(lines));
  const auto input_t = column(read_file(file), "t");
  ASSERT_EQ(input_t.size(), 3001u - 5u);
  for (const auto& method : every_method()) {
    SCOPED_TRACE(method);
    const CommandResult r = run_accelid("estimate " + method + " " + file);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(column(r.out, "t"), input_t);  // exactly one output row per input row, in order
    const auto status = column(r.out, "status");
    const auto after_hole =
        static_cast<std::size_t>(std::find(input_t.begin(), input_t.end(), "1251.5") - input_t.begin());
    ASSERT_LT(after_hole, status.size());
    EXPECT_NE(status[after_hole], "numerical_failure");
    EXPECT_EQ(std::count(status.begin(), status.end(), "numerical_failure"), 0);
  }
}

// ---- gaps in the signal --------------------------------------------------------------------------------

TEST(CliBadInput, NanAndInfValuesAreGapsAndTheirRowsAreKept) {
  std::vector<std::string> lines = split_lines(read_file(fixtures().record));
  const std::vector<std::pair<std::size_t, std::string>> gaps{{2000, "nan"},  {2001, "NaN"}, {2002, "inf"},
                                                              {2003, "-inf"}, {2004, ""},    {2600, "+inf"},
                                                              {2700, " nan "}};
  for (const auto& [row, value] : gaps) set_alpha(lines, row, value);
  const std::string file = input_file("nan_inf.csv", join_lines(lines));
  const auto input_t = column(read_file(file), "t");
  for (const auto& method : every_method()) {
    SCOPED_TRACE(method);
    const CommandResult r = run_accelid("estimate " + method + " " + file);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(column(r.out, "t"), input_t);
    const auto status = column(r.out, "status");
    ASSERT_EQ(status.size(), input_t.size());
    for (const auto& [row, value] : gaps)
      EXPECT_EQ(status[row], "gap") << "row " << row << " '" << value << "'";
    // The estimate continues through the gap: alpha_p is written on the gap rows (predicted through).
    const auto alpha_p = column(r.out, "alpha_p");
    if (!contains(method, "--method lsq")) {
      for (const auto& [row, value] : gaps) EXPECT_NE(alpha_p[row], "") << "row " << row;
    }
  }
}

// ---- files that are not CSV text -----------------------------------------------------------------------

TEST(CliBadInput, BinaryFileIsRefusedNamingTheLine) {
  const std::uint64_t seed = test_seed(8);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::string bytes(4096, '\0');
  for (auto& b : bytes) b = static_cast<char>(rng() & 0xff);
  const std::string random = input_file("random.bin", bytes);
  CommandResult r = run_accelid(kKalman + random);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, random + ":") && contains(r.err, "binary data")) << r.err;
  EXPECT_LT(r.err.size(), 400u) << "the binary bytes must not be echoed";
  // A valid header followed by binary data (e.g. a disk block of zeros): the first such line is named.
  const std::string zeros = input_file("zeros.csv", "t,alpha\n0,1\n0.1,2\n" + std::string(100, '\0') + "\n");
  r = run_accelid(kKalman + zeros);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, zeros + ":4: binary data (a NUL byte)")) << r.err;
}

TEST(CliBadInput, TruncatedFileIsAnErrorOrAWarningNamingTheLine) {
  // Cut inside the last row so that a field is missing: an error naming the line.
  const std::string cut_field = input_file("cut_field.csv", "t,alpha\n0,1\n0.1,2\n0.2");
  CommandResult r = run_accelid(kKalman + cut_field);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, cut_field + ":4: too few fields: 1 of 2 (a short or truncated row)")) << r.err;
  // Cut inside the last number: indistinguishable from a complete row, so the row is kept (one output row per
  // input row) and a warning names the line that has no line end.
  const std::string cut_number = input_file("cut_number.csv", "t,alpha\n0,1\n0.1,2\n0.2,12");
  r = run_accelid(kKalman + cut_number);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_lines(r.out), 4u);
  EXPECT_TRUE(contains(r.err, "warning: " + cut_number + ":4: the last line has no line end")) << r.err;
  // A complete file has no warning.
  r = run_accelid(kKalman + input_file("complete.csv", "t,alpha\n0,1\n0.1,2\n0.2,12\n"));
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.err, "");
}

TEST(CliBadInput, EmptyAndHeaderOnlyFilesGiveACleanMessage) {
  const std::string empty = input_file("empty.csv", "");
  CommandResult r = run_accelid(kKalman + empty);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, empty + ":1: empty input: expected a header line such as 't,alpha'")) << r.err;
  const std::string header_only = input_file("header_only.csv", "t,alpha\n");
  for (const std::string flags :
       {"--method kalman", "--method kalman --dt 0.1", "--method adaptive --smooth --dt 0.1"}) {
    SCOPED_TRACE(flags);
    r = run_accelid("estimate --omega0 0.1 --xi 0.005 " + flags + " " + header_only);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(contains(r.err, header_only + ":1: no data rows after the header")) << r.err;
  }
  // Through stdin as well.
  r = run_accelid(kKalman + "--dt 0.1 -", "");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "<stdin>:1: empty input")) << r.err;
}

TEST(CliBadInput, UnreadableInputIsAnIoError) {
  CommandResult r = run_accelid(kKalman + "/nonexistent/input.csv");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_TRUE(contains(r.err, "cannot read '/nonexistent/input.csv'")) << r.err;
  r = run_accelid(kKalman + temp_dir().string());  // a directory
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_TRUE(contains(r.err, "cannot read '" + temp_dir().string() + "'")) << r.err;
}

// ---- parameters ----------------------------------------------------------------------------------------

const std::string kTwoRows = "t,alpha\n0,1\n0.1,2\n";

TEST(CliBadInput, NonPositiveOmega0NamesTheParameter) {
  for (const std::string value : {"0", "-0.1", "nan"}) {
    SCOPED_TRACE(value);
    CommandResult r = run_accelid("estimate --method kalman --xi 0.005 --omega0 " + value + " -", kTwoRows);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_TRUE(contains(r.err, "omega0 = ") && contains(r.err, "must be > 0 rad/s")) << r.err;
    r = run_accelid("simulate --duration 1 --omega0 " + value);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_TRUE(contains(r.err, "omega0")) << r.err;
  }
}

TEST(CliBadInput, NegativeXiNamesTheParameter) {
  CommandResult r = run_accelid("estimate --method lsq --omega0 0.1 --xi -0.001 -", kTwoRows);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "xi = -0.001 is out of range: must be >= 0 1/s")) << r.err;
  r = run_accelid("train --calibration " + fixtures().record + " --omega0 0.1 --xi -1 -o " +
                  (temp_dir() / "never.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "xi = -1 is out of range")) << r.err;
}

TEST(CliBadInput, WindowShorterThanThreeNamesTheParameter) {
  CommandResult r = run_accelid("estimate --method lsq --omega0 0.1 --xi 0.005 --window 2 -", kTwoRows);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "window = 2 is out of range: must be >= 3")) << r.err;
  r = run_accelid("estimate --method lsq --omega0 0.1 --xi 0.005 --window-s 0.15 -", kTwoRows);  // 1 sample
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "window")) << r.err;
  r = run_accelid("train --calibration " + fixtures().record + " --omega0 0.1 --xi 0.005 --window 2 -o " +
                  (temp_dir() / "never.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "window = 2 is out of range")) << r.err;
  r = run_accelid("coefficients --omega0 0.1 --xi 0.005 --window 2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "window")) << r.err;
}

TEST(CliBadInput, GammaOutsideTheStableRangeNamesTheParameter) {
  // Normalised LMS (adaline_training.hpp): stable for 0 < 2 gamma < 2.
  const std::string never = (temp_dir() / "never.json").string();
  for (const std::string gamma : {"0", "1", "1.5", "-0.1"}) {
    SCOPED_TRACE(gamma);
    CommandResult r = run_accelid("train --calibration " + fixtures().record +
                                  " --omega0 0.1 --xi 0.005 --window 30 "
                                  "--gamma " +
                                  gamma + " -o " + never);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_TRUE(contains(r.err, "gamma = ") && contains(r.err, "0 < 2 gamma < 2")) << r.err;
    r = run_accelid("estimate --method adaline --adapt --weights " + fixtures().weights + " --gamma " +
                    gamma + " " + fixtures().record);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_TRUE(contains(r.err, "gamma = ") && contains(r.err, "0 < 2 gamma < 2")) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(never));
}

TEST(CliBadInput, UnknownUnitsNameTheParameter) {
  CommandResult r = run_accelid(kKalman + "--units furlong -", kTwoRows);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "--units") && contains(r.err, "furlong")) << r.err;
  r = run_accelid("simulate --duration 1 --set units=furlong");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "units") && contains(r.err, "furlong")) << r.err;
  // The weights file fixes the units: another --units is refused.
  r = run_accelid("estimate --method adaline --units deg --weights " + fixtures().weights + " " +
                  fixtures().record);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "--units deg differs from the weights file's units (arcsec)")) << r.err;
}

// ---- weights files -------------------------------------------------------------------------------------

TEST(CliBadInput, MalformedWeightsFileNamesThePlace) {
  const std::string good = read_file(fixtures().weights);
  const std::string estimate = "estimate --method adaline --weights ";
  // Truncated JSON: the parser's line and column.
  const std::string truncated = input_file("truncated.json", good.substr(0, good.size() / 2));
  CommandResult r = run_accelid(estimate + truncated + " " + fixtures().record);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, truncated + ": not valid JSON") && contains(r.err, "line ") &&
              contains(r.err, "column "))
      << r.err;
  // Well-formed JSON with a wrong field: the field's path.
  std::string wrong = good;
  const auto at = wrong.find("\"window\"");
  ASSERT_NE(at, std::string::npos);
  wrong.replace(at, std::string("\"window\"").size(), "\"windowz\"");
  const std::string renamed = input_file("renamed.json", wrong);
  r = run_accelid(estimate + renamed + " " + fixtures().record);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, renamed + ": ") && contains(r.err, "window")) << r.err;
  // Not a weights file at all, and a binary one.
  const std::string other = input_file("other.json", "{\"format\": \"something-else\"}");
  r = run_accelid(estimate + other + " " + fixtures().record);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, other + ": ")) << r.err;
  const std::string binary = input_file("binary.json",
                                        std::string("\x7f"
                                                    "ELF\0\0\0",
                                                    7));
  r = run_accelid(estimate + binary + " " + fixtures().record);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, binary + ": not valid JSON")) << r.err;
  // A weights file that cannot be opened is an I/O error.
  r = run_accelid(estimate + "/nonexistent/w.json " + fixtures().record);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_TRUE(contains(r.err, "cannot read '/nonexistent/w.json'")) << r.err;
}

TEST(CliBadInput, WeightsMadeForAnotherWindowOrDtAreRefused) {
  const std::string estimate = "estimate --method adaline --weights " + fixtures().weights;
  // Another dt: the 10 Hz record against weights for dt = 0.5 s.
  const std::string record10 = (temp_dir() / "record10.csv").string();
  ASSERT_EQ(run_accelid("simulate --duration 20 -o " + record10).exit_code, 0);
  CommandResult r = run_accelid(estimate + " " + record10);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(
      r.err,
      fixtures().weights + ": field 'dt': the weights are for dt = 0.5 s, but the signal has dt = 0.1"))
      << r.err;
  // Another window: --window states the K the user expects.
  r = run_accelid(estimate + " --window 31 " + fixtures().record);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, fixtures().weights + ": field 'window': the weights are for K = 30 samples"))
      << r.err;
  r = run_accelid(estimate + " --window 30 " + fixtures().record);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// ---- scenario files ------------------------------------------------------------------------------------

TEST(CliBadInput, MalformedScenarioTomlNamesLineAndColumn) {
  const std::string file = input_file("malformed.toml", "duration = 10\nsigma = = 1\n");
  CommandResult r = run_accelid("simulate --scenario " + file);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, file + ":2:9: ")) << r.err;
  // A value of the wrong type names the line and the key.
  const std::string typed = input_file("typed.toml", "duration = 10\nsigma = [1, 2]\n");
  r = run_accelid("simulate --scenario " + typed);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, typed + ":2: key 'sigma': expected a number or a string")) << r.err;
  const std::string word = input_file("word.toml", "duration = 10\nsigma = \"loud\"\n");
  r = run_accelid("simulate --scenario " + word);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, word + ":2: key 'sigma'") && contains(r.err, "'loud' is not a number"))
      << r.err;
  // train reads scenario files the same way.
  r = run_accelid("train --scenario " + file + " -o " + (temp_dir() / "never.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, file + ":2:9: ")) << r.err;
}

TEST(CliBadInput, UnknownScenarioKeysAreNamed) {
  const std::string file = input_file("unknown_key.toml", "duration = 10\nsigmaa = 1\n");
  CommandResult r = run_accelid("simulate --scenario " + file);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, file + ":2: key 'sigmaa': unknown scenario key 'sigmaa'; known keys: "))
      << r.err;
  r = run_accelid("simulate --duration 1 --set sigmaa=1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "unknown scenario key 'sigmaa'")) << r.err;
  r = run_accelid("simulate --duration 1 --set sigma");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "--set 'sigma': expected KEY=VALUE")) << r.err;
}

}  // namespace
}  // namespace accelid::test
