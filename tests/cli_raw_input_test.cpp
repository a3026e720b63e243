// `accelid estimate --skip-lines N --no-header`: raw logger files (a preamble, then bare numbers) give the
// same rows as the same samples in our CSV with a header; bad use names the flag, bad data the line.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

// The file's data rows as "t,alpha" pairs, split into the alpha column alone and the pairs.
struct Split {
  std::string alpha_only, pairs;
};

Split split_record(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header: t,alpha,...
  Split out;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string t, alpha;
    std::getline(row, t, ',');
    std::getline(row, alpha, ',');
    out.alpha_only += alpha + "\n";
    out.pairs += t + "," + alpha + "\n";
  }
  return out;
}

TEST(CliRawInput, HeaderlessFilesGiveTheRowsOfTheCsvWithAHeader) {
  const auto file = simulated("raw_source.csv", "--duration 60");
  const CommandResult reference = run_accelid("estimate --method kalman" + kParams + file.string());
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  const Split split = split_record(read_file(file));
  const auto one = temp_dir() / "raw_one.txt";
  const auto two = temp_dir() / "raw_two.txt";
  write_file(one, "trigger_start_deg, sample_rate, duration_sec\n0, 10, 60\n" + split.alpha_only);
  write_file(two, split.pairs);
  const CommandResult r1 = run_accelid("estimate --method kalman" + kParams +
                                       "--skip-lines 2 --no-header --dt 0.1 " + one.string());
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  const CommandResult r2 = run_accelid("estimate --method kalman" + kParams + "--no-header " + two.string());
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  // The time column of the one-column file is k dt: the same numbers as the simulator's t = k dt.
  EXPECT_EQ(r1.out, reference.out);
  EXPECT_EQ(r2.out, reference.out);
}

TEST(CliRawInput, BadUseNamesTheFlagBadDataTheLine) {
  const auto one = temp_dir() / "raw_bad.txt";
  write_file(one, "preamble\n1\n2\nx\n");
  CommandResult r =
      run_accelid("estimate --method kalman" + kParams + "--skip-lines 1 --no-header " + one.string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--dt"), std::string::npos) << r.err;
  r = run_accelid("estimate --method kalman" + kParams + "--skip-lines 1 --no-header --dt 0.1 " +
                  one.string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("raw_bad.txt:4:"), std::string::npos) << r.err;
  r = run_accelid("estimate --method kalman" + kParams + "--no-header --input-format f64 --dt 0.1 " +
                  one.string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--no-header"), std::string::npos) << r.err;
  // Without the flags the preamble is read as a header and the message says which columns it found.
  r = run_accelid("estimate --method kalman" + kParams + one.string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("no column named 't'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace accelid::test
