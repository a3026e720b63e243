// tests/cli_time_jitter_test.cpp: `accelid estimate` on time stamps that jitter (docs/time-stamps.md), as a user
// runs it: a jittered CSV is accepted with the default options and the Kalman filter gets the actual steps (the
// same numbers as the library's timed step); a real gap is still a gap; a stamp beyond the tolerance is an error
// naming the line (CSV) or the row and byte (.npy); --time-jitter 0 is the strict rule; the warnings say how much
// the stamps jitter and which methods use the actual times.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/io/binary_signal.hpp"
#include "accelid/io/sample_clock.hpp"
#include "accelid/simulate/simulator.hpp"
#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& line : lines) out += line + "\n";
  return out;
}

// The k-th comma-separated field of a line.
std::string field(const std::string& line, std::size_t k) {
  std::size_t start = 0;
  for (std::size_t i = 0; i < k; ++i) start = line.find(',', start) + 1;
  return line.substr(start, line.find(',', start) - start);
}

// The default scenario with 3 % sample-time jitter, seed 4 (what `simulate --set time_jitter=0.03` writes).
constexpr std::uint64_t kSeed = 4;
const std::string kJitterFlags = "--seed 4 --set time_jitter=0.03";

TEST(CliTimeJitter, AJitteredCsvIsAcceptedByDefaultAndKalmanUsesTheActualSteps) {
  const auto file = simulated("jitter.csv", kJitterFlags);
  const CommandResult r = run_accelid("estimate --method kalman" + kParams + file.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> rows = lines_of(r.out);
  ASSERT_EQ(rows.size(), 6002u);  // header + one row per input row
  EXPECT_TRUE(contains(r.err, "time stamps jitter")) << r.err;
  EXPECT_TRUE(contains(r.err, "kalman uses the actual sample times")) << r.err;
  EXPECT_TRUE(contains(r.err, "dt = 0.1 s")) << r.err;  // the nominal dt from the jittered stamps
  // The same numbers as the library's timed step on the same record (the CSV round-trips exactly).
  Scenario s = default_scenario();
  s.time_jitter = 0.03;
  const SimulatedRecord record = simulate(s, kSeed);
  KalmanFilter filter(s.assumed_parameters(), {.sigma = 1.0});
  Estimate e;
  for (std::size_t i = 0; i < record.size(); ++i) {
    const double h = i == 0 ? kNaN : timed_interval(record.t[i] - record.t[i - 1], 0, 0.1);
    e = std::isnan(h) ? filter.step(record.alpha[i]) : filter.step(record.alpha[i], h);
  }
  EXPECT_EQ(std::stod(field(rows.back(), 1)), e.alpha_p);
  EXPECT_LE(std::abs(e.alpha_p - record.alpha_p_true.back()), 4.0 * e.alpha_p_std);
  EXPECT_EQ(field(rows.back(), 6), "ok");
  // On the nominal grid the innovations show the timing error (the consistency test flags the rows).
  const CommandResult nominal =
      run_accelid("estimate --method kalman --sample-times nominal" + kParams + file.string());
  ASSERT_EQ(nominal.exit_code, 0) << nominal.err;
  EXPECT_TRUE(
      contains(nominal.err, "kalman runs on the nominal grid (dt = 0.1 s, as --sample-times nominal asks)"))
      << nominal.err;
  // lsq runs on the nominal grid, and says so.
  const CommandResult lsq = run_accelid("estimate --method lsq" + kParams + file.string());
  ASSERT_EQ(lsq.exit_code, 0) << lsq.err;
  EXPECT_TRUE(contains(lsq.err, "lsq runs on the nominal grid (dt = 0.1 s)")) << lsq.err;
  // --time-jitter 0: the strict rule refuses the file at the first jittered step, naming the line.
  const CommandResult strict =
      run_accelid("estimate --method kalman --time-jitter 0" + kParams + file.string());
  EXPECT_EQ(strict.exit_code, 1);
  EXPECT_TRUE(contains(strict.err, file.string() + ":4: irregular sampling")) << strict.err;
  // The tolerance's range is a usage error naming the flag.
  const CommandResult bad =
      run_accelid("estimate --method kalman --time-jitter 0.5" + kParams + file.string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_TRUE(contains(bad.err, "--time-jitter 0.5 is out of range")) << bad.err;
}

TEST(CliTimeJitter, ARealGapIsAGapAndAStampBeyondTheToleranceIsAnErrorNamingTheLine) {
  const auto file = simulated("jitter-gap.csv", kJitterFlags);
  std::vector<std::string> lines = lines_of(read_file(file));
  // Rows 3000..3002 removed: a step of ~4 dt, three missing samples predicted through, no row invented.
  lines.erase(lines.begin() + 1 + 3000, lines.begin() + 1 + 3003);
  const auto gap = temp_dir() / "jitter-gap-removed.csv";
  write_file(gap, joined(lines));
  CommandResult r = run_accelid("estimate --method kalman" + kParams + gap.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> rows = lines_of(r.out);
  ASSERT_EQ(rows.size(), lines.size());
  EXPECT_EQ(field(rows[1 + 3000], 0), field(lines[1 + 3000], 0));  // the row after the gap keeps its time
  EXPECT_EQ(field(rows.back(), 6), "ok");
  // A stamp 0.4 dt off the grid (line 2001 = row 2000): beyond the default 0.25, an error naming the line.
  const std::string row = lines[2001];
  const double t = std::stod(field(row, 0));
  char moved[64];
  std::snprintf(moved, sizeof moved, "%.17g", t + 0.04);
  lines[2001] = moved + row.substr(row.find(','));
  const auto off = temp_dir() / "jitter-off.csv";
  write_file(off, joined(lines));
  r = run_accelid("estimate --method kalman" + kParams + off.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, off.string() + ":2002: irregular sampling")) << r.err;
  EXPECT_TRUE(contains(r.err, "to within --time-jitter 0.25")) << r.err;
  // A wider tolerance accepts it.
  r = run_accelid("estimate --quiet --method kalman --time-jitter 0.45" + kParams + off.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(CliTimeJitter, ADriftingRateIsFollowedAndWarnedAbout) {
  // The interval grows by 5 % over the record: accepted (the grid interval is followed), and the warning says by
  // how much it moved from the nominal dt, which the grid-bound methods take as a w0 error.
  const auto file = simulated("drift.csv", "--seed 2 --duration 300 --set dt_drift=0.05");
  const CommandResult r = run_accelid("estimate --method lsq" + kParams + file.string() + " -o -");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "the sampling interval drifts")) << r.err;
  EXPECT_TRUE(
      contains(r.err, "lsq runs on the nominal grid; a method on the nominal grid sees it as a w0 error"))
      << r.err;
  // --time-jitter 0 (a fixed interval) refuses it once the drift exceeds 1e-3 of a step.
  const CommandResult strict = run_accelid("estimate --method lsq --time-jitter 0" + kParams + file.string());
  EXPECT_EQ(strict.exit_code, 1);
  EXPECT_TRUE(contains(strict.err, "irregular sampling")) << strict.err;
}

void write_npy(const std::filesystem::path& path, const SimulatedRecord& record, std::size_t bad_row) {
  std::FILE* out = std::fopen(path.c_str(), "wb");
  ASSERT_NE(out, nullptr);
  {
    BinaryTableWriter writer(out, BinaryLayout::kNpy, 2);
    for (std::size_t i = 0; i < record.size(); ++i) {
      writer.add(record.t[i] + (i == bad_row ? 0.04 : 0.0)).add(record.alpha[i]);
      writer.end_row();
    }
    writer.finish();
  }
  std::fclose(out);
}

TEST(CliTimeJitter, BinaryInputTheSame) {
  Scenario s = default_scenario();
  s.time_jitter = 0.03;
  s.duration = 200.0;
  const SimulatedRecord record = simulate(s, kSeed);
  const auto npy = temp_dir() / "jitter.npy";
  write_npy(npy, record, record.size());
  CommandResult r = run_accelid("estimate --method kalman" + kParams + npy.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(lines_of(r.out).size(), record.size() + 1);
  EXPECT_TRUE(contains(r.err, "kalman uses the actual sample times")) << r.err;
  // Row 1001 (0-based 1000) moved by 0.4 dt: the error names the row and its byte (128 + 16 per row).
  write_npy(npy, record, 1000);
  r = run_accelid("estimate --method kalman" + kParams + npy.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(
      r.err, "jitter.npy: byte " + std::to_string(128 + 16 * 1000) + ": row 1001: irregular sampling"))
      << r.err;
}

}  // namespace
}  // namespace accelid::test
