// End-to-end tests of the consistency test, the model_mismatch status, the gate recovery, the approach-1 model
// near the unstable equilibrium, the warnings and the summary, as a user runs them (CLI defaults).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <sstream>

#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

// The estimator output as columns by name (numbers as text).
struct Output {
  std::map<std::string, std::vector<std::string>> columns;
  const std::vector<std::string>& operator[](const std::string& name) const { return columns.at(name); }
  std::size_t rows() const { return columns.at("t").size(); }
  double number(const std::string& name, std::size_t row) const {
    const std::string& text = columns.at(name)[row];
    return text.empty() ? std::nan("") : std::stod(text);
  }
};

Output parse(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream h(line); std::getline(h, line, ',');) header.push_back(line);
  Output out;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream row(line);
    std::string field;
    while (std::getline(row, field, ',')) fields.push_back(field);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    for (std::size_t i = 0; i < header.size(); ++i)
      out.columns[header[i]].push_back(i < fields.size() ? fields[i] : "");
  }
  return out;
}

struct Shares {
  std::size_t rows = 0;  // rows counted (after warm-up, from t_from)
  std::size_t ok = 0, mismatch = 0;
};

Shares count(const Output& out, double t_from = -1.0) {
  Shares s;
  for (std::size_t i = 0; i < out.rows(); ++i) {
    const std::string& status = out["status"][i];
    if (status == "warmup" || out.number("t", i) < t_from) continue;
    ++s.rows;
    if (status == "ok") ++s.ok;
    if (status == "model_mismatch") ++s.mismatch;
  }
  return s;
}

// Target: clean default-scenario records flag at most 1e-3 of the rows after warm-up, every method, CLI defaults.
// The expected share is the alarm rate 1e-4 (consistency_monitor.hpp); with W = 628 (one period) and N rows in
// all, Var(share) <= a (2W - 1) / N, so the Chebyshev bound at 1/k^2 = 1e-2 is a + 10 sqrt(a (2W - 1) / N),
// which for N = 3 x 6001 rows is 0.026: the target 1e-3 is the tighter of the two and is what is asserted.
TEST(CliConsistency, CleanRecordsFlagAtMostOneInAThousandRowsForEveryMethod) {
  const auto weights = temp_dir() / "clean-weights.json";
  const CommandResult train = run_accelid("train --scenario default --records 2 -o " + weights.string());
  ASSERT_EQ(train.exit_code, 0) << train.err;
  for (const std::string method : {"kalman", "lsq", "adaline", "adaptive"}) {
    Shares total;
    for (int seed : {1, 2, 3}) {
      const auto file = simulated("clean-" + std::to_string(seed) + ".csv", "--seed " + std::to_string(seed));
      // The --sigma a user gives (the scenario's 1"); the adaptive estimator would otherwise estimate it.
      const std::string extra =
          (method == "adaline" ? " --weights " + weights.string() : kParams) + " --sigma 1";
      const CommandResult r = run_accelid("estimate --method " + method + extra + " " + file.string());
      ASSERT_EQ(r.exit_code, 0) << r.err;
      const Shares s = count(parse(r.out));
      total.rows += s.rows;
      total.mismatch += s.mismatch;
      total.ok += s.ok;
    }
    const double share = static_cast<double>(total.mismatch) / static_cast<double>(total.rows);
    std::printf("%s: %zu of %zu rows after warm-up flagged model_mismatch (%.2g; alarm rate 1e-4)\n",
                method.c_str(), total.mismatch, total.rows, share);
    EXPECT_LE(share, 1e-3) << method;
    EXPECT_GE(total.ok + total.mismatch, total.rows * 99 / 100) << method;  // the rest are ok (no gaps here)
  }
}

// Target: w0 changes by 5 % at 300 s; kalman and lsq told the old w0: at most 10 % of the rows from three periods
// after the change are still ok.
TEST(CliConsistency, AFivePercentStepOfOmega0IsFlagged) {
  const auto file =
      simulated("omega0-step.csv", "--seed 4 --set omega0_step=0.05 --set omega0_step_time=300");
  const double from = 300.0 + 3.0 * 2.0 * std::numbers::pi / 0.1;
  for (const std::string method : {"kalman", "lsq"}) {
    const CommandResult r = run_accelid("estimate --method " + method + kParams + file.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Output out = parse(r.out);
    const Shares after = count(out, from);
    const Shares before = count(out, -1.0);
    std::printf("%s: %zu of %zu rows still ok from t = %.0f s (%zu model_mismatch in the whole record)\n",
                method.c_str(), after.ok, after.rows, from, before.mismatch);
    ASSERT_GT(after.rows, 1000u);
    EXPECT_LE(static_cast<double>(after.ok), 0.10 * static_cast<double>(after.rows)) << method;
  }
}

// The paper's Kalman filter at a 10 deg amplitude: sin(alpha) is not alpha, the filter's alpha_P is off by tens of
// arcseconds while its std is hundredths; the rows must say so. The amplitude warning names the bias.
TEST(CliConsistency, PapersKalmanAtTenDegreesIsNotOk) {
  const auto file = simulated("ten-deg.csv", "--seed 5 --amplitude-deg 10");
  const CommandResult r = run_accelid("estimate --method kalman --summary" + kParams + file.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Shares s = count(parse(r.out), 2.0 * std::numbers::pi / 0.1);  // after the first period
  std::printf("10 deg: %zu of %zu rows ok after the first period\n", s.ok, s.rows);
  EXPECT_LE(static_cast<double>(s.ok), 0.01 * static_cast<double>(s.rows));
  EXPECT_NE(r.err.find("A^2/16"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("summary:"), std::string::npos) << r.err;
}

// Approach 1 near the unstable equilibrium: the default (damping in tilt) is equation (1) and fits its data (its
// alpha_P error within 4 of its own std, most rows ok); the paper-literal damping in azimuth is anti-damped: it
// warns and its rows are not ok. The record stays in the linear range (0.01 deg growing to 2.2 deg in 60 s;
// the default release of 0.5 deg falls over within a minute, where no linear model holds).
TEST(CliConsistency, PrecessionModelNearTheUnstableEquilibrium) {
  const auto file =
      simulated("unstable.csv", "--seed 6 --equilibrium unstable --amplitude-deg 0.01 --duration 60");
  const std::string unstable = kParams + "--equilibrium unstable --model ";
  {
    const CommandResult r =
        run_accelid("estimate --method kalman" + unstable + "precession " + file.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Output out = parse(r.out);
    const Shares s = count(out);
    const std::size_t last = out.rows() - 1;
    const double error = out.number("alpha_p", last) - 100.0;
    std::printf("precession (tilt): %zu of %zu ok, final alpha_P error %.3g\" (std %.3g\")\n", s.ok, s.rows,
                error, out.number("alpha_p_std", last));
    EXPECT_LE(std::abs(error), 4.0 * out.number("alpha_p_std", last));
    EXPECT_GE(static_cast<double>(s.ok), 0.99 * static_cast<double>(s.rows));
    EXPECT_EQ(r.err.find("anti-damped"), std::string::npos) << r.err;
  }
  {
    const CommandResult r =
        run_accelid("estimate --method kalman" + unstable + "precession-azimuth " + file.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Shares s = count(parse(r.out), 30.0);
    std::printf("precession-azimuth: %zu of %zu ok after 30 s\n", s.ok, s.rows);
    EXPECT_LE(static_cast<double>(s.ok), 0.05 * static_cast<double>(s.rows));
    EXPECT_NE(r.err.find("anti-damped"), std::string::npos) << r.err;
  }
}

// The case of the issue: with --gate, a filter whose start is off (a prior of alpha_P 1000" away, held with a
// std of 0.1") rejected nearly every sample to the end of the record. With the gate recovery it restarts after
// --gate-recovery rejections in a row and then tracks: few outliers, alpha_P right at the end.
TEST(CliConsistency, GateRecoversAfterARunOfRejections) {
  const auto file = simulated("gate.csv", "--seed 7");
  const std::string flags = "estimate --method kalman --gate 29.7 --r0 1100 --sigma-r0 0.1" + kParams;
  const CommandResult r = run_accelid(flags + file.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Output out = parse(r.out);
  std::size_t outliers = 0;
  for (const auto& st : out["status"]) outliers += st == "outlier" ? 1 : 0;
  const std::size_t last = out.rows() - 1;
  std::printf("gate recovery: %zu outlier rows of %zu, final alpha_P %.4f\" +- %.3g\"\n", outliers,
              out.rows(), out.number("alpha_p", last), out.number("alpha_p_std", last));
  EXPECT_LE(outliers, 100u);
  EXPECT_LE(std::abs(out.number("alpha_p", last) - 100.0), 4.0 * out.number("alpha_p_std", last) + 0.05);
  EXPECT_EQ(out["status"][last], "ok");
}

TEST(CliConsistency, WarningsOnceEachAndQuietSilencesThem) {
  const auto file = simulated("warn.csv", "--seed 8 --duration 200");
  {
    // --sigma 10 on 1" noise; an LSQ window longer than the 2001-row record.
    const CommandResult r =
        run_accelid("estimate --method lsq --sigma 10 --window 2500 --summary" + kParams + file.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("is far from the noise std the data show"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("longer than the record"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("summary: 2001 rows (lsq): warmup 2001"), std::string::npos) << r.err;
    // Once each: the warning line and its copy in the summary.
    std::size_t n = 0;
    for (auto at = r.err.find("far from the noise std"); at != std::string::npos;
         at = r.err.find("far from the noise std", at + 1))
      ++n;
    EXPECT_EQ(n, 2u) << r.err;
  }
  {
    // w0 dt = 4 > pi: aliasing.
    const CommandResult r = run_accelid("estimate --method kalman --omega0 40 --xi 0.005 " + file.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("aliases"), std::string::npos) << r.err;
    const CommandResult q =
        run_accelid("estimate --method kalman --quiet --summary --omega0 40 --xi 0.005 " + file.string());
    ASSERT_EQ(q.exit_code, 0) << q.err;
    EXPECT_EQ(q.err, "");
  }
  {
    // The adaptive summary names w0 and xi (a longer record: the default step budget defers the start-up).
    const auto longer = simulated("warn-adaptive.csv", "--seed 8 --duration 400");
    const CommandResult r = run_accelid("estimate --method adaptive --summary" + kParams + longer.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("w0 = "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("final alpha_P = "), std::string::npos) << r.err;
  }
}

TEST(CliConsistency, AlarmRateIsValidatedAndZeroTurnsTheTestOff) {
  const auto file = simulated("rate.csv", "--seed 9 --duration 100 --amplitude-deg 10");
  const CommandResult bad = run_accelid("estimate --method lsq --alarm-rate 0.7" + kParams + file.string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--alarm-rate = 0.7"), std::string::npos) << bad.err;
  const CommandResult off = run_accelid("estimate --method kalman --alarm-rate 0" + kParams + file.string());
  ASSERT_EQ(off.exit_code, 0) << off.err;
  EXPECT_EQ(count(parse(off.out)).mismatch, 0u);
  const CommandResult on = run_accelid("estimate --method kalman" + kParams + file.string());
  EXPECT_GT(count(parse(on.out)).mismatch, 0u);
}

}  // namespace
}  // namespace accelid::test
