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

// --stamp centroid: the t column is lsq's t_ref (the time alpha_P refers to: 61.8 s before the newest sample
// for the default two-period window), empty where there is no estimate; a method without t_ref is refused.
TEST(CliEstimate, StampCentroidWritesTheTimeReference) {
  const auto file = simulated("centroid.csv", "--duration 200");
  const CommandResult plain = run_accelid("estimate --method lsq" + kParams + file.string());
  const CommandResult centroid =
      run_accelid("estimate --method lsq --stamp centroid" + kParams + file.string());
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  ASSERT_EQ(centroid.exit_code, 0) << centroid.err;
  const auto t = column(plain.out, "t"), t_ref = column(plain.out, "t_ref"),
             stamped = column(centroid.out, "t");
  const auto status = column(plain.out, "status");
  ASSERT_EQ(stamped, t_ref);
  int ok = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (status[i] != "ok") continue;
    EXPECT_NEAR(std::stod(t[i]) - std::stod(t_ref[i]), 61.8, 0.05) << i;
    ++ok;
  }
  EXPECT_GT(ok, 0);
  EXPECT_EQ(t_ref.front(), "");  // warmup: no estimate, no time reference
  const CommandResult refused =
      run_accelid("estimate --method kalman --stamp centroid" + kParams + file.string());
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("t_ref"), std::string::npos) << refused.err;
}

// The parameter hold as the CLI shows it: a swing that is in the noise after ~320 s (xi = 0.02): the column
// params_held turns 1, a warning once and the summary line.
TEST(CliEstimate, AdaptiveSaysWhenTheParametersAreHeld) {
  const auto file = simulated("decay.csv", "--duration 1000 --xi 0.02");
  const CommandResult r =
      run_accelid("estimate --method adaptive --omega0 0.098 --xi 0.024 --summary " + file.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto held = column(r.out, "params_held");
  EXPECT_EQ(held.front(), "0");
  EXPECT_EQ(held.back(), "1");
  EXPECT_NE(r.err.find("accelid: warning: w0 and xi held since t = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("accelid: summary: w0 and xi held since t = "), std::string::npos) << r.err;
}

}  // namespace
}  // namespace accelid::test
