// Lab records as loggers write them (docs/real-data.md): the same simulated record written with spaces, tabs,
// semicolons and decimal commas, CRLF, a preamble that ends in a header of quoted, spaced names, three or
// more columns; each read by `accelid estimate` as it is gives the same rows as the plain CSV. And the
// adaptive start-up from the data: first guesses of w0 0.5x and 2x the truth, or none, end at the same w0.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "cli_test_util.hpp"

namespace accelid {
namespace {

using test::run_accelid;
namespace fs = std::filesystem;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

struct Table {
  std::vector<std::string> t, alpha;  // as the simulator wrote them
};

Table columns_of(const fs::path& csv) {
  std::istringstream in(test::read_file(csv));
  std::string line;
  std::getline(in, line);
  Table table;
  while (std::getline(in, line)) {
    const auto first = line.find(','), second = line.find(',', first + 1);
    table.t.push_back(line.substr(0, first));
    table.alpha.push_back(line.substr(first + 1, second - first - 1));
  }
  return table;
}

std::string with_decimal_comma(std::string number) {
  for (char& c : number)
    if (c == '.') c = ',';
  return number;
}

// The output's rows without the header, and without the t column (a grid's t = k dt is not the file's text).
std::string rows_of(const std::string& csv) {
  std::istringstream in(csv.substr(csv.find('\n') + 1));
  std::string rows, line;
  while (std::getline(in, line)) rows += line.substr(line.find(',')) + "\n";
  return rows;
}

const fs::path& record() {
  static const fs::path path = test::simulated("lab-plain.csv", "--seed 5");
  return path;
}

TEST(CliLabRecords, EveryLayoutReadsAsThePlainCsv) {
  const fs::path d = test::temp_dir() / "lab";
  fs::create_directories(d);
  const Table table = columns_of(record());
  const std::string kalman = "estimate --method kalman" + test::kParams + "--summary ";
  const auto reference = run_accelid(kalman + record().string());
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  EXPECT_TRUE(contains(reference.err, "input: fields separated by comma")) << reference.err;

  struct Layout {
    std::string name, flags, delimiter;
    std::function<std::string(std::size_t)> line;  // row k (k = table size: the header, or "")
    std::string head;
  };
  const std::size_t n = table.t.size();
  const std::vector<Layout> layouts = {
      {"spaces.txt", "--no-header", "spaces",
       [&](std::size_t k) { return "  " + table.t[k] + "   " + table.alpha[k] + "\n"; }, ""},
      {"tabs.txt", "--no-header", "tab",
       [&](std::size_t k) { return table.t[k] + "\t" + table.alpha[k] + "\n"; }, ""},
      {"semicolons.csv", "", "semicolon, decimal commas",
       [&](std::size_t k) {
         return with_decimal_comma(table.t[k]) + ";" + with_decimal_comma(table.alpha[k]) + "\n";
       },
       "t;alpha\n"},
      {"crlf.csv", "", "comma", [&](std::size_t k) { return table.t[k] + "," + table.alpha[k] + "\r\n"; },
       "t,alpha\r\n"},
      // A data logger's export: two preamble lines, then a header of quoted names with spaces, tabs, CRLF.
      {"logger.txt", "--skip-lines 2 --time-col 'Time ( s )' --signal-col 'Angle ( arcsec )'", "tab",
       [&](std::size_t k) { return table.t[k] + "\t" + table.alpha[k] + "\r\n"; },
       "Logger export\r\nchannel 1, 10 Hz\r\n\"Time ( s )\"\t\"Angle ( arcsec )\"\r\n"},
      {"logger-by-number.txt", "--skip-lines 2 --time-col 1 --signal-col 2", "tab",
       [&](std::size_t k) { return table.t[k] + "\t" + table.alpha[k] + "\r\n"; },
       "Logger export\r\nchannel 1, 10 Hz\r\n\"Time ( s )\"\t\"Angle ( arcsec )\"\r\n"},
      // Three columns: a residual column first; the columns chosen by number, headerless.
      {"three.txt", "--no-header --time-col 2 --signal-col 3", "spaces",
       [&](std::size_t k) { return "0.5 " + table.t[k] + " " + table.alpha[k] + "\n"; }, ""},
      // One column on the --dt grid, chosen from four.
      {"four.csv", "--no-header --signal-col 4 --dt 0.1", "semicolon",
       [&](std::size_t k) { return "1;2;3;" + table.alpha[k] + "\n"; }, ""},
      {"forced.txt", "--delimiter spaces", "spaces",
       [&](std::size_t k) { return table.t[k] + " " + table.alpha[k] + "\n"; }, "t alpha\n"},
  };
  for (const Layout& layout : layouts) {
    std::string text = layout.head;
    for (std::size_t k = 0; k < n; ++k) text += layout.line(k);
    test::write_file(d / layout.name, text);
    const auto r = run_accelid(kalman + layout.flags + " " + (d / layout.name).string());
    ASSERT_EQ(r.exit_code, 0) << layout.name << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "input: fields separated by " + layout.delimiter))
        << layout.name << ": " << r.err;
    EXPECT_EQ(rows_of(r.out), rows_of(reference.out)) << layout.name;
  }
}

TEST(CliLabRecords, ColumnsThatCannotBeToldAreRefusedNamingTheFlags) {
  const fs::path d = test::temp_dir() / "lab-refused";
  fs::create_directories(d);
  test::write_file(d / "three.txt", "0 1 2\n0.1 1 2\n0.2 1 2\n");
  const std::string kalman = "estimate --method kalman" + test::kParams;
  auto r = run_accelid(kalman + "--no-header " + (d / "three.txt").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "--time-col N --signal-col M")) << r.err;
  r = run_accelid(kalman + "--no-header --time-col 1 --signal-col 4 " + (d / "three.txt").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "no column number 4: the input has 3 column(s)")) << r.err;
  r = run_accelid(kalman + "--no-header --time-col 1 " + (d / "three.txt").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "--signal-col")) << r.err;
  // With a header, a missing name lists the columns and names the flags.
  test::write_file(d / "named.csv", "time,angle,extra\n0,1,2\n0.1,1,2\n");
  r = run_accelid(kalman + (d / "named.csv").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "no column named 't' (columns: time, angle, extra)")) << r.err;
  EXPECT_TRUE(contains(r.err, "--time-col and --signal-col")) << r.err;
  // A forced delimiter the header does not use: the hint names the one it holds.
  test::write_file(d / "tabs.csv", "t\talpha\n0\t1\n");
  r = run_accelid(kalman + "--delimiter comma " + (d / "tabs.csv").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "--delimiter tab")) << r.err;
  // Commas as both delimiter and decimal mark: too many fields, with the way out.
  test::write_file(d / "commas.csv", "t,alpha\n0,0,1,5\n");
  r = run_accelid(kalman + (d / "commas.csv").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "decimal comma")) << r.err;
}

// Final w0 of an adaptive run through the CLI with defaults (the summary's "w0 = X +- S"; S in *std).
double final_omega0(const std::string& flags, const fs::path& input, std::string* err = nullptr,
                    double* std = nullptr) {
  const auto r = run_accelid("estimate --method adaptive --summary " + flags + " " + input.string() + " -o " +
                             (test::temp_dir() / "lab-adaptive.csv").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (err != nullptr) *err = r.err;
  const auto at = r.err.find(", w0 = ");
  if (at == std::string::npos) {
    ADD_FAILURE() << "no final w0: " << r.err;
    return std::nan("");
  }
  if (std != nullptr) {
    const auto pm = r.err.find(" +- ", at);
    *std = pm == std::string::npos ? std::nan("") : std::stod(r.err.substr(pm + 4));
  }
  return std::stod(r.err.substr(at + 7));
}

// From the truth, 0.5x and 2x (the same --xi), or no guess: the same final w0 within 0.1 % (the target); with
// --xi, also within a tenth of its own std (the guess then adds at most 0.5 % to its rms error,
// sqrt(1 + 0.1^2)): once the data show the swing, the start is theirs, whatever --omega0 says.
TEST(CliLabRecords, AdaptiveStartUpFindsTheSwingFromFarGuessesOrNone) {
  // The default element (w0 0.1 rad/s) and the hard scenario's (w0 0.1 with a 3 % drift, xi 0.0075).
  for (const auto& [name, flags, truth] :
       {std::tuple<std::string, std::string, double>{"lab-default.csv", "--seed 5", 0.1},
        std::tuple<std::string, std::string, double>{"lab-hard.csv", "--scenario hard --seed 7", 0.1}}) {
    const fs::path input = test::simulated(name, flags);
    std::string err;
    double truth_std = 0.0;
    const double from_truth =
        final_omega0("--omega0 " + std::to_string(truth) + " --xi 0.005", input, &err, &truth_std);
    EXPECT_TRUE(contains(err, "start-up: first guess from the data")) << err;
    EXPECT_TRUE(contains(err, "agrees")) << err;
    ASSERT_GT(truth_std, 0.0) << err;
    for (const double factor : {0.5, 2.0}) {
      const double w0 =
          final_omega0("--omega0 " + std::to_string(factor * truth) + " --xi 0.005", input, &err);
      std::printf("%s: guess %.2fx: final w0 %.8f, from the truth %.8f +- %.2g\n", name.c_str(), factor, w0,
                  from_truth, truth_std);
      EXPECT_LT(std::abs(w0 / from_truth - 1.0), 1e-3) << err;
      EXPECT_LE(std::abs(w0 - from_truth), 0.1 * truth_std) << err;
      EXPECT_TRUE(contains(err, "times the first guess --omega0")) << err;
    }
    const double w0 = final_omega0("", input, &err);
    std::printf("%s: no guess: final w0 %.8f\n", name.c_str(), w0);
    // Without --xi the first guess of xi is the data's as well, a different start of the fit: the target only.
    EXPECT_LT(std::abs(w0 / from_truth - 1.0), 1e-3) << err;
    EXPECT_TRUE(contains(err, "start-up: first guess from the data")) << err;
  }
}

// --method window-fit without --omega0/--xi: the start-up's spectral guess decides, as for adaptive, and a
// given --omega0 without --xi far from the data's is replaced with the same warning.
TEST(CliLabRecords, WindowFitWithoutFirstGuessesTakesTheData) {
  const fs::path input = test::simulated("lab-default.csv", "--seed 5");
  const auto final_w0 = [&](const std::string& flags, std::string* err) {
    const auto r = run_accelid("estimate --method window-fit --summary " + flags + " " + input.string() +
                               " -o " + (test::temp_dir() / "lab-window-fit.csv").string());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    *err = r.err;
    const auto at = r.err.find(", w0 = ");
    return at == std::string::npos ? std::nan("") : std::stod(r.err.substr(at + 7));
  };
  std::string err;
  const double from_truth = final_w0("--omega0 0.1 --xi 0.005", &err);
  EXPECT_FALSE(contains(err, "start-up: first guess")) << err;  // both given: their guess, as before
  const double from_data = final_w0("", &err);
  std::printf("window-fit: final w0 %.8f from the data, %.8f from the truth\n", from_data, from_truth);
  EXPECT_LT(std::abs(from_data / from_truth - 1.0), 1e-3) << err;
  EXPECT_TRUE(contains(err, "start-up: first guess from the data")) << err;
  const double from_far = final_w0("--omega0 0.2", &err);
  EXPECT_LT(std::abs(from_far / from_truth - 1.0), 1e-3) << err;
  EXPECT_TRUE(contains(err, "times the first guess --omega0")) << err;
  // No oscillation in the data and no --omega0: refused, naming the flags.
  std::string flat = "t,alpha\n";
  for (int i = 0; i < 400; ++i) flat += std::to_string(i) + ",1.5\n";
  const fs::path flat_path = test::temp_dir() / "lab-flat.csv";
  test::write_file(flat_path, flat);
  const auto r = run_accelid("estimate --method window-fit " + flat_path.string() + " -o " +
                             (test::temp_dir() / "lab-flat-out.csv").string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--method window-fit without --omega0")) << r.err;
}

// The summary's final alpha_P.
double final_alpha_p(const std::string& err) {
  const auto at = err.find("final alpha_P = ");
  return at == std::string::npos ? std::nan("") : std::stod(err.substr(at + 16));
}

TEST(CliLabRecords, ASignalInVoltsIsConvertedAndReportedInVolts) {
  const fs::path d = test::temp_dir() / "lab-volts";
  fs::create_directories(d);
  // The record as a displacement sensor's volts: 2e-4 rad per V.
  const double arcsec = std::numbers::pi / 648000.0, rad_per_volt = 2e-4;
  const Table table = columns_of(record());
  std::string text = "t,volts\n";
  for (std::size_t k = 0; k < table.t.size(); ++k) {
    std::ostringstream v;
    v.precision(17);
    v << std::stod(table.alpha[k]) * arcsec / rad_per_volt;
    text += table.t[k] + "," + v.str() + "\n";
  }
  test::write_file(d / "volts.csv", text);
  const std::string out = " -o " + (d / "o.csv").string() + " --summary ";
  const auto angle = run_accelid("estimate --method adaptive" + out + record().string());
  ASSERT_EQ(angle.exit_code, 0) << angle.err;
  const auto volts =
      run_accelid("estimate --method adaptive --units V --signal-scale 2e-4 --signal-col volts" + out +
                  (d / "volts.csv").string());
  ASSERT_EQ(volts.exit_code, 0) << volts.err;
  EXPECT_TRUE(contains(volts.err, " V (status ")) << volts.err;
  // The same estimate, in volts: equal to the arcsec run's but for the rounding of the volts text (1e-12).
  EXPECT_NEAR(final_alpha_p(volts.err) * rad_per_volt / arcsec, final_alpha_p(angle.err),
              1e-9 * std::abs(final_alpha_p(angle.err)))
      << volts.err;
  // Of unknown scale: small angles; w0 the same within its std (8e-6 rad/s: the summary's).
  const auto linear = run_accelid("estimate --method adaptive --units linear --signal-col volts" + out +
                                  (d / "volts.csv").string());
  ASSERT_EQ(linear.exit_code, 0) << linear.err;
  EXPECT_TRUE(contains(linear.err, "units: linear")) << linear.err;
  const auto w0 = [](const std::string& err) { return std::stod(err.substr(err.find(", w0 = ") + 7)); };
  EXPECT_NEAR(w0(linear.err), w0(angle.err), 1e-5) << linear.err;
  // A unit that is not an angle needs its scale; an angle's scale is known.
  auto r = run_accelid("estimate --method adaptive --units V" + out + (d / "volts.csv").string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--signal-scale RAD_PER_UNIT")) << r.err;
  r = run_accelid("estimate --method adaptive --units deg --signal-scale 2" + out + record().string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

TEST(CliLabRecords, ARunWithoutEstimatesSaysWhy) {
  const fs::path d = test::temp_dir() / "lab-why";
  fs::create_directories(d);
  // 100 rows of the default element: fewer than its start-up window.
  std::string text = "t,alpha\n";
  for (int k = 0; k < 100; ++k)
    text += std::to_string(0.1 * k) + "," + std::to_string(1800.0 * std::sin(0.01 * k)) + "\n";
  test::write_file(d / "short.csv", text);
  auto r = run_accelid("estimate --method adaptive --summary" + test::kParams + (d / "short.csv").string() +
                       " -o " + (d / "o.csv").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "warning: no row has an estimate: ")) << r.err;
  EXPECT_TRUE(contains(r.err, "--startup-s")) << r.err;
  // Without --omega0, a record with no oscillation is refused with the reason.
  std::string flat = "t,alpha\n";
  std::mt19937_64 rng(17);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < 3000; ++k) flat += std::to_string(0.1 * k) + "," + std::to_string(noise(rng)) + "\n";
  test::write_file(d / "flat.csv", flat);
  r = run_accelid("estimate --method adaptive " + (d / "flat.csv").string() + " -o " +
                  (d / "o.csv").string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "no oscillation found")) << r.err;
  EXPECT_TRUE(contains(r.err, "--omega0")) << r.err;
  // With --omega0, the same record runs and its warning says why nothing was estimated.
  r = run_accelid("estimate --method adaptive --summary" + test::kParams + (d / "flat.csv").string() +
                  " -o " + (d / "o.csv").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "no row has an estimate: no oscillation found")) << r.err;
}

}  // namespace
}  // namespace accelid
