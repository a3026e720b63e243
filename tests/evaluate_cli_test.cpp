// End-to-end tests of `accelid evaluate` and `accelid demo` (short records so Debug runs stay quick).
#include <gtest/gtest.h>

#include <filesystem>

#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

namespace fs = std::filesystem;

// dt = 0.5 s and 150-200 s records: every method still sees more than one 2-period window.
const std::string kShort = " --set dt=0.5 --set duration=150";

TEST(CliEvaluate, PrintsTheMarkdownTableOnStdout) {
  const CommandResult r = run_accelid("evaluate --runs 2 --methods lsq,kalman" + kShort);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| method | alpha_P bias (arcsec) |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n| lsq | "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n| kalman | "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("| adaline |"), std::string::npos);
  // stderr is not a terminal here: no progress bar.
  EXPECT_EQ(r.err.find("runs/s"), std::string::npos) << r.err;
}

TEST(CliEvaluate, OutputDirectoryHoldsJsonCsvReportAndFigures) {
  const fs::path dir = temp_dir() / "evaluate-out";
  fs::remove_all(dir);
  const CommandResult r = run_accelid(
      "evaluate --runs 2 --seed 9 --methods lsq --threads 2 --sweep "
      "omega0_error=-0.02:0.02:3 --output " +
      dir.string() + kShort);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("### Sweep of `omega0_error`"), std::string::npos) << r.out;
  const std::string json = read_file(dir / "evaluation.json");
  EXPECT_NE(json.find("\"accelid_version\": \"" ACCELID_VERSION "\""), std::string::npos);
  EXPECT_NE(json.find("\"seed\": 9"), std::string::npos);
  EXPECT_NE(json.find("\"key\": \"omega0_error\""), std::string::npos);
  EXPECT_EQ(read_file(dir / "curves.csv").rfind("t,alpha,alpha_p_true,lsq_alpha_p,", 0), 0u);
  EXPECT_EQ(read_file(dir / "sweep.csv").rfind("value,axis,", 0), 0u);
  EXPECT_NE(read_file(dir / "report.md").find("| method |"), std::string::npos);
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    for (const char* f : {"signal.png", "signal.svg", "error.png", "rmse.svg", "sweep.png", "sweep.svg"}) {
      EXPECT_GT(fs::file_size(dir / f), 0u) << f;
    }
  } else {
    EXPECT_NE(r.err.find("gnuplot"), std::string::npos) << r.err;
  }
}

TEST(CliEvaluate, BadArgumentsAreNamedWithExitCode2) {
  CommandResult r = run_accelid("evaluate --sweep omega0_error=1:2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("FROM:TO:STEPS"), std::string::npos) << r.err;
  r = run_accelid("evaluate --sweep nonsense=0:1:3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nonsense"), std::string::npos) << r.err;
  r = run_accelid("evaluate --sweep sigma=0:1:zero");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("STEPS"), std::string::npos) << r.err;
  r = run_accelid("evaluate --methods kalman,foo");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("foo"), std::string::npos) << r.err;
  r = run_accelid("evaluate --set omega0_error");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("KEY=VALUE"), std::string::npos) << r.err;
  r = run_accelid("evaluate --runs 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("runs"), std::string::npos) << r.err;
}

TEST(CliEvaluate, UnwritableOutputIsAnIoError) {
  const fs::path file = temp_dir() / "plain-file";
  write_file(file, "x");
  const CommandResult r =
      run_accelid("evaluate --runs 1 --methods lsq --output " + (file / "sub").string() + kShort);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("plain-file"), std::string::npos) << r.err;
}

TEST(CliDemo, ComparesEveryMethodOnBothScenariosAndWritesTheReport) {
  const fs::path dir = temp_dir() / "demo-out";
  fs::remove_all(dir);
  // --sweep-runs 0: the assumed-w0 sweep (11 x retrained ADALINE) is covered by the evaluate test above.
  const CommandResult r =
      run_accelid("demo --runs 1 --sweep-runs 0 --set dt=0.5 --set duration=200 --output " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("default RMSE (arcsec)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("hard RMSE (arcsec)"), std::string::npos) << r.out;
  for (const char* method : {"kalman", "lsq", "adaline"}) {
    EXPECT_NE(r.out.find(std::string("\n| ") + method + " | "), std::string::npos) << method;
  }
  EXPECT_NE(r.out.find("Verdict: on default "), std::string::npos) << r.out;
  const std::string report = read_file(dir / "report.md");
  EXPECT_NE(report.find("## Comparison"), std::string::npos);
  EXPECT_NE(read_file(dir / "demo.json").find("\"command\": \"demo\""), std::string::npos);
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    EXPECT_NE(report.find("![default_signal.png](default_signal.png)"), std::string::npos) << report;
    EXPECT_GT(fs::file_size(dir / "hard_error.png"), 0u);
  }
}

}  // namespace
}  // namespace accelid::test
