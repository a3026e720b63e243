#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

// Whole periods, xi = 0 (docs/theory.md 3.1): l_P = 1/K for every tap, inflation 1, sum l_P = 1.
TEST(CliCoefficients, WholePeriodsGiveTheMovingAverage) {
  // w0 dt = 2 pi / 40: K = 80 is exactly 2 periods.
  std::ostringstream w0_text;
  w0_text.precision(17);
  w0_text << 2.0 * M_PI / 4.0;
  const std::string w0 = w0_text.str();
  const CommandResult r = run_accelid("coefficients --omega0 " + w0 + " --xi 0 --dt 0.1 --window 80");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "j,tau,l_p,l_c,l_s");
  int rows = 0;
  while (std::getline(in, line)) {
    std::stringstream fields(line);
    std::string j, tau, lp;
    std::getline(fields, j, ',');
    std::getline(fields, tau, ',');
    std::getline(fields, lp, ',');
    EXPECT_NEAR(std::stod(lp), 1.0 / 80.0, 1e-14) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 80);
  const CommandResult s =
      run_accelid("coefficients --omega0 " + w0 + " --xi 0 --dt 0.1 --window 80 --table summary");
  EXPECT_NE(s.out.find("rank,3"), std::string::npos);
  const auto at = s.out.find("sum_l_p,");
  ASSERT_NE(at, std::string::npos);
  EXPECT_NEAR(std::stod(s.out.substr(at + 8)), 1.0, 1e-13);  // a sum of 80 terms: rounding ~ 80 eps
}

TEST(CliCoefficients, ResponseIsOneAtDcAndTheWindowIsRequired) {
  const CommandResult r = run_accelid(
      "coefficients --omega0 0.1 --xi 0 --window-periods 2 --table response --ratio-from 0 --ratio-to 1 "
      "--steps 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  std::stringstream fields(first);
  std::string omega, ratio, h_abs;
  std::getline(fields, omega, ',');
  std::getline(fields, ratio, ',');
  std::getline(fields, h_abs, ',');
  EXPECT_EQ(std::stod(omega), 0.0);
  EXPECT_NEAR(std::stod(h_abs), 1.0, 1e-12) << r.out;  // H_P(0) = sum l_P = 1
  const CommandResult bad = run_accelid("coefficients --omega0 0.1 --xi 0");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--window"), std::string::npos);
  const CommandResult tiny = run_accelid("coefficients --omega0 0.1 --xi 0 --window 2");
  EXPECT_EQ(tiny.exit_code, 2);
  EXPECT_NE(tiny.err.find("window"), std::string::npos);
}

}  // namespace
}  // namespace accelid::test
