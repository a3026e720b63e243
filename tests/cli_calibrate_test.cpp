// `accelid calibrate` and `accelid estimate --accel...` end to end (the commands a user runs, their defaults).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>

#include "accelid/formats/calibration_json.hpp"
#include "accelid/io/csv_reader.hpp"
#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

constexpr double kG = 9.80665;

/// The 8-position record of calibration_test.cpp as a scenario file (60 s positions, w0 = 1 rad/s).
std::string calibration_toml(const std::string& extra = "") {
  std::ostringstream t;
  t.precision(17);
  t << "omega0 = 1.0\nxi = 0.05\nassumed_omega0 = 1.0\nassumed_xi = 0.05\namplitude_deg = 0.05\n"
    << "duration = 479.9\naccel_model = \"linear\"\naccel_units = \"m/s2\"\naccel_scale = 100.0\naccel_bias "
       "= 50.0\n"
    << "position_duration = 60.0\naccel_positions = [";
  for (int k = 0; k < 8; ++k) t << (k ? ", " : "") << kG * std::cos(k * std::numbers::pi / 4.0);
  t << "]\n" << extra;
  return t.str();
}

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};

Table parse_csv(const std::string& text) {
  Table t;
  std::istringstream in(text);
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream s(l);
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (!l.empty() && l.back() == ',') cells.emplace_back();
    return cells;
  };
  std::getline(in, line);
  t.header = split(line);
  while (std::getline(in, line)) t.rows.push_back(split(line));
  return t;
}

class CliCalibrate : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = temp_dir() / "calibrate";
    std::filesystem::create_directories(dir_);
    write_file(dir_ / "cal.toml", calibration_toml());
    const auto sim = run_accelid("simulate --scenario " + (dir_ / "cal.toml").string() + " --seed 5 -o " +
                                 (dir_ / "cal.csv").string());
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    const auto cal = run_accelid("calibrate --omega0 1 --xi 0.05 --known-col accel_true --accel-units m/s2 " +
                                 (dir_ / "cal.csv").string() + " -o " + (dir_ / "cal.json").string());
    ASSERT_EQ(cal.exit_code, 0) << cal.err;
    calibrate_err_ = cal.err;
  }
  static std::string path(const char* name) { return (dir_ / name).string(); }
  static inline std::filesystem::path dir_;
  static inline std::string calibrate_err_;
};

TEST_F(CliCalibrate, FitsTheScenariosScaleFactorAndBias) {
  const AccelerationModel m = load_calibration_json(path("cal.json"));
  EXPECT_LE(std::abs(m.scale_factor - 100.0), 3.0 * std::sqrt(m.covariance(1, 1)));
  EXPECT_LE(std::abs(m.bias - 50.0), 3.0 * std::sqrt(m.covariance(0, 0)));
  EXPECT_NE(calibrate_err_.find("status: ok"), std::string::npos) << calibrate_err_;
  const std::string json = read_file(path("cal.json"));
  for (const char* field :
       {"\"format\": \"accelid-acceleration-calibration\"", "\"version\": 1", "\"scale_factor_std\"",
        "\"bias_std\"", "\"covariance\"", "\"positions\"", "\"normalised_residual\""}) {
    EXPECT_NE(json.find(field), std::string::npos) << field;
  }
}

TEST_F(CliCalibrate, EstimateWritesAccelColumnsForEveryMethod) {
  // A constant 3 m/s2 through the calibrated model (the positions list emptied).
  const auto sim = run_accelid("simulate --scenario " + path("cal.toml") +
                               " --set accel_positions= --set accel=3 --set duration=120 --seed 9 -o " +
                               path("const.csv"));
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const AccelerationModel m = load_calibration_json(path("cal.json"));
  for (const std::string method : {"kalman", "lsq", "adaptive"}) {
    const auto r = run_accelid("estimate --method " + method + " --omega0 1 --xi 0.05 --accel " +
                               path("cal.json") + " " + path("const.csv"));
    ASSERT_EQ(r.exit_code, 0) << method << ": " << r.err;
    const Table t = parse_csv(r.out);
    ASSERT_GE(t.header.size(), 3u);
    EXPECT_EQ(t.header[t.header.size() - 3], "accel") << method;
    EXPECT_EQ(t.header[t.header.size() - 2], "accel_std") << method;
    EXPECT_EQ(t.header.back(), "status");
    const auto& last = t.rows.back();
    const double accel = std::stod(last[t.column("accel")]);
    const double accel_std = std::stod(last[t.column("accel_std")]);
    EXPECT_LE(std::abs(accel - 3.0), 4.0 * accel_std) << method;
    // The columns are the model's convert() of the row's alpha_p, alpha_p_std, to the last bit.
    const AccelEstimate e =
        m.convert(std::stod(last[t.column("alpha_p")]), std::stod(last[t.column("alpha_p_std")]));
    EXPECT_EQ(accel, e.accel) << method;
    EXPECT_EQ(accel_std, e.accel_std) << method;
  }
  // Numbers instead of a file: linear, no covariance.
  const auto n = run_accelid(
      "estimate --method kalman --omega0 1 --xi 0.05 --accel-scale 100 --accel-bias 50 "
      "--accel-units m/s2 " +
      path("const.csv"));
  ASSERT_EQ(n.exit_code, 0) << n.err;
  const Table t = parse_csv(n.out);
  const auto& last = t.rows.back();
  EXPECT_EQ(std::stod(last[t.column("accel")]), (std::stod(last[t.column("alpha_p")]) - 50.0) / 100.0);
  EXPECT_EQ(std::stod(last[t.column("accel_std")]), std::stod(last[t.column("alpha_p_std")]) / 100.0);
  // Binary output has the same columns.
  const auto b = run_accelid("estimate --method kalman --omega0 1 --xi 0.05 --accel " + path("cal.json") +
                             " " + path("const.csv") + " --output-format f64");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(b.out.size(), t.rows.size() * t.header.size() * sizeof(double));
}

TEST_F(CliCalibrate, MislabelledPositionIsFlaggedAndTheFileRefused) {
  // Position 3 (lines 1202-1801) labelled 1 % of full scale too high: rewrite its accel_true cells.
  std::string text = read_file(path("cal.csv"));
  std::istringstream in(text);
  std::ostringstream out;
  std::string line;
  std::size_t n = 0;
  std::getline(in, line);
  out << line << '\n';
  const auto header = parse_csv(line + "\n").header;
  std::size_t known = 0;
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == "accel_true") known = i;
  while (std::getline(in, line)) {
    ++n;
    if (n > 1200 && n <= 1800) {
      const auto cells = parse_csv(line + "\n").header;
      std::string rebuilt;
      for (std::size_t i = 0; i < cells.size(); ++i) {
        std::ostringstream c;
        c.precision(17);
        if (i == known)
          c << std::stod(cells[i]) + 0.01 * kG;
        else
          c << cells[i];
        rebuilt += (i ? "," : "") + c.str();
      }
      line = rebuilt;
    }
    out << line << '\n';
  }
  write_file(dir_ / "bad.csv", out.str());
  const auto r = run_accelid("calibrate --omega0 1 --xi 0.05 --known-col accel_true " + path("bad.csv") +
                             " -o " + path("bad.json"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("position(s) 3 (lines 1202-1801)"), std::string::npos) << r.err;
  const auto e =
      run_accelid("estimate --omega0 1 --xi 0.05 --accel " + path("bad.json") + " " + path("cal.csv"));
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_NE(e.err.find("field 'status'"), std::string::npos) << e.err;
}

TEST_F(CliCalibrate, BadCalibrationFilesAndOptions) {
  const std::string base = "estimate --omega0 1 --xi 0.05 " + path("cal.csv") + " ";
  auto expect = [&](const std::string& args, int code, const std::string& text) {
    const auto r = run_accelid(base + args);
    EXPECT_EQ(r.exit_code, code) << args << ": " << r.err;
    EXPECT_NE(r.err.find(text), std::string::npos) << args << ": " << r.err;
  };
  expect("--accel " + path("missing.json"), 3, "cannot read");
  std::string json = read_file(path("cal.json"));
  write_file(dir_ / "v2.json", std::string(json).replace(json.find("\"version\": 1"), 12, "\"version\": 2"));
  expect("--accel " + path("v2.json"), 1, "field 'version'");
  write_file(dir_ / "cut.json", json.substr(0, json.size() / 3));
  expect("--accel " + path("cut.json"), 1, "not valid JSON");
  expect("--accel " + path("cal.json") + " --accel-units mGal", 2, "field 'units'");
  expect("--accel " + path("cal.json") + " --units rad", 2, "field 'signal_units'");
  expect("--accel " + path("cal.json") + " --accel-scale 3", 2, "do not combine");
  expect("--accel-model linear", 2, "--accel-scale");
  expect("--accel-scale 0", 2, "--accel-scale = 0");
  expect("--accel-units ug", 2, "--accel-units needs");
  const auto c = run_accelid(
      "calibrate --omega0 1 --xi 0.05 --known-col accel_true --second-order --accel-model "
      "pendulum " +
      path("cal.csv"));
  EXPECT_EQ(c.exit_code, 2) << c.err;
  const auto k = run_accelid("calibrate --omega0 1 --xi 0.05 " + path("cal.csv"));
  EXPECT_EQ(k.exit_code, 1) << k.err;
  EXPECT_NE(k.err.find("no column named 'accel_known'"), std::string::npos) << k.err;
}

TEST_F(CliCalibrate, PendulumOutsideItsRangeLeavesAccelEmptyAndWarns) {
  // bias 50" + K = 1e-3 "/rad: every alpha_P (~hundreds of ") is far beyond 90 deg of the model.
  const auto r =
      run_accelid("estimate --method kalman --omega0 1 --xi 0.05 --accel-model pendulum --accel-scale 1e-3 " +
                  path("cal.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("outside the pendulum acceleration model's range"), std::string::npos) << r.err;
  const Table t = parse_csv(r.out);
  EXPECT_EQ(t.rows.back()[t.column("accel")], "");
}

}  // namespace
}  // namespace accelid::test
