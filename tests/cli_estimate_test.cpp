#include <gtest/gtest.h>

#include <sstream>

#include "cli_test_util.hpp"
#include "accelid/io/csv_reader.hpp"

namespace accelid::test {
namespace {

// Parses the estimator output: a column by name.
std::vector<std::string> column(const std::string& csv, const std::string& name) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream h(line); std::getline(h, line, ',');) header.push_back(line);
  const auto index = std::find(header.begin(), header.end(), name) - header.begin();
  std::vector<std::string> out;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream row(line);
    std::string field;
    while (std::getline(row, field, ',')) fields.push_back(field);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    out.push_back(static_cast<std::size_t>(index) < fields.size() ? fields[index] : "<missing>");
  }
  return out;
}

TEST(CliEstimate, KalmanOneRowPerInputRowWithGapsKept) {
  const auto file = simulated("gaps.csv", "--duration 100 --set dropout_rate=0.05");
  for (const std::string method : {"kalman", "lsq"}) {
    SCOPED_TRACE(method);
    // --window is an lsq option; kalman refuses it (CliSafety.AnOptionOfAnotherMethodIsRefusedNamingItsMethod).
    const CommandResult r = run_accelid("estimate --method " + method + kParams +
                                        (method == "lsq" ? "--window 300 " : "") + file.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string input = read_file(file);
    EXPECT_EQ(count_lines(r.out), count_lines(input));
    const auto status = column(r.out, "status");
    const auto alpha = column(input, "alpha");
    ASSERT_EQ(status.size(), alpha.size());
    std::size_t gaps = 0;
    for (std::size_t i = 0; i < alpha.size(); ++i) {
      if (alpha[i].empty()) {
        ++gaps;
        EXPECT_EQ(status[i], i < 299 && method == "lsq" ? "warmup" : "gap") << "row " << i;
      }
    }
    EXPECT_GT(gaps, 10u);
    EXPECT_EQ(column(r.out, "t"), column(input, "t"));
  }
}

TEST(CliEstimate, OutliersAreGatedWhenAsked) {
  const auto file = simulated("outliers.csv", "--duration 200 --set outlier_rate=0.01 --set outlier_amp=50");
  const CommandResult plain = run_accelid("estimate --method kalman" + kParams + file.string());
  const CommandResult gated = run_accelid("estimate --method kalman --gate 25" + kParams + file.string());
  ASSERT_EQ(gated.exit_code, 0) << gated.err;
  const auto status_plain = column(plain.out, "status"), status_gated = column(gated.out, "status");
  EXPECT_EQ(std::count(status_plain.begin(), status_plain.end(), "outlier"), 0);
  // ~1 % of 2001 samples are 50-sigma outliers; the gate at NIS 25 (5 sigma) catches essentially all of them
  // once the filter has converged (the first few samples are dominated by the prior).
  const auto caught = std::count(status_gated.begin(), status_gated.end(), "outlier");
  EXPECT_GE(caught, 8);
  EXPECT_LE(caught, 45);
}

TEST(CliEstimate, MissingRowsArePredictedThroughWithoutInventingRows) {
  const std::string csv = "t,alpha\n0,1\n0.1,2\n0.4,3\n0.5,4\n";
  const CommandResult r = run_accelid("estimate --method kalman" + kParams + "-", csv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(column(r.out, "t"), (std::vector<std::string>{"0", "0.1", "0.4", "0.5"}));
}

TEST(CliEstimate, BadInputNamesTheLine) {
  CommandResult r = run_accelid("estimate --method kalman" + kParams + "-", "t,alpha\n0,1\n0.1,x\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("<stdin>:3"), std::string::npos) << r.err;
  r = run_accelid("estimate --method kalman" + kParams + "-", "t,alpha\n0,1\n0.1,1\n0.1,1\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("<stdin>:4: time 0.1 repeats"), std::string::npos) << r.err;
  r = run_accelid("estimate --method kalman" + kParams + "-", "");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("empty input"), std::string::npos) << r.err;
  r = run_accelid("estimate --method kalman" + kParams + "-", "t,alpha\n0,1\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--dt"), std::string::npos) << r.err;
  r = run_accelid("estimate --method kalman --omega0 0 --xi 0.005 -", "t,alpha\n0,1\n0.1,1\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("omega0"), std::string::npos) << r.err;
  r = run_accelid("estimate --method kalman -", "t,alpha\n0,1\n0.1,1\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--omega0"), std::string::npos) << r.err;
  r = run_accelid("estimate --method lsq --window 2" + kParams + "-", "t,alpha\n0,1\n0.1,1\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("window"), std::string::npos) << r.err;
  r = run_accelid("estimate --method kalman" + kParams + "/nonexistent.csv");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("/nonexistent.csv"), std::string::npos) << r.err;
  r = run_accelid("estimate --method kalman --time-col time" + kParams + "-", "t,alpha\n0,1\n0.1,1\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no column named 'time'"), std::string::npos) << r.err;
}

TEST(CliEstimate, LsqWarmupRowsHaveEmptyAlphaP) {
  const auto file = simulated("short.csv", "--duration 50");
  const CommandResult r = run_accelid("estimate --method lsq --window 100" + kParams + file.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto alpha_p = column(r.out, "alpha_p"), status = column(r.out, "status");
  for (std::size_t i = 0; i < 99; ++i) {
    EXPECT_EQ(alpha_p[i], "");
    EXPECT_EQ(status[i], "warmup");
  }
  EXPECT_EQ(status[99], "ok");
  EXPECT_NE(r.err.find("shorter than one period"), std::string::npos);  // 100 samples = 0.16 periods
}

}  // namespace
}  // namespace accelid::test
