// tests/gravity_settings_test.cpp: the reduction's settings from their text (gravity/gravity_settings.hpp)
// refuse what they cannot read naming the flag, and the live run's row reader gives the rows of an estimate
// CSV in m/s^2 with the ok rule of the whole-file reader.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "accelid/gravity/gravity_settings.hpp"

namespace accelid {
namespace {

std::string message_of(const auto& call) {
  try {
    call();
  } catch (const std::exception& e) { return e.what(); }
  return "";
}

TEST(GravitySettings, SecondsOrAutoReadsAFiniteNumberAndNamesTheFlagOtherwise) {
  EXPECT_FALSE(seconds_or_auto("auto", "--nav-lag").has_value());
  EXPECT_EQ(seconds_or_auto("-1.25", "--nav-lag"), -1.25);
  for (const char* bad : {"", "1s", "inf", "nan", "1e999", "auto "}) {
    EXPECT_THROW(seconds_or_auto(bad, "--nav-lag"), std::invalid_argument) << bad;
  }
  EXPECT_EQ(message_of([] { seconds_or_auto("x", "--estimator-delay", "seconds"); }),
            "--estimator-delay 'x': give auto or seconds");
}

TEST(GravitySettings, TideNeedsT0AndBadSettingsNameTheirFlag) {
  GravitySettings s;
  const GravityOptions plain = gravity_options(s);
  EXPECT_EQ(plain.tide, TideModel::kNone);
  EXPECT_EQ(plain.differentiator.half_width, DifferentiatorOptions{}.half_width);
  s.tide = "longman";
  EXPECT_EQ(message_of([&] { gravity_options(s); }), "--tide longman needs --t0 (the UTC time of t = 0)");
  s.t0 = "1700000000";
  EXPECT_EQ(gravity_options(s).t0_unix, 1700000000.0);
  s.t0 = "yesterday";
  EXPECT_EQ(message_of([&] { gravity_options(s); }).rfind("--t0 'yesterday': ", 0), 0u);
  s = {};
  s.diff_half_width = 0;
  EXPECT_EQ(message_of([&] { gravity_options(s); }).rfind("--diff-degree/--diff-half-width: ", 0), 0u);
  NavTrack nav;
  nav.t.assign(static_cast<std::size_t>(2 * DifferentiatorOptions{}.half_width), 0.0);
  EXPECT_THROW(require_nav_rows(nav, plain, "nav.csv"), std::runtime_error);
  nav.t.push_back(0.0);
  EXPECT_NO_THROW(require_nav_rows(nav, plain, "nav.csv"));
}

TEST(GravitySettings, RowStreamScalesAccelAndOkIsStatusOkWithAFiniteAccel) {
  std::istringstream in("t,accel,accel_std,status\n0,1,0.5,ok\n1,,0.5,ok\n2,3,,warmup\n");
  CsvReader reader(in, "est.csv");
  EstimateRowStream rows(reader, 1e-5);
  EXPECT_FALSE(rows.has_t_ref());
  EstimateRow r{};
  ASSERT_TRUE(rows.next(r));
  EXPECT_EQ(r.t, 0.0);
  EXPECT_DOUBLE_EQ(r.accel, 1e-5);
  EXPECT_DOUBLE_EQ(r.accel_std, 0.5e-5);
  EXPECT_TRUE(r.ok);
  EXPECT_TRUE(std::isnan(r.t_ref));
  ASSERT_TRUE(rows.next(r));
  EXPECT_FALSE(r.ok);  // no accel
  ASSERT_TRUE(rows.next(r));
  EXPECT_EQ(r.status, "warmup");
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(std::isnan(r.accel_std));
  EXPECT_FALSE(rows.next(r));

  std::istringstream without("t,alpha_p\n0,1\n");
  CsvReader no_accel(without, "est.csv");
  EXPECT_THROW(EstimateRowStream(no_accel, 1.0), CsvError);
  std::istringstream gap("t,accel,t_ref\n0,1,0\n,1,1\n");
  CsvReader gap_reader(gap, "est.csv");
  EstimateRowStream gap_rows(gap_reader, 1.0);
  EXPECT_TRUE(gap_rows.has_t_ref());
  ASSERT_TRUE(gap_rows.next(r));
  EXPECT_EQ(r.status, "ok");  // no status column: every row ok
  EXPECT_EQ(message_of([&] { gap_rows.next(r); }), "est.csv:3: t is empty or not finite");
}

}  // namespace
}  // namespace accelid
