// accelid gravity: an estimate's `accel` joined to a navigation file and reduced to gravity and its free-air
// anomaly along the track (gravity/reduction.hpp; docs/gravity.md has the conventions and formulas).
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <optional>

#include "accelid/gravity/gravity_settings.hpp"
#include "accelid/gravity/normal_gravity.hpp"
#include "accelid/gravity/reduction.hpp"
#include "accelid/gravity/survey_table.hpp"
#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/model/acceleration.hpp"
#include "cli_common.hpp"

namespace accelid::cli {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct GravityFlags {
  std::string input, nav, output = "-";
  std::string nav_lag = "0";
  double nav_lag_max = 60.0;
  std::string accel_units = "m/s2";
  GravitySettings settings;  // --filter, --resolution, --tide, --t0, --diff-degree, --diff-half-width
  std::string estimator_delay = "auto";
  bool follow = false;
  std::string response;  // an `accelid response` CSV: the estimator's part of the resolution
};

void warn(const std::string& text) { std::cerr << "accelid: warning: " << text << "\n"; }

NavTrack read_nav(const std::string& path) {
  InputFile file(path);
  CsvReader reader(file.stream(), file.name());
  return read_nav_table(reader, warn);
}

EstimateRows read_estimate(const std::string& path, double unit) {
  InputFile file(path);
  CsvReader reader(file.stream(), file.name());
  return read_estimate_rows(reader, unit, warn);
}

EstimatorResponseTable read_response(const std::string& path) {
  EstimatorResponseTable r{path, {}, {}, kNaN, kNaN};
  if (path.empty()) return r;
  {
    InputFile file(path);
    std::string first;
    std::getline(file.stream(), first);
    r.step_delay = response_step_delay(first, path);
    r.mean_delay = response_mean_delay(first);
  }
  InputFile file(path);
  CsvReader reader(file.stream(), file.name());
  read_response_rows(reader, r);
  return r;
}

/// The navigation lag: a number, or auto (on the rows' reference times t - delay).
double nav_lag(const GravityFlags& f, const NavTrack& nav, const GravityOptions& o, const EstimateRows& est) {
  const std::optional<double> lag = seconds_or_auto(f.nav_lag, "--nav-lag");
  return lag ? *lag : nav_lag_from_data(nav, o, est, f.nav_lag_max);
}

/// --follow: the estimate is read row by row and each output row written (and flushed) as soon as the
/// filter's window after it has arrived (FollowingReduction).
void run_follow(const GravityFlags& f) {
  if (f.nav_lag == "auto") {
    throw CliError(kExitUsage, "--follow: --nav-lag auto needs the whole record; give --nav-lag S");
  }
  GravityOptions o = gravity_options(f.settings);
  const double unit = metres_per_second2_per_unit(parse_accel_unit(f.accel_units, "--accel-units"));
  const NavTrack nav = read_nav(f.nav);
  require_nav_rows(nav, o, f.nav);
  apply_resolution(f.settings, nav, o);
  o.nav_lag = nav_lag(f, nav, o, EstimateRows{});
  EstimatorResponseTable response = read_response(f.response);
  InputFile file(f.input);
  CsvReader reader(file.stream(), file.name());
  EstimateRowStream rows(reader, unit);
  OutputFile out = open_output(f.output, /*in_place=*/true);  // rows visible as they are written
  const std::optional<double> given_delay = seconds_or_auto(f.estimator_delay, "--estimator-delay");
  std::optional<CsvWriter> w;
  const auto start = [&](const std::string& resolution) {
    std::fputs(("# accelid gravity --follow: values in mGal; " + resolution + "\n").c_str(), out.get());
    w.emplace(out.get());
    w->write_header(gravity_output_columns());
    w->flush();
  };
  const auto write = [&](const GravityRow& row, const std::string& word) {
    write_gravity_row(*w, row, word);
    w->flush();
  };
  FollowingReduction reduction(nav, o, given_delay, rows.has_t_ref(), std::move(response), f.input, start,
                               write);
  EstimateRow r;
  while (rows.next(r)) {
    try {
      reduction.push(r);
    } catch (const std::invalid_argument& e) { throw CsvError(file.name(), reader.line(), e.what()); }
  }
  warn_if_unterminated(reader, warn);
  try {
    if (!reduction.finish()) throw CsvError(file.name(), reader.line(), "fewer than 2 data rows");
  } catch (const std::invalid_argument& e) { throw CsvError(file.name(), reader.line(), e.what()); }
  w->flush();
  w.reset();  // before the file closes
  out.commit();
  std::cerr << "accelid: gravity: "
            << gravity_summary(reduction.counts(), reduction.rows(), reduction.resolution()) << "\n";
}

void run_gravity(const GravityFlags& f) {
  refuse_output_over_input(f.output, {f.input, f.nav, f.response});
  if (f.follow) return run_follow(f);
  GravityOptions o = gravity_options(f.settings);
  const double unit = metres_per_second2_per_unit(parse_accel_unit(f.accel_units, "--accel-units"));
  const NavTrack nav = read_nav(f.nav);
  require_nav_rows(nav, o, f.nav);
  apply_resolution(f.settings, nav, o);
  const EstimateRows est = read_estimate(f.input, unit);
  const EstimatorResponseTable response = read_response(f.response);
  std::string delay_source;
  std::tie(o.estimator_delay, delay_source) =
      estimator_delay(seconds_or_auto(f.estimator_delay, "--estimator-delay"), est, response);
  o.nav_lag = nav_lag(f, nav, o, est);
  const GravityResult r = reduce_gravity(est.t, est.accel, est.accel_std, est.ok, nav, o);
  const std::string resolution = resolution_text({r.taps, r.dt, r.median_speed, r.filter_length, r.cutoff_hz,
                                                  "zero-phase", combined_cutoff(response, o.filter, r.dt)},
                                                 o.filter, o, delay_source);
  OutputFile out = open_output(f.output);
  std::fputs(("# accelid gravity: values in mGal; " + resolution + "\n").c_str(), out.get());
  CsvWriter w(out.get());
  w.write_header(gravity_output_columns());
  std::map<std::string, std::size_t> counts;
  write_gravity_rows(w, r, est, counts);
  w.flush();
  out.commit();
  std::cerr << "accelid: gravity: " << gravity_summary(counts, est.t.size(), resolution) << "\n";
}

}  // namespace

void add_gravity_command(CLI::App& app) {
  auto f = std::make_shared<GravityFlags>();
  CLI::App* cmd = app.add_subcommand(
      "gravity",
      "Gravity and its free-air anomaly along a survey line: an estimate's accel + a navigation file");
  cmd->add_option("input", f->input, "Estimate CSV with t, accel (and accel_std, status)")->required();
  cmd->add_option("--nav", f->nav,
                  "Navigation CSV: t, lat, lon (degrees), h (ellipsoidal, m) [, v_north, v_east]")
      ->required();
  cmd->add_option("-o,--output", f->output, "Output CSV ('-' = stdout)")->capture_default_str();
  cmd->add_option("--nav-lag", f->nav_lag,
                  "auto | S: the navigation is read at t + S (auto: by cross-correlation of accel with h'')")
      ->capture_default_str();
  cmd->add_option("--nav-lag-max", f->nav_lag_max, "auto: search +-this many seconds")->capture_default_str();
  cmd->add_option("--accel-units", f->accel_units, "Units of the estimate's accel and accel_std")
      ->capture_default_str()
      ->check(CLI::IsMember({"m/s2", "m/s^2", "mGal", "ug", "micro-g", "g"}));
  auto* filter = cmd->add_option("--filter", f->settings.filter,
                                 "blackman:S | gaussian:S | none (S = length, s; zero-phase, causal with "
                                 "--follow)")
                     ->capture_default_str();
  cmd->add_option(
         "--resolution", f->settings.resolution,
         "Half-wavelength resolution, m: the Blackman filter of length 2 x this / the track's median "
         "speed (instead of --filter)")
      ->excludes(filter);
  cmd->add_option("--estimator-delay", f->estimator_delay,
                  "auto | S: the estimate's row at t is reduced at t - S (auto: t - t_ref when the estimate "
                  "has t_ref, as lsq writes; else 0)")
      ->capture_default_str();
  cmd->add_option(
      "--response", f->response,
      "An `accelid response` CSV of the estimator: the header adds the -6 dB point of estimator and "
      "filter together; --estimator-delay auto takes its step delay when the estimate has no t_ref");
  cmd->add_flag("--follow", f->follow,
                "Live data: read the estimate row by row (e.g. a pipe) and write each row once the filter's "
                "window after it is in (the filter's delay, stated in the header); needs --nav-lag S");
  cmd->add_option("--tide", f->settings.tide, "none | longman (Longman 1959; needs --t0)")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "longman"}));
  cmd->add_option("--t0", f->settings.t0, "UTC time of t = 0: Unix seconds or YYYY-MM-DDTHH:MM:SS[.fff][Z]");
  cmd->add_option("--diff-degree", f->settings.diff_degree,
                  "Differentiator's polynomial degree (exact up to it)")
      ->capture_default_str();
  cmd->add_option("--diff-half-width", f->settings.diff_half_width,
                  "Differentiator's half window m (2m+1 nav samples)")
      ->capture_default_str();
  cmd->callback([f] { run_gravity(*f); });
}

}  // namespace accelid::cli
