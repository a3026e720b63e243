// accelid gravity: an estimate's `accel` joined to a navigation file and reduced to gravity and its free-air
// anomaly along the track (gravity/reduction.hpp; docs/gravity.md has the conventions and formulas).
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <limits>
#include <algorithm>
#include <map>
#include <memory>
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

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct GravityFlags {
  std::string input, nav, output = "-";
  std::string nav_lag = "0";
  double nav_lag_max = 60.0;
  std::string accel_units = "m/s2";
  std::string filter = "blackman:240";
  std::optional<double> resolution;
  std::string estimator_delay = "auto";
  bool follow = false;
  std::string response;  // an `accelid response` CSV: the estimator's part of the resolution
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
  std::vector<double> t, accel, accel_std, t_ref;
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
  const int t_ref = reader.find_column("t_ref");
  std::vector<int> columns{time, accel};
  if (std_col >= 0) columns.push_back(std_col);
  if (t_ref >= 0) columns.push_back(t_ref);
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
    if (t_ref >= 0) rows.t_ref.push_back(reader.value(std_col >= 0 ? 3 : 2));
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

struct ResolutionFacts {
  std::size_t taps = 1;
  double dt = 0.0, median_speed = 0.0, filter_length = 0.0, cutoff_hz = 0.0;
  std::string mode = "zero-phase";
  double combined_hz = kNaN;  // with the estimator's response (--response)
};

/// --response FILE: the table `accelid response` writes (frequency, magnitude) and the step delay its first
/// line states.
struct EstimatorResponseTable {
  std::string path;
  std::vector<double> frequency, magnitude;
  double step_delay = kNaN;
};

EstimatorResponseTable read_response(const std::string& path) {
  EstimatorResponseTable r{path, {}, {}, kNaN};
  if (path.empty()) return r;
  {
    InputFile file(path);
    std::string first;
    std::getline(file.stream(), first);
    const std::string key = "step delay (50 %) ";
    const auto at = first.find(key);
    if (first.rfind("# accelid response", 0) != 0 || at == std::string::npos) {
      throw CsvError(path, 1, "not an `accelid response` table (its first line states the step delay)");
    }
    r.step_delay = std::strtod(first.c_str() + at + key.size(), nullptr);
  }
  InputFile file(path);
  CsvReader reader(file.stream(), file.name());
  reader.select({reader.require_column("frequency"), reader.require_column("magnitude")});
  while (reader.read_row()) {
    if (!std::isfinite(reader.value(0)) || !std::isfinite(reader.value(1)))
      throw CsvError(file.name(), reader.line(), "frequency and magnitude must be numbers");
    r.frequency.push_back(reader.value(0)), r.magnitude.push_back(reader.value(1));
  }
  if (r.frequency.empty()) throw CsvError(file.name(), reader.line(), "no rows (give --table frequency)");
  return r;
}

double combined_cutoff(const EstimatorResponseTable& response, const SurveyFilter& filter, double dt) {
  if (response.frequency.empty() || !(dt > 0.0)) return kNaN;
  try {
    return filter_cutoff_hz(filter_taps(filter, dt), dt, 0.5, response.frequency, response.magnitude);
  } catch (const std::invalid_argument& e) { throw CliError(kExitBadInput, response.path + ": " + e.what()); }
}

std::string resolution_text(const ResolutionFacts& r, const SurveyFilter& filter, const GravityOptions& o,
                            const std::string& delay_source) {
  std::ostringstream s;
  s.precision(4);
  s << "filter " << to_string(filter) << " (" << r.taps << " taps at " << r.dt << " s, " << r.mode << ")";
  if (filter.kind != SurveyFilter::Kind::kNone) {
    s << ", median speed " << r.median_speed << " m/s, half-wavelength resolution "
      << r.filter_length * r.median_speed / 2.0
      << " m (filter length x median speed / 2; the filter is -6 dB at " << r.cutoff_hz << " Hz, "
      << r.median_speed / (2.0 * r.cutoff_hz) << " m)";
  }
  if (std::isfinite(r.combined_hz)) {
    s << ", with the estimator's response (--response) -6 dB at " << r.combined_hz << " Hz, "
      << r.median_speed / (2.0 * r.combined_hz) << " m";
  }
  s << ", nav lag " << o.nav_lag << " s, estimator delay " << o.estimator_delay << " s (" << delay_source
    << "; t is the time the row refers to: the estimate's t - delay)";
  return s.str();
}

/// --estimator-delay auto: the median of t - t_ref over the ok rows when the estimate has a t_ref column.
std::pair<double, std::string> estimator_delay(const std::string& text, const EstimateRows& est,
                                               const EstimatorResponseTable& response) {
  if (text != "auto") {
    double value = 0.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
      throw CliError(kExitUsage, "--estimator-delay '" + text + "': give auto or a number of seconds");
    }
    return {value, "--estimator-delay"};
  }
  std::vector<double> d;
  for (std::size_t i = 0; i < est.t_ref.size(); ++i) {
    if (est.ok[i] && std::isfinite(est.t_ref[i])) d.push_back(est.t[i] - est.t_ref[i]);
  }
  if (d.empty() && std::isfinite(response.step_delay)) {
    return {response.step_delay, "the step delay of " + response.path};
  }
  if (d.empty()) {
    return {0.0,
            est.t_ref.empty()
                ? "the estimate has no t_ref column: give --estimator-delay S or --response, e.g. "
                  "the step delay of accelid response"
                : "no ok row has a t_ref"};
  }
  const auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return {*mid, "the median of t - t_ref"};
}

/// The navigation lag: a number, or auto (on the rows' reference times t - delay).
double nav_lag(const GravityFlags& f, const NavTrack& nav, const GravityOptions& o, const EstimateRows& est) {
  if (f.nav_lag == "auto") {
    const NavKinematics kin = nav_kinematics(nav, o.differentiator);
    std::vector<double> t(est.t);
    for (double& x : t) x -= o.estimator_delay;
    return estimate_nav_lag(nav, kin, t, est.accel, est.ok, f.nav_lag_max);
  }
  double lag = 0.0;
  const auto [end, error] = std::from_chars(f.nav_lag.data(), f.nav_lag.data() + f.nav_lag.size(), lag);
  if (error != std::errc() || end != f.nav_lag.data() + f.nav_lag.size() || !std::isfinite(lag)) {
    throw CliError(kExitUsage, "--nav-lag '" + f.nav_lag + "': give auto or a number of seconds");
  }
  return lag;
}

const std::vector<std::string>& output_columns() {
  static const std::vector<std::string> columns{
      "t",        "lat",  "lon",     "h",       "accel",       "vert_accel", "eotvos", "normal_gravity",
      "free_air", "tide", "gravity", "anomaly", "anomaly_std", "status"};
  return columns;
}

void write_row(CsvWriter& w, const GravityRow& row, const std::string& word) {
  const double mgal = 1.0 / kMgal;
  w.add(row.time).add(row.lat).add(row.lon).add(row.h).add(row.accel * mgal).add(row.vert_accel * mgal);
  w.add(row.eotvos * mgal).add(row.normal_gravity * mgal).add(row.free_air * mgal).add(row.tide * mgal);
  w.add(row.gravity * mgal).add(row.anomaly * mgal).add(row.anomaly_std * mgal).add(word).end_row();
}

std::string summary_text(const std::map<std::string, std::size_t>& counts, std::size_t rows,
                         const std::string& resolution) {
  std::ostringstream summary;
  summary << "accelid: gravity: " << rows << " rows (";
  bool first = true;
  for (const auto& [word, count] : counts)
    summary << (first ? "" : ", ") << word << " " << count, first = false;
  summary << "); " << resolution << "\n";
  return summary.str();
}

/// The options every mode shares.
GravityOptions gravity_options(const GravityFlags& f) {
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
  return o;
}

NavTrack read_checked_nav(const GravityFlags& f, const GravityOptions& o) {
  NavTrack nav = read_nav(f.nav);
  const std::size_t needed = 2 * static_cast<std::size_t>(o.differentiator.half_width) + 1;
  if (nav.t.size() < needed) {
    throw CliError(kExitBadInput,
                   f.nav + ": " + std::to_string(nav.t.size()) +
                       " rows; the differentiator (--diff-half-width) needs at least " +
                       std::to_string(needed));
  }
  return nav;
}

void apply_resolution(const GravityFlags& f, const NavTrack& nav, GravityOptions& o) {
  if (!f.resolution) return;
  o.filter = filter_for_resolution(*f.resolution, track_median_speed(nav_kinematics(nav, o.differentiator)));
}

/// --follow: the estimate is read row by row and each output row written (and flushed) as soon as the
/// filter's window after it has arrived: the zero-phase filter run causally, delay (n-1)/2 steps.
void run_follow(const GravityFlags& f) {
  if (f.nav_lag == "auto") {
    throw CliError(kExitUsage, "--follow: --nav-lag auto needs the whole record; give --nav-lag S");
  }
  GravityOptions o = gravity_options(f);
  const double unit = metres_per_second2_per_unit(parse_accel_unit(f.accel_units, "--accel-units"));
  const NavTrack nav = read_checked_nav(f, o);
  apply_resolution(f, nav, o);
  o.nav_lag = nav_lag(f, nav, o, EstimateRows{});
  const EstimatorResponseTable response = read_response(f.response);
  InputFile file(f.input);
  CsvReader reader(file.stream(), file.name());
  const int time = reader.require_column("t"), accel = reader.find_column("accel");
  if (accel < 0) throw CsvError(file.name(), 1, "no column 'accel': estimate with an acceleration model");
  const int std_col = reader.find_column("accel_std"), status = reader.find_column("status");
  const int t_ref = reader.find_column("t_ref");
  std::vector<int> columns{time, accel};
  const std::size_t std_index = columns.size();
  if (std_col >= 0) columns.push_back(std_col);
  const std::size_t t_ref_index = columns.size();
  if (t_ref >= 0) columns.push_back(t_ref);
  reader.select(columns);
  reader.select_text(status);
  // The first two rows give the step (the taps) and, with t_ref, the delay (auto: the first ok row's).
  struct Row {
    double t, accel, accel_std;
    std::string status;
    bool ok;
    double t_ref;
  };
  std::vector<Row> held;
  std::unique_ptr<GravityFollower> follower;
  std::map<std::string, std::size_t> counts;
  std::map<std::size_t, std::string> words;  // the estimate's status of rows not yet written
  OutputFile out = open_output(f.output, /*in_place=*/true);  // rows visible as they are written
  std::optional<CsvWriter> w;
  std::string resolution, delay_source = "--estimator-delay";
  std::size_t rows = 0;
  const auto write = [&](const GravityRow& row) {
    const auto it = words.find(row.index);
    const std::string word = status_word(row.status, it->second);
    words.erase(it);
    ++counts[word];
    write_row(*w, row, word);
    w->flush();
  };
  const auto start = [&] {
    if (f.estimator_delay == "auto") {
      o.estimator_delay = 0.0;
      delay_source =
          t_ref < 0 ? "the estimate has no t_ref column: give --estimator-delay S" : "no t_ref yet";
      for (const Row& r : held) {
        if (r.ok && std::isfinite(r.t_ref)) {
          o.estimator_delay = r.t - r.t_ref, delay_source = "t - t_ref of the first ok row";
          break;
        }
      }
    } else {
      o.estimator_delay = estimator_delay(f.estimator_delay, EstimateRows{}, {}).first;
    }
    const double dt = held.size() > 1 ? held[1].t - held[0].t : 1.0;
    try {
      follower = std::make_unique<GravityFollower>(nav, o, dt);
    } catch (const std::invalid_argument& e) { throw CliError(kExitBadInput, f.input + ": " + e.what()); }
    ResolutionFacts facts{follower->taps(),
                          dt,
                          follower->median_speed(),
                          follower->filter_length(),
                          follower->cutoff_hz(),
                          "causal: each row written " + format_number(follower->delay()) +
                              " s after its time, the filter's delay",
                          combined_cutoff(response, o.filter, dt)};
    resolution = resolution_text(facts, o.filter, o, delay_source);
    std::fputs(("# accelid gravity --follow: values in mGal; " + resolution + "\n").c_str(), out.get());
    w.emplace(out.get());
    w->write_header(output_columns());
    w->flush();
  };
  const auto push = [&](const Row& r) {
    words[rows++] = r.status;
    try {
      if (const auto row = follower->push(r.t, r.accel, r.accel_std, r.ok)) write(*row);
    } catch (const std::invalid_argument& e) { throw CsvError(file.name(), reader.line(), e.what()); }
  };
  while (reader.read_row()) {
    Row r{reader.value(0),
          reader.value(1) * unit,
          std_col >= 0 ? reader.value(std_index) * unit : kNaN,
          status >= 0 ? reader.text() : std::string("ok"),
          false,
          t_ref >= 0 ? reader.value(t_ref_index) : kNaN};
    if (!std::isfinite(r.t)) throw CsvError(file.name(), reader.line(), "t is empty or not finite");
    r.ok = r.status == "ok" && std::isfinite(r.accel);
    if (!follower) {
      held.push_back(r);
      const bool delay_known = f.estimator_delay != "auto" || t_ref < 0 ||
          std::any_of(held.begin(), held.end(), [](const Row& h) { return h.ok && std::isfinite(h.t_ref); });
      if (held.size() < 2 || !delay_known) continue;
      start();
      for (const Row& h : held) push(h);
      held.clear();
      continue;
    }
    push(r);
  }
  warn_unterminated(reader);
  if (!follower) {
    if (held.size() < 2) throw CsvError(file.name(), reader.line(), "fewer than 2 data rows");
    start();
    for (const Row& h : held) push(h);
  }
  for (const GravityRow& row : follower->finish()) write(row);
  w->flush();
  w.reset();  // before the file closes
  out.commit();
  std::cerr << summary_text(counts, rows, resolution);
}

void run_gravity(const GravityFlags& f) {
  refuse_output_over_input(f.output, {f.input, f.nav, f.response});
  if (f.follow) return run_follow(f);
  GravityOptions o = gravity_options(f);
  const double unit = metres_per_second2_per_unit(parse_accel_unit(f.accel_units, "--accel-units"));
  const NavTrack nav = read_checked_nav(f, o);
  apply_resolution(f, nav, o);
  const EstimateRows est = read_estimate(f.input, unit);
  const EstimatorResponseTable response = read_response(f.response);
  std::string delay_source;
  std::tie(o.estimator_delay, delay_source) = estimator_delay(f.estimator_delay, est, response);
  o.nav_lag = nav_lag(f, nav, o, est);
  const GravityResult r = reduce_gravity(est.t, est.accel, est.accel_std, est.ok, nav, o);
  const std::string resolution = resolution_text({r.taps, r.dt, r.median_speed, r.filter_length, r.cutoff_hz,
                                                  "zero-phase", combined_cutoff(response, o.filter, r.dt)},
                                                 o.filter, o, delay_source);

  OutputFile out = open_output(f.output);
  std::fputs(("# accelid gravity: values in mGal; " + resolution + "\n").c_str(), out.get());
  CsvWriter w(out.get());
  w.write_header(output_columns());
  std::map<std::string, std::size_t> counts;
  GravityRow row;
  for (std::size_t i = 0; i < est.t.size(); ++i) {
    const std::string word = status_word(r.status[i], est.status[i]);
    ++counts[word];
    row.time = r.time[i], row.lat = r.lat[i], row.lon = r.lon[i], row.h = r.h[i], row.accel = r.accel[i];
    row.vert_accel = r.vert_accel[i], row.eotvos = r.eotvos[i], row.normal_gravity = r.normal_gravity[i];
    row.free_air = r.free_air[i], row.tide = r.tide[i], row.gravity = r.gravity[i],
    row.anomaly = r.anomaly[i];
    row.anomaly_std = r.anomaly_std[i];
    write_row(w, row, word);
  }
  w.flush();
  out.commit();
  std::cerr << summary_text(counts, est.t.size(), resolution);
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
  auto* filter = cmd->add_option("--filter", f->filter,
                                 "blackman:S | gaussian:S | none (S = length, s; zero-phase, causal with "
                                 "--follow)")
                     ->capture_default_str();
  cmd->add_option(
         "--resolution", f->resolution,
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
