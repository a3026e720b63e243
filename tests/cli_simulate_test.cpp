#include <gtest/gtest.h>

#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

TEST(CliSimulate, DefaultScenarioWritesHeaderAndOneRowPerSample) {
  const CommandResult r = run_accelid("simulate");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(
      r.out.substr(0, r.out.find('\n')),
      "t,alpha,alpha_p_true,alpha_zm_true,alpha_c_true,alpha_s_true,omega0_true,xi_true,alpha_p_accel_true,"
      "noise_true");
  EXPECT_EQ(count_lines(r.out), 6002u);  // header + 600 s at 10 Hz, both ends included
}

TEST(CliSimulate, SeedFlagsAndOutputFile) {
  const auto file = temp_dir() / "sim.csv";
  const CommandResult a = run_accelid("simulate --scenario hard --seed 5 --duration 10 -o " + file.string());
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const CommandResult b = run_accelid("simulate --scenario hard --seed 5 --duration 10");
  EXPECT_EQ(read_file(file), b.out);
  const CommandResult c = run_accelid("simulate --scenario hard --seed 6 --duration 10");
  EXPECT_NE(c.out, b.out);
  const CommandResult d = run_accelid("simulate --duration 1 --units deg --alpha-p 3600 --sigma 0");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_NE(d.out.find("\n0,"), std::string::npos);
  EXPECT_NE(d.out.find(",1,"), std::string::npos);  // alpha_p_true = 3600" = 1 deg
}

TEST(CliSimulate, TomlScenarioAndSetOverride) {
  const auto file = temp_dir() / "s.toml";
  write_file(file, "base = \"default\"\nduration = 2\nsigma = 0\n");
  const CommandResult r = run_accelid("simulate --scenario " + file.string() + " --set dt=0.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_lines(r.out), 1u + 5u);  // t = 0, 0.5, ..., 2
}

TEST(CliSimulate, BadParametersAreNamedWithExitCode2) {
  CommandResult r = run_accelid("simulate --omega0 -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("omega0"), std::string::npos);
  r = run_accelid("simulate --units furlong");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("units"), std::string::npos);
  r = run_accelid("simulate --set nonsense=1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nonsense"), std::string::npos);
  r = run_accelid("simulate --scenario /nonexistent.toml");
  EXPECT_EQ(r.exit_code, 3);  // a file that cannot be opened (docs/errors.md)
  EXPECT_NE(r.err.find("/nonexistent.toml"), std::string::npos);
  const auto bad = temp_dir() / "bad.toml";
  write_file(bad, "sigma = 1\nxi = -3\n");
  r = run_accelid("simulate --scenario " + bad.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("xi"), std::string::npos);
}

TEST(CliSimulate, ClosedPipeEndsQuietly) {
  const std::string command =
      std::string(ACCELID_CLI_PATH) + " simulate --duration 100000 2>&1 | head -c 100 >/dev/null";
  // head exits after 100 bytes; accelid must stop without an error message (stderr is piped into head too,
  // so a message would not be seen here; the exit status of the pipeline's first stage is checked instead).
  const std::string script = "bash -c 'set -o pipefail; " + command + "; echo ${PIPESTATUS[0]}'";
  std::FILE* pipe = popen(script.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buffer[64] = {};
  const std::size_t n = std::fread(buffer, 1, sizeof buffer - 1, pipe);
  pclose(pipe);
  EXPECT_EQ(std::string(buffer, n), "0\n");
}

}  // namespace
}  // namespace accelid::test
