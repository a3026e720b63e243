// `accelid gravity` end to end: the columns, the resolution it states, the corrections it writes, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <vector>

#include "accelid/gravity/eotvos.hpp"
#include "accelid/gravity/normal_gravity.hpp"
#include "accelid/io/csv_reader.hpp"
#include "cli_test_util.hpp"

namespace accelid {
namespace {

using test::run_accelid;
constexpr double kPi = std::numbers::pi;

/// A ship sailing east along 45 N at 4 m/s with 1 m of 9 s swell over a constant 12 mGal anomaly; the meter
/// reads f = gamma(phi, h) + 12 mGal + h'' - E, in mGal. Navigation at 1 Hz (no velocities), estimate at 2 Hz.
class CliGravity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = test::temp_dir() / "gravity";
    std::filesystem::create_directories(dir_);
    std::ostringstream nav, est;
    nav.precision(12), est.precision(15);
    nav << "t,lat,lon,h\n";
    est << "t,alpha_p,accel,accel_std,status\n";
    const double v = 4.0, lat = 45.0;
    const EllipsoidRadii r = ellipsoid_radii(lat);
    for (int i = 0; i <= 2 * 900; ++i) {
      const double t = 0.5 * i;
      const double w = 2.0 * kPi / 9.0, h = std::sin(w * t), hdd = -w * w * std::sin(w * t);
      const double lon = 10.0 + v * t / (r.prime_vertical * std::cos(lat * kPi / 180.0)) * 180.0 / kPi;
      if (i % 2 == 0) nav << t << "," << lat << "," << lon << "," << h << "\n";
      const double f = normal_gravity_at_height(lat, h) + 12.0 * kMgal + hdd - eotvos(lat, h, 0.0, v);
      est << t << ",0," << f / kMgal << ",0.5," << (i < 10 ? "warmup" : "ok") << "\n";
    }
    test::write_file(dir_ / "nav.csv", nav.str());
    test::write_file(dir_ / "est.csv", est.str());
  }
  static std::string path(const char* name) { return (dir_ / name).string(); }
  static inline std::filesystem::path dir_;
};

struct Output {
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;
  std::vector<std::string> status;
};

Output parse(const std::string& text) {
  std::istringstream in(text);
  CsvReader reader(in, "output");
  Output o{reader.header(), {}, {}};
  std::vector<int> numeric;
  for (int c = 0; c + 1 < static_cast<int>(o.header.size()); ++c) numeric.push_back(c);
  reader.select(numeric);
  reader.select_text(static_cast<int>(o.header.size()) - 1);
  o.columns.resize(numeric.size());
  while (reader.read_row()) {
    for (std::size_t c = 0; c < numeric.size(); ++c) o.columns[c].push_back(reader.value(c));
    o.status.push_back(reader.text());
  }
  return o;
}

TEST_F(CliGravity, WritesTheColumnsInMilliGalAndStatesTheResolution) {
  const auto r = run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") +
                             " --accel-units mGal --filter blackman:240");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Output o = parse(r.out);
  const std::vector<std::string> expected{
      "t",        "lat",  "lon",     "h",       "accel",       "vert_accel", "eotvos", "normal_gravity",
      "free_air", "tide", "gravity", "anomaly", "anomaly_std", "status"};
  EXPECT_EQ(o.header, expected);
  // The header comment and the summary state the resolution: 240 s x 4 m/s / 2 = 480 m.
  EXPECT_EQ(r.out.rfind("# accelid gravity:", 0), 0u) << r.out.substr(0, 200);
  EXPECT_NE(r.out.find("half-wavelength resolution 480 m"), std::string::npos) << r.out.substr(0, 300);
  EXPECT_NE(r.err.find("half-wavelength resolution 480 m"), std::string::npos) << r.err;
  const double omega = wgs84().omega;
  std::size_t ok = 0;
  for (std::size_t i = 0; i < o.status.size(); ++i) {
    if (i < 10) EXPECT_NE(o.status[i], "ok") << i;  // the estimate's warm-up (or no navigation)
    if (o.status[i] != "ok") continue;
    ++ok;
    // Eötvös of an east-west line (docs/gravity.md): 2 w v cos(phi) + v^2 / (N + h), from differentiated
    // positions; the swell's h moves v^2 / (N + h) by 1e-7 of itself.
    const double expected_e =
        2.0 * omega * 4.0 * std::cos(kPi / 4.0) + 16.0 / ellipsoid_radii(45.0).prime_vertical;
    EXPECT_NEAR(o.columns[6][i], expected_e / kMgal, 1e-3) << i;
    // h, interpolated linearly from 1 Hz: off by up to dt^2/8 max|h''| = 0.06 m.
    EXPECT_NEAR(o.columns[3][i], std::sin(2.0 * kPi / 9.0 * o.columns[0][i]), 0.07) << i;
    EXPECT_EQ(o.columns[9][i], 0.0);  // --tide none
    // The anomaly; what is left of the swell's 5e4 mGal after the differentiator, the interpolation and the
    // filter's stop band is below 0.05 mGal.
    EXPECT_NEAR(o.columns[11][i], 12.0, 0.05) << i;
    EXPECT_GT(o.columns[12][i], 0.0);
    EXPECT_LT(o.columns[12][i], 0.5);
  }
  EXPECT_GE(ok, 1250u);
}

TEST_F(CliGravity, FindsTheNavigationLagAndAppliesTheTide) {
  const auto r = run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") +
                             " --accel-units mGal --nav-lag auto --nav-lag-max 5 --tide longman "
                             "--t0 2015-04-23T00:00:00Z");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("nav lag "), std::string::npos);
  const Output o = parse(r.out);
  double largest = 0.0;
  for (std::size_t i = 0; i < o.status.size(); ++i) {
    if (o.status[i] == "ok") largest = std::max(largest, std::abs(o.columns[9][i]));
  }
  EXPECT_GT(largest, 1e-3);
  EXPECT_LT(largest, 0.35);
  const auto no_t0 =
      run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") + " --tide longman");
  EXPECT_EQ(no_t0.exit_code, 2);
  EXPECT_NE(no_t0.err.find("--t0"), std::string::npos) << no_t0.err;
}

TEST_F(CliGravity, BadInputNamesTheFileAndLine) {
  test::write_file(dir_ / "nav_back.csv", "t,lat,lon,h\n0,45,10,0\n1,45,10,0\n1,45,10,0\n");
  auto r = run_accelid("gravity --nav " + path("nav_back.csv") + " " + path("est.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nav_back.csv:4"), std::string::npos) << r.err;
  test::write_file(dir_ / "nav_lat.csv", "t,lat,lon,h\n0,45,10,0\n1,95,10,0\n");
  r = run_accelid("gravity --nav " + path("nav_lat.csv") + " " + path("est.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nav_lat.csv:3"), std::string::npos) << r.err;
  test::write_file(dir_ / "nav_gap.csv", "t,lat,lon,h\n0,45,10,0\n1,,10,0\n");
  r = run_accelid("gravity --nav " + path("nav_gap.csv") + " " + path("est.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nav_gap.csv:3"), std::string::npos) << r.err;
  test::write_file(dir_ / "est_noaccel.csv", "t,alpha_p,status\n0,1,ok\n1,1,ok\n");
  r = run_accelid("gravity --nav " + path("nav.csv") + " " + path("est_noaccel.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("est_noaccel.csv:1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("accel"), std::string::npos) << r.err;
  r = run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") + " --filter boxcar:3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--filter"), std::string::npos) << r.err;
}

TEST_F(CliGravity, FollowWritesTheFilesRowsCausallyWithItsDelayStated) {
  const std::string args =
      "gravity --nav " + path("nav.csv") + " " + path("est.csv") + " --accel-units mGal --filter blackman:60";
  const auto file = run_accelid(args);
  const auto live = run_accelid(args + " --follow");
  ASSERT_EQ(file.exit_code, 0) << file.err;
  ASSERT_EQ(live.exit_code, 0) << live.err;
  // The delay: (n - 1) / 2 steps of 0.5 s = 30 s, in the header and the summary.
  EXPECT_EQ(live.out.rfind("# accelid gravity --follow:", 0), 0u) << live.out.substr(0, 200);
  EXPECT_NE(live.out.find("causal: each row written 30 s after its time"), std::string::npos)
      << live.out.substr(0, 400);
  EXPECT_NE(live.err.find("causal: each row written 30 s after its time"), std::string::npos) << live.err;
  // Row for row the zero-phase output (the library's GravityFollower test checks causality itself).
  const Output a = parse(file.out), b = parse(live.out);
  ASSERT_EQ(a.status, b.status);
  for (std::size_t c = 0; c < a.columns.size(); ++c) {
    for (std::size_t i = 0; i < a.status.size(); ++i) {
      if (std::isnan(a.columns[c][i])) {
        EXPECT_TRUE(std::isnan(b.columns[c][i])) << c << " " << i;
      } else {
        EXPECT_NEAR(b.columns[c][i], a.columns[c][i], 1e-9 * std::max(1.0, std::abs(a.columns[c][i])))
            << a.header[c] << " row " << i;
      }
    }
  }
  EXPECT_EQ(run_accelid(args + " --follow --nav-lag auto").exit_code, 2);
}

TEST_F(CliGravity, ATRefColumnSetsTheEstimatorDelay) {
  // The same estimate stamped 40 s late, with t_ref = t - 40 (as an LSQ estimate writes it): the rows are
  // reduced at t_ref, so the output is the original's, t included.
  std::istringstream in(test::read_file(dir_ / "est.csv"));
  std::string line, out = "t,alpha_p,accel,accel_std,status,t_ref\n";
  std::getline(in, line);
  while (std::getline(in, line)) {
    const auto comma = line.find(',');
    const double t = std::stod(line.substr(0, comma));
    std::ostringstream row;
    row.precision(15);
    row << t + 40.0 << line.substr(comma) << "," << t << "\n";
    out += row.str();
  }
  test::write_file(dir_ / "est_late.csv", out);
  const std::string tail = " --accel-units mGal --filter blackman:60";
  const auto base = run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") + tail);
  const auto late = run_accelid("gravity --nav " + path("nav.csv") + " " + path("est_late.csv") + tail);
  ASSERT_EQ(late.exit_code, 0) << late.err;
  EXPECT_NE(late.err.find("estimator delay 40 s (the median of t - t_ref"), std::string::npos) << late.err;
  const Output a = parse(base.out), b = parse(late.out);
  ASSERT_EQ(a.status, b.status);
  for (std::size_t i = 0; i < a.status.size(); ++i) {
    EXPECT_NEAR(b.columns[0][i], a.columns[0][i], 1e-9);
    if (a.status[i] == "ok") EXPECT_NEAR(b.columns[11][i], a.columns[11][i], 1e-9) << i;
  }
  // Given by hand it overrides the column; 0 reads the navigation at the late stamps.
  const auto zero = run_accelid("gravity --nav " + path("nav.csv") + " " + path("est_late.csv") + tail +
                                " --estimator-delay 0");
  ASSERT_EQ(zero.exit_code, 0) << zero.err;
  EXPECT_NE(zero.err.find("estimator delay 0 s (--estimator-delay"), std::string::npos) << zero.err;
  EXPECT_EQ(run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") + " --estimator-delay x")
                .exit_code,
            2);
}

TEST_F(CliGravity, AResponseTableGivesTheDelayAndTheResolutionTogether) {
  // A flat response: the -6 dB point of filter and estimator together is the filter's; the estimate has no
  // t_ref, so the delay is the table's step delay.
  test::write_file(dir_ / "flat.csv",
                   "# accelid response --method lsq: step delay (50 %) 12.5 s, rise (10-90 %) 20 s\n"
                   "frequency,magnitude,magnitude_db,phase_deg,group_delay\n0.001,1,0,0,0\n1,1,0,0,0\n");
  const auto r =
      run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") +
                  " --accel-units mGal --response " + path("flat.csv") + " -o " + path("with-response.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;  // an output file too: committed before the writer goes out of scope
  EXPECT_NE(r.err.find("estimator delay 12.5 s (the step delay of"), std::string::npos) << r.err;
  const auto own = r.err.find("the filter is -6 dB at "), together = r.err.find("(--response) -6 dB at ");
  ASSERT_NE(own, std::string::npos);
  ASSERT_NE(together, std::string::npos) << r.err;
  const double f_own = std::stod(r.err.substr(own + 23)), f_together = std::stod(r.err.substr(together + 22));
  EXPECT_NEAR(f_together, f_own, 1e-6 * f_own);
  // A table that states the mean delay (centroid) gives it: the row refers to its response's centroid.
  test::write_file(
      dir_ / "skewed.csv",
      "# accelid response --method kalman: step delay (50 %) 12.5 s, mean delay (centroid) 17.5 s, "
      "rise (10-90 %) 40 s\n"
      "frequency,magnitude,magnitude_db,phase_deg,group_delay\n0.001,1,0,0,0\n1,1,0,0,0\n");
  const auto skewed = run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") +
                                  " --accel-units mGal --response " + path("skewed.csv"));
  ASSERT_EQ(skewed.exit_code, 0) << skewed.err;
  EXPECT_NE(skewed.err.find("estimator delay 17.5 s (the mean delay (centroid) of"), std::string::npos)
      << skewed.err;
  test::write_file(dir_ / "not_response.csv", "frequency,magnitude\n0.001,1\n");
  EXPECT_EQ(run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") + " --response " +
                        path("not_response.csv"))
                .exit_code,
            1);
}

TEST_F(CliGravity, ResolutionChoosesTheFilterLength) {
  // 4 m/s: 480 m of half-wavelength resolution is a 240 s filter.
  const auto r = run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") +
                             " --accel-units mGal --resolution 480");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("half-wavelength resolution 480 m"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("481 taps at 0.5 s"), std::string::npos) << r.err;
  EXPECT_EQ(run_accelid("gravity --nav " + path("nav.csv") + " " + path("est.csv") +
                        " --resolution 480 --filter blackman:100")
                .exit_code,
            2);
}

TEST(CliResponse, PlotWritesTheFigureItsDataAndScript) {
  const auto dir = test::temp_dir() / "response_plot";
  std::filesystem::remove_all(dir);
  const auto r =
      run_accelid("response --method lsq --runs 1 --after 300 --frequencies 20 --plot " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string script = test::read_file(dir / "lsq_response.gp");
  for (const char* column : {"magnitude_db", "phase_deg", "group_delay"})
    EXPECT_NE(script.find(column), std::string::npos) << column;
  EXPECT_EQ(test::count_lines(test::read_file(dir / "lsq_response.csv")), 1u + 20u);
  // Drawn when gnuplot runs; otherwise the warning says so and the script stays for later.
  if (std::filesystem::exists(dir / "lsq_response.png")) {
    EXPECT_TRUE(std::filesystem::exists(dir / "lsq_response.svg"));
    EXPECT_NE(r.err.find("wrote"), std::string::npos) << r.err;
  } else {
    EXPECT_NE(r.err.find("warning: response figure"), std::string::npos) << r.err;
  }
}

TEST(CliResponse, WritesTheFrequencyAndStepTablesAndRefusesOtherMethodsFlags) {
  auto r = run_accelid("response --method lsq --runs 1 --after 300 --frequencies 20");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("# accelid response --method lsq: step delay (50 %) ", 0), 0u)
      << r.out.substr(0, 200);
  EXPECT_NE(r.out.find("\nfrequency,magnitude,magnitude_db,phase_deg,group_delay\n"), std::string::npos);
  EXPECT_EQ(test::count_lines(r.out), 1u + 1u + 20u);
  EXPECT_NE(r.err.find("-6 dB at"), std::string::npos) << r.err;
  r = run_accelid("response --method lsq --runs 1 --after 300 --table step");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\nt,response\n"), std::string::npos);
  r = run_accelid("response --method lsq --memory-periods 3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--method adaptive"), std::string::npos) << r.err;
  for (const char* sub : {"gravity", "response"})
    EXPECT_EQ(run_accelid(std::string(sub) + " --version").exit_code, 0);
}

}  // namespace
}  // namespace accelid
