// The run checks keep their warnings and the summary as data (pipeline/run_checks.hpp): each warning once, in
// the order found, handed to the listener; notices are handed over but not counted; the summary's last lines
// list the warnings. And the method checks of pipeline/checked_estimator.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "accelid/pipeline/checked_estimator.hpp"
#include "accelid/pipeline/run_checks.hpp"

namespace accelid {
namespace {

TEST(RunChecks, WarningsAreDataHandedToTheListenerOnce) {
  std::vector<std::pair<std::string, bool>> heard;
  RunChecks checks(run_check_settings(Method::kKalman, "arcsec"),
                   [&heard](const std::string& text, bool counted) { heard.emplace_back(text, counted); });
  // w0 dt = 4 > pi: the aliasing warning, at configure().
  const OscillatorParameters p{.omega0 = 4.0, .xi = 0.01, .dt = 1.0};
  checks.configure(p, kNaN, 0, "");
  checks.warn("aliasing", "a second text under the same key is not kept");
  checks.notice("a notice");
  Estimate e;
  e.status = Status::kWarmup;
  for (int i = 0; i < 3; ++i) checks.observe(std::sin(i), e);
  checks.finish();
  ASSERT_EQ(checks.warning_keys(), (std::vector<std::string>{"aliasing", "no-estimate"}));
  ASSERT_EQ(checks.warnings().size(), 2u);
  EXPECT_NE(checks.warnings()[0].find("w0 dt = 4 rad is above pi"), std::string::npos)
      << checks.warnings()[0];
  EXPECT_EQ(checks.notices(), (std::vector<std::string>{"a notice"}));
  ASSERT_EQ(heard.size(), 3u);
  EXPECT_EQ(heard[0], std::make_pair(checks.warnings()[0], true));
  EXPECT_EQ(heard[1], std::make_pair(std::string("a notice"), false));
  EXPECT_EQ(heard[2], std::make_pair(checks.warnings()[1], true));

  const std::vector<std::string> summary = checks.summary_lines();
  ASSERT_GE(summary.size(), 4u);
  EXPECT_EQ(summary.front(), "3 rows (kalman): warmup 3");
  EXPECT_EQ(summary[summary.size() - 3], "2 warnings:");
  EXPECT_EQ(summary[summary.size() - 2], "  " + checks.warnings()[0]);
  EXPECT_EQ(summary.back(), "  " + checks.warnings()[1]);
}

TEST(RunChecks, MethodChecks) {
  // sqrt(sigma^2 / q_r): sigma 1, q_r 1e-4 -> 100 samples; none without a walk.
  EXPECT_EQ(kalman_alpha_p_memory(1.0, 1e-4), 100);
  EXPECT_EQ(kalman_alpha_p_memory(1.0, 0.0), 0);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  RunChecks checks(run_check_settings(Method::kLsq, "arcsec"));
  // A window of 20 samples is a third of the 63 s period: usable, with the warning.
  check_lsq_window(p, 20, SlidingLsq::Options{}.rank_tolerance, checks);
  EXPECT_EQ(checks.warning_keys(), (std::vector<std::string>{"short-window"}));
  EXPECT_THROW(check_lsq_window(p, 2, SlidingLsq::Options{}.rank_tolerance, checks), std::invalid_argument);
  // --startup-s: in damped periods of the first guess, at least half of one.
  EXPECT_DOUBLE_EQ(startup_periods_from_seconds(3.0 * p.period(), p), 3.0);
  EXPECT_THROW(startup_periods_from_seconds(10.0, p), std::invalid_argument);
  EXPECT_THROW(startup_periods_from_seconds(-1.0, p), std::invalid_argument);
}

}  // namespace
}  // namespace accelid
