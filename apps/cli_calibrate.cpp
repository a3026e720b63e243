// accelid calibrate: scale factor and bias of the acceleration model from a multi-position record
// (calibrate/calibration.hpp has the procedure; formats/calibration_json.hpp the file).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "accelid/calibrate/calibration.hpp"
#include "accelid/formats/calibration_json.hpp"
#include "accelid/formats/calibration_report.hpp"
#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"
#include "cli_common.hpp"

namespace accelid::cli {
namespace {

struct CalibrateFlags {
  std::string input;
  std::string output = "-";
  std::string method = "kalman";
  std::optional<double> omega0, xi, dt, sigma, g;
  std::string equilibrium = "stable";
  std::string units = "arcsec";
  std::string accel_units = "m/s2";
  std::string accel_model = "linear";
  bool second_order = false;
  double settle = 0.0, min_periods = 1.0, false_alarm = 0.01;
  std::string time_col = "t", signal_col = "alpha", known_col = "accel_known";
};

std::vector<CalibrationSample> read_rows(const CalibrateFlags& f) {
  InputFile file(f.input);  // a directory or a missing file: exit 3 naming it (not a libstdc++ message)
  CsvReader reader(file.stream(), file.name());
  reader.select({reader.require_column(f.time_col), reader.require_column(f.signal_col),
                 reader.require_column(f.known_col)});
  std::vector<CalibrationSample> rows;
  while (reader.read_row()) {
    rows.push_back(
        {.t = reader.value(0), .alpha = reader.value(1), .known = reader.value(2), .line = reader.line()});
  }
  if (reader.last_line_unterminated()) {
    std::cerr << "accelid: warning: " << f.input << ":" << reader.line()
              << ": the last line has no line end; it was read as a complete row\n";
  }
  if (rows.empty()) throw CsvError(f.input, reader.line(), "no data rows after the header");
  return rows;
}

CalibrationOptions options_from(const CalibrateFlags& f) {
  if (!f.omega0 || !f.xi) {
    throw CliError(kExitUsage, "calibrate needs --omega0 and --xi (the element's w0, rad/s, and xi, 1/s)");
  }
  CalibrationOptions o;
  o.method = parse_calibration_method(f.method, "--method");
  o.omega0 = *f.omega0;
  o.xi = *f.xi;
  o.dt = f.dt.value_or(kNaN);
  o.equilibrium = parse_equilibrium(f.equilibrium, "--equilibrium");
  o.signal_units = parse_angle_unit(f.units, "--units");
  o.sigma = f.sigma.value_or(kNaN);
  o.settle = f.settle;
  o.min_periods = f.min_periods;
  o.model = parse_accel_model(f.accel_model, "--accel-model");
  o.units = parse_accel_unit(f.accel_units, "--accel-units");
  o.g = f.g.value_or(kStandardGravity);
  if (f.g && o.model != AccelModelKind::kPendulum)
    throw CliError(kExitUsage, "--accel-g is for --accel-model pendulum");
  o.second_order = f.second_order;
  if (o.second_order && o.model != AccelModelKind::kLinear) {
    throw CliError(kExitUsage, "--second-order is for --accel-model linear");
  }
  o.false_alarm = f.false_alarm;
  o.validate();
  return o;
}

void run_calibrate(const CalibrateFlags& f) {
  refuse_output_over_input(f.output, {f.input});
  const CalibrationOptions o = options_from(f);
  const std::vector<CalibrationSample> rows = read_rows(f);
  CalibrationResult result;
  try {
    result = calibrate(rows, o);
  } catch (const CalibrationError& e) { throw CliError(kExitBadInput, f.input + ": " + e.what()); }
  std::cerr << calibration_summary(result, o);
  const std::string text = calibration_to_json(result, o, f.input);
  write_file_atomically(f.output, text);
  if (result.status != "ok") throw CliError(kExitBadInput, calibration_failure(result, f.input));
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto f = std::make_shared<CalibrateFlags>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Fit the acceleration model's scale factor and bias from a multi-position calibration CSV");
  cmd->add_option("input", f->input, "Calibration CSV: t, alpha and the known input of each row")->required();
  cmd->add_option("-o,--output", f->output, "Calibration JSON ('-' = stdout)")->capture_default_str();
  cmd->add_option("--method", f->method, "Per-position estimator: kalman | lsq | adaptive")
      ->capture_default_str()
      ->check(CLI::IsMember({"kalman", "lsq", "adaptive"}));
  cmd->add_option("--omega0", f->omega0, "w0 of the element, rad/s (adaptive: first guess)");
  cmd->add_option("--xi", f->xi, "Damping xi, 1/s (adaptive: first guess)");
  cmd->add_option("--dt", f->dt, "Sampling interval, s (default: the first time step)");
  cmd->add_option("--sigma", f->sigma,
                  "Sensor noise std, signal units (default: 1 arcsec; adaptive: estimated)");
  cmd->add_option("--equilibrium", f->equilibrium, "stable | unstable")
      ->capture_default_str()
      ->check(CLI::IsMember({"stable", "unstable"}));
  cmd->add_option("--units", f->units, "Units of the signal: rad | deg | arcsec")
      ->capture_default_str()
      ->check(CLI::IsMember({"rad", "deg", "arcsec"}));
  cmd->add_option("--accel-units", f->accel_units, "Units of the known input: m/s2 | mGal | ug | g")
      ->capture_default_str()
      ->check(CLI::IsMember({"m/s2", "mGal", "ug", "g"}));
  cmd->add_option("--accel-model", f->accel_model, "linear | pendulum")
      ->capture_default_str()
      ->check(CLI::IsMember({"linear", "pendulum"}));
  cmd->add_option("--accel-g", f->g, "Pendulum model's g, m/s2 (default 9.80665)");
  cmd->add_flag("--second-order", f->second_order,
                "Linear model: fit K2 too (alpha_P - bias = K a + K2 a^2)");
  cmd->add_option("--known-col", f->known_col, "Column of the known input")->capture_default_str();
  cmd->add_option("--time-col", f->time_col, "Name of the time column")->capture_default_str();
  cmd->add_option("--signal-col", f->signal_col, "Name of the signal column")->capture_default_str();
  cmd->add_option("--settle", f->settle, "Seconds skipped at the start of each position")
      ->capture_default_str();
  cmd->add_option("--min-periods", f->min_periods, "Damped periods a position needs after --settle")
      ->capture_default_str();
  cmd->add_option("--false-alarm", f->false_alarm,
                  "False-alarm probability per calibration of the position flags and of the chi2 test")
      ->capture_default_str();
  cmd->callback([f] { run_calibrate(*f); });
}

}  // namespace accelid::cli
