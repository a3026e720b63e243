// tests/cli_plot_test.cpp: `accelid plot` end to end (a PNG and an SVG from a CSV and from an .npy estimate,
// the status strip's data for a record with gaps and outliers, errors naming the column or the flag) and
// `--version` on every sub-command.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "accelid/evaluate/estimate_plot.hpp"
#include "accelid/evaluate/figures.hpp"
#include "accelid/io/csv_reader.hpp"
#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

namespace fs = std::filesystem;

struct PlotFixture : ::testing::Test {
  static void SetUpTestSuite() {
    dir = temp_dir() / "plot";
    fs::create_directories(dir);
    // Two minutes with 1 % dropouts and 1 % outliers of 200" (the filter's gate rejects them).
    const auto sim = run_accelid(
        "simulate --duration 120 --seed 3 --set dropout_rate=0.01 --set outlier_rate=0.01 "
        "--set outlier_amp=200 -o " +
        (dir / "rec.csv").string());
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    const auto est = run_accelid("estimate --method kalman --gate 29.7" + kParams +
                                 (dir / "rec.csv").string() + " -o " + (dir / "est.csv").string());
    ASSERT_EQ(est.exit_code, 0) << est.err;
    const auto npy = run_accelid("estimate --method kalman --gate 29.7" + kParams +
                                 (dir / "rec.csv").string() + " -o " + (dir / "est.npy").string());
    ASSERT_EQ(npy.exit_code, 0) << npy.err;
  }
  static fs::path dir;
};
fs::path PlotFixture::dir;

bool gnuplot_present() { return program_available("gnuplot"); }

void expect_png(const fs::path& path) {
  const std::string bytes = read_file(path);
  ASSERT_GT(bytes.size(), 1000u) << path;
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << path;
  EXPECT_EQ(bytes.substr(12, 4), "IHDR");
}

void expect_svg(const fs::path& path) {
  const std::string text = read_file(path);
  ASSERT_GT(text.size(), 1000u) << path;
  EXPECT_EQ(text.rfind("<?xml", 0), 0u) << text.substr(0, 80);
  EXPECT_NE(text.find("<svg"), std::string::npos);
  const auto end = text.find_last_not_of(" \n\r\t");
  EXPECT_EQ(text.substr(end - 5, 6), "</svg>") << "the SVG is not complete";
}

TEST_F(PlotFixture, CsvEstimateGivesAPngAndAnSvg) {
  if (!gnuplot_present()) GTEST_SKIP() << "gnuplot is not installed";
  const auto png = run_accelid("plot --input " + (dir / "rec.csv").string() + " " +
                               (dir / "est.csv").string() + " -o " + (dir / "csv.png").string());
  ASSERT_EQ(png.exit_code, 0) << png.err;
  expect_png(dir / "csv.png");
  const auto svg = run_accelid("plot " + (dir / "est.csv").string() + " -o " + (dir / "csv.svg").string());
  ASSERT_EQ(svg.exit_code, 0) << svg.err;
  expect_svg(dir / "csv.svg");
}

TEST_F(PlotFixture, NpyEstimateGivesAPngAndAnSvg) {
  if (!gnuplot_present()) GTEST_SKIP() << "gnuplot is not installed";
  // The default name: the estimate's with .png.
  const auto png =
      run_accelid("plot --input " + (dir / "rec.csv").string() + " " + (dir / "est.npy").string());
  ASSERT_EQ(png.exit_code, 0) << png.err;
  expect_png(dir / "est.png");
  const auto svg = run_accelid("plot " + (dir / "est.npy").string() + " -o " + (dir / "npy.svg").string());
  ASSERT_EQ(svg.exit_code, 0) << svg.err;
  expect_svg(dir / "npy.svg");
}

/// Reads a plot_*.csv the script is given (numbers, one text column skipped).
std::vector<std::vector<double>> read_data(const fs::path& path, std::vector<std::string>& header) {
  std::istringstream in(read_file(path));
  CsvReader reader(in, path.string());
  header = reader.header();
  std::vector<int> numeric;
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] != "word") numeric.push_back(static_cast<int>(i));
  reader.select(numeric);
  std::vector<std::vector<double>> rows;
  while (reader.read_row()) {
    rows.emplace_back();
    for (std::size_t k = 0; k < numeric.size(); ++k) rows.back().push_back(reader.value(k));
  }
  return rows;
}

TEST_F(PlotFixture, GapsAndOutliersAreInTheStatusStripData) {
  if (!gnuplot_present()) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path keep = dir / "keep";
  const auto r = run_accelid("plot --keep-data " + keep.string() + " " + (dir / "est.csv").string() + " -o " +
                             (dir / "keep.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The estimate's own rows of each status ...
  std::istringstream in(read_file(dir / "est.csv"));
  const EstimateTable table = read_estimate_csv(in, "est.csv");
  const auto& t = *table.find("t");
  const auto& status = *table.find("status");
  std::size_t gaps = 0, outliers = 0;
  for (const double s : status) {
    gaps += s == 2.0;
    outliers += s == 3.0;
  }
  // 1200 samples at 1 %: ~12 of each (binomial; >= 3 fails with probability < 1e-3 for the fixed seed's draw).
  ASSERT_GE(gaps, 3u);
  ASSERT_GE(outliers, 3u);
  // ... each lies in an interval of its status in the strip's data (begin, end, code, ...).
  std::vector<std::string> header;
  const auto intervals = read_data(keep / "plot_status.csv", header);
  ASSERT_EQ(header[0], "begin");
  ASSERT_EQ(header[2], "code");
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (status[i] != 2.0 && status[i] != 3.0) continue;
    bool covered = false;
    for (const auto& s : intervals) covered = covered || (s[2] == status[i] && s[0] <= t[i] && t[i] <= s[1]);
    EXPECT_TRUE(covered) << "row at t = " << t[i] << " with status " << status[i] << " is not in the strip";
  }
  // The script draws the strip from that file and labels each lane with its row count.
  const std::string script = read_file(keep / "plot.gp");
  EXPECT_NE(script.find("'plot_status.csv'"), std::string::npos);
  EXPECT_NE(script.find("'gap " + std::to_string(gaps) + "'"), std::string::npos) << script;
  EXPECT_NE(script.find("'outlier " + std::to_string(outliers) + "'"), std::string::npos);
  EXPECT_NE(script.find("'model_mismatch 0'"), std::string::npos);
}

TEST_F(PlotFixture, AnEstimateWithoutAlphaPIsRefusedNamingTheColumn) {
  write_file(dir / "no_alpha_p.csv", "t,alpha_c,status\n0,1,ok\n0.1,2,ok\n");
  const auto r = run_accelid("plot " + (dir / "no_alpha_p.csv").string() + " -o " + (dir / "x.png").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("no_alpha_p.csv:1: no column named 'alpha_p'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.png"));
}

TEST_F(PlotFixture, RawFloat64NeedsItsColumns) {
  const auto est = run_accelid("estimate --method kalman" + kParams + (dir / "rec.csv").string() + " -o " +
                               (dir / "est.f64").string());
  ASSERT_EQ(est.exit_code, 0) << est.err;
  const auto r = run_accelid("plot " + (dir / "est.f64").string() + " -o " + (dir / "f64.png").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--columns"), std::string::npos) << r.err;
  // A wrong layout shows as status values that are no codes, not as a silently wrong figure.
  const auto wrong =
      run_accelid("plot --columns lsq " + (dir / "est.f64").string() + " -o " + (dir / "f64.png").string());
  EXPECT_EQ(wrong.exit_code, 1) << wrong.err;
  if (!gnuplot_present()) GTEST_SKIP() << "gnuplot is not installed";
  const auto ok = run_accelid("plot --columns kalman " + (dir / "est.f64").string() + " -o " +
                              (dir / "f64.png").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  expect_png(dir / "f64.png");
}

TEST_F(PlotFixture, MissingGnuplotAndBadNamesAreClearErrors) {
  const auto r = run_accelid("plot --gnuplot /nonexistent/gnuplot " + (dir / "est.csv").string() + " -o " +
                             (dir / "none.png").string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("gnuplot ('/nonexistent/gnuplot') was not found"), std::string::npos) << r.err;
  const auto pdf = run_accelid("plot " + (dir / "est.csv").string() + " -o " + (dir / "fig.pdf").string());
  EXPECT_EQ(pdf.exit_code, 2);
  EXPECT_NE(pdf.err.find(".png or .svg"), std::string::npos) << pdf.err;
  const auto width = run_accelid("plot --width 10 " + (dir / "est.csv").string());
  EXPECT_EQ(width.exit_code, 2);
  EXPECT_NE(width.err.find("width = 10"), std::string::npos) << width.err;
}

TEST(CliVersion, EverySubcommandPrintsTheVersion) {
  const auto top = run_accelid("--version");
  ASSERT_EQ(top.exit_code, 0);
  EXPECT_EQ(top.out, std::string("accelid ") + ACCELID_VERSION + "\n");
  for (const char* sub : {"simulate", "estimate", "evaluate", "demo", "coefficients", "train", "plot"}) {
    const auto r = run_accelid(std::string(sub) + " --version");
    EXPECT_EQ(r.exit_code, 0) << sub << ": " << r.err;
    EXPECT_EQ(r.out, top.out) << sub;
  }
}

}  // namespace
}  // namespace accelid::test
