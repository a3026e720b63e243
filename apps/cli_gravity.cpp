// accelid gravity: an estimate's `accel` joined to a navigation file and reduced to gravity and its free-air
// anomaly along the track (gravity/reduction.hpp; docs/gravity.md has the conventions and formulas).
#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include "accelid/gravity/normal_gravity.hpp"
#include "accelid/gravity/reduction.hpp"
#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/model/acceleration.hpp"
#include "cli_common.hpp"
#include "input_stream.hpp"

namespace accelid::cli {
namespace {

struct GravityFlags {
  std::string input, nav, output = "-";
  std::string nav_lag = "0";
  double nav_lag_max = 60.0;
  std::string accel_units = "m/s2";
  std::string filter = "blackman:240";
  std::string tide = "none";
  std::string t0;
  int diff_degree = DifferentiatorOptions{}.degree;
  int diff_half_width = DifferentiatorOptions{}.half_width;
};

void warn_unterminated(const CsvReader& reader) {
  if (reader.last_line_unterminated()) {
    std::cerr << "accelid: warning: " << reader.source() << ":" << reader.line()
              << ": the last line has no line end; it was read as a complete row\n";
  }
}

/// The navigation, each row checked where it is read so that an error names its line.
NavTrack read_nav(const std::string& path) {
  InputFile file(path);
  CsvReader reader(file.stream(), file.name());
  const int vn = reader.find_column("v_north"), ve = reader.find_column("v_east");
  if ((vn < 0) != (ve < 0)) {
    throw CsvError(file.name(), 1,
                   "give both v_north and v_east (m/s), or neither (they are then differentiated)");
  }
  std::vector<int> columns{reader.require_column("t"), reader.require_column("lat"),
                           reader.require_column("lon"), reader.require_column("h")};
  if (vn >= 0) columns.push_back(vn), columns.push_back(ve);
  reader.select(columns);
  NavTrack nav;
  const char* names[] = {"t", "lat", "lon", "h", "v_north", "v_east"};
  while (reader.read_row()) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (!std::isfinite(reader.value(c))) {
        throw CsvError(file.name(), reader.line(),
                       std::string(names[c]) +
                           " is empty or not finite (the navigation must be complete: remove "
                           "the row to interpolate across it)");
      }
    }
    const double t = reader.value(0), lat = reader.value(1);
    if (std::abs(lat) > 90.0)
      throw CsvError(file.name(), reader.line(), "lat " + format_number(lat) + " is not in [-90, 90]");
    if (!nav.t.empty() && !(t > nav.t.back())) {
      throw CsvError(
          file.name(), reader.line(),
          "t " + format_number(t) + " does not increase (previous " + format_number(nav.t.back()) + ")");
    }
    nav.t.push_back(t), nav.lat.push_back(lat), nav.lon.push_back(reader.value(2)),
        nav.h.push_back(reader.value(3));
    if (vn >= 0) nav.v_north.push_back(reader.value(4)), nav.v_east.push_back(reader.value(5));
  }
  warn_unterminated(reader);
  if (nav.t.empty()) throw CsvError(file.name(), reader.line(), "no data rows after the header");
  return nav;
}

struct EstimateRows {
  std::vector<double> t, accel, accel_std;
  std::vector<char> ok;
  std::vector<std::string> status;  // the estimate's own word per row ("ok" when it has no status column)
};

EstimateRows read_estimate(const std::string& path, double unit) {
  InputFile file(path);
  CsvReader reader(file.stream(), file.name());
  const int time = reader.require_column("t"), accel = reader.find_column("accel");
  if (accel < 0) {
    throw CsvError(
        file.name(), 1,
        "no column 'accel': estimate with an acceleration model (accelid estimate --accel cal.json or "
        "--accel-scale K ...)");
  }
  const int std_col = reader.find_column("accel_std"), status = reader.find_column("status");
  std::vector<int> columns{time, accel};
  if (std_col >= 0) columns.push_back(std_col);
  reader.select(columns);
  reader.select_text(status);
  EstimateRows rows;
  while (reader.read_row()) {
    const double t = reader.value(0);
    if (!std::isfinite(t)) throw CsvError(file.name(), reader.line(), "t is empty or not finite");
    if (!rows.t.empty() && !(t > rows.t.back())) {
      throw CsvError(
          file.name(), reader.line(),
          "t " + format_number(t) + " does not increase (previous " + format_number(rows.t.back()) + ")");
    }
    rows.t.push_back(t);
    rows.accel.push_back(reader.value(1) * unit);
    if (std_col >= 0) rows.accel_std.push_back(reader.value(2) * unit);
    rows.status.push_back(status >= 0 ? reader.text() : std::string("ok"));
    rows.ok.push_back(rows.status.back() == "ok" && std::isfinite(rows.accel.back()) ? 1 : 0);
  }
  warn_unterminated(reader);
  if (rows.t.size() < 2) throw CsvError(file.name(), reader.line(), "fewer than 2 data rows");
  return rows;
}

/// Unix seconds, or an ISO 8601 UTC time "YYYY-MM-DDTHH:MM:SS[.fff][Z]".
double parse_t0(const std::string& text) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error == std::errc() && end == text.data() + text.size() && std::isfinite(value)) return value;
  std::tm tm{};
  int year = 0, month = 0, day = 0, hour = 0, minute = 0;
  double second = 0.0;
  char tail[8] = {0};
  const int got = std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%lf%7s", &year, &month, &day, &hour, &minute,
                              &second, tail);
  if (got < 6 || (got == 7 && std::string(tail) != "Z") || month < 1 || month > 12 || day < 1 || day > 31 ||
      hour > 23 || minute > 59 || second < 0.0 || second >= 61.0) {
    throw CliError(
        kExitUsage,
        "--t0 '" + text + "': give the UTC time of t = 0 as Unix seconds or YYYY-MM-DDTHH:MM:SS[.fff][Z]");
  }
  tm.tm_year = year - 1900, tm.tm_mon = month - 1, tm.tm_mday = day, tm.tm_hour = hour, tm.tm_min = minute;
  return static_cast<double>(timegm(&tm)) + second;
}

std::string status_word(GravityStatus s, const std::string& estimate_status) {
  switch (s) {
    case GravityStatus::kOk: return "ok";
    case GravityStatus::kEstimate: return estimate_status == "ok" ? "no_accel" : estimate_status;
    case GravityStatus::kNoNav: return "no_nav";
    case GravityStatus::kEdge: return "edge";
  }
  return "ok";
}

std::string resolution_text(const GravityResult& r, const SurveyFilter& filter, double lag) {
  std::ostringstream s;
  s.precision(4);
  s << "filter " << to_string(filter) << " (" << r.taps << " taps at " << r.dt << " s, zero-phase)";
  if (filter.kind != SurveyFilter::Kind::kNone) {
    s << ", median speed " << r.median_speed << " m/s, half-wavelength resolution " << r.half_wavelength
      << " m (filter length x median speed / 2; the filter is -6 dB at " << r.cutoff_hz << " Hz, "
      << r.median_speed / (2.0 * r.cutoff_hz) << " m)";
  }
  s << ", nav lag " << lag << " s";
  return s.str();
}

void run_gravity(const GravityFlags& f) {
  refuse_output_over_input(f.output, {f.input, f.nav});
  GravityOptions o;
  o.filter = parse_survey_filter(f.filter, "--filter");
  o.differentiator = {.degree = f.diff_degree, .half_width = f.diff_half_width};
  o.tide = f.tide == "longman" ? TideModel::kLongman : TideModel::kNone;
  if (o.tide == TideModel::kLongman) {
    if (f.t0.empty()) throw CliError(kExitUsage, "--tide longman needs --t0 (the UTC time of t = 0)");
    o.t0_unix = parse_t0(f.t0);
  } else if (!f.t0.empty()) {
    o.t0_unix = parse_t0(f.t0);
  }
  try {
    o.differentiator.validate();
  } catch (const std::invalid_argument& e) {
    throw CliError(kExitUsage, std::string("--diff-degree/--diff-half-width: ") + e.what());
  }
  const double unit = metres_per_second2_per_unit(parse_accel_unit(f.accel_units, "--accel-units"));
  const NavTrack nav = read_nav(f.nav);
  const std::size_t needed = 2 * static_cast<std::size_t>(o.differentiator.half_width) + 1;
  if (nav.t.size() < needed) {
    throw CliError(kExitBadInput,
                   f.nav + ": " + std::to_string(nav.t.size()) +
                       " rows; the differentiator (--diff-half-width) needs at least " +
                       std::to_string(needed));
  }
  const EstimateRows est = read_estimate(f.input, unit);
  if (f.nav_lag == "auto") {
    const NavKinematics kin = nav_kinematics(nav, o.differentiator);
    o.nav_lag = estimate_nav_lag(nav, kin, est.t, est.accel, est.ok, f.nav_lag_max);
  } else {
    const auto [end, error] =
        std::from_chars(f.nav_lag.data(), f.nav_lag.data() + f.nav_lag.size(), o.nav_lag);
    if (error != std::errc() || end != f.nav_lag.data() + f.nav_lag.size() || !std::isfinite(o.nav_lag)) {
      throw CliError(kExitUsage, "--nav-lag '" + f.nav_lag + "': give auto or a number of seconds");
    }
  }
  const GravityResult r = reduce_gravity(est.t, est.accel, est.accel_std, est.ok, nav, o);
  const std::string resolution = resolution_text(r, o.filter, o.nav_lag);

  OutputFile out = open_output(f.output);
  std::fputs(("# accelid gravity: values in mGal; " + resolution + "\n").c_str(), out.get());
  CsvWriter w(out.get());
  w.write_header({"t", "lat", "lon", "h", "accel", "vert_accel", "eotvos", "normal_gravity", "free_air",
                  "tide", "gravity", "anomaly", "anomaly_std", "status"});
  std::map<std::string, std::size_t> counts;
  const double mgal = 1.0 / kMgal;
  for (std::size_t i = 0; i < est.t.size(); ++i) {
    const std::string word = status_word(r.status[i], est.status[i]);
    ++counts[word];
    w.add(est.t[i])
        .add(r.lat[i])
        .add(r.lon[i])
        .add(r.h[i])
        .add(r.accel[i] * mgal)
        .add(r.vert_accel[i] * mgal);
    w.add(r.eotvos[i] * mgal).add(r.normal_gravity[i] * mgal).add(r.free_air[i] * mgal).add(r.tide[i] * mgal);
    w.add(r.gravity[i] * mgal).add(r.anomaly[i] * mgal).add(r.anomaly_std[i] * mgal).add(word).end_row();
  }
  w.flush();
  out.commit();
  std::ostringstream summary;
  summary << "accelid: gravity: " << est.t.size() << " rows (";
  bool first = true;
  for (const auto& [word, count] : counts)
    summary << (first ? "" : ", ") << word << " " << count, first = false;
  summary << "); " << resolution << "\n";
  std::cerr << summary.str();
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
  cmd->add_option("--filter", f->filter, "blackman:S | gaussian:S | none (S = length, s; zero-phase)")
      ->capture_default_str();
  cmd->add_option("--tide", f->tide, "none | longman (Longman 1959; needs --t0)")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "longman"}));
  cmd->add_option("--t0", f->t0, "UTC time of t = 0: Unix seconds or YYYY-MM-DDTHH:MM:SS[.fff][Z]");
  cmd->add_option("--diff-degree", f->diff_degree, "Differentiator's polynomial degree (exact up to it)")
      ->capture_default_str();
  cmd->add_option("--diff-half-width", f->diff_half_width,
                  "Differentiator's half window m (2m+1 nav samples)")
      ->capture_default_str();
  cmd->callback([f] { run_gravity(*f); });
}

}  // namespace accelid::cli
