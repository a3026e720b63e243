#include "accelid/gravity/survey_table.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "accelid/gravity/normal_gravity.hpp"

namespace accelid {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

void warn_if_unterminated(const CsvReader& reader, const GravityWarning& warn) {
  if (reader.last_line_unterminated()) {
    warn(reader.source() + ":" + std::to_string(reader.line()) +
         ": the last line has no line end; it was read as a complete row");
  }
}

NavTrack read_nav_table(CsvReader& reader, const GravityWarning& warn) {
  const int vn = reader.find_column("v_north"), ve = reader.find_column("v_east");
  if ((vn < 0) != (ve < 0)) {
    throw CsvError(reader.source(), 1,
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
        throw CsvError(reader.source(), reader.line(),
                       std::string(names[c]) +
                           " is empty or not finite (the navigation must be complete: remove "
                           "the row to interpolate across it)");
      }
    }
    const double t = reader.value(0), lat = reader.value(1);
    if (std::abs(lat) > 90.0)
      throw CsvError(reader.source(), reader.line(), "lat " + format_number(lat) + " is not in [-90, 90]");
    if (!nav.t.empty() && !(t > nav.t.back())) {
      throw CsvError(
          reader.source(), reader.line(),
          "t " + format_number(t) + " does not increase (previous " + format_number(nav.t.back()) + ")");
    }
    nav.t.push_back(t), nav.lat.push_back(lat), nav.lon.push_back(reader.value(2)),
        nav.h.push_back(reader.value(3));
    if (vn >= 0) nav.v_north.push_back(reader.value(4)), nav.v_east.push_back(reader.value(5));
  }
  warn_if_unterminated(reader, warn);
  if (nav.t.empty()) throw CsvError(reader.source(), reader.line(), "no data rows after the header");
  return nav;
}

EstimateRows read_estimate_rows(CsvReader& reader, double unit, const GravityWarning& warn) {
  const int time = reader.require_column("t"), accel = reader.find_column("accel");
  if (accel < 0) {
    throw CsvError(
        reader.source(), 1,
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
    if (!std::isfinite(t)) throw CsvError(reader.source(), reader.line(), "t is empty or not finite");
    if (!rows.t.empty() && !(t > rows.t.back())) {
      throw CsvError(
          reader.source(), reader.line(),
          "t " + format_number(t) + " does not increase (previous " + format_number(rows.t.back()) + ")");
    }
    rows.t.push_back(t);
    rows.accel.push_back(reader.value(1) * unit);
    if (std_col >= 0) rows.accel_std.push_back(reader.value(2) * unit);
    if (t_ref >= 0) rows.t_ref.push_back(reader.value(std_col >= 0 ? 3 : 2));
    rows.status.push_back(status >= 0 ? reader.text() : std::string("ok"));
    rows.ok.push_back(rows.status.back() == "ok" && std::isfinite(rows.accel.back()) ? 1 : 0);
  }
  warn_if_unterminated(reader, warn);
  if (rows.t.size() < 2) throw CsvError(reader.source(), reader.line(), "fewer than 2 data rows");
  return rows;
}

double response_step_delay(const std::string& first_line, const std::string& path) {
  const std::string key = "step delay (50 %) ";
  const auto at = first_line.find(key);
  if (first_line.rfind("# accelid response", 0) != 0 || at == std::string::npos) {
    throw CsvError(path, 1, "not an `accelid response` table (its first line states the step delay)");
  }
  return std::strtod(first_line.c_str() + at + key.size(), nullptr);
}

double response_mean_delay(const std::string& first_line) {
  const std::string key = "mean delay (centroid) ";
  const auto at = first_line.find(key);
  if (at == std::string::npos) return kNaN;
  char* end = nullptr;
  const double value = std::strtod(first_line.c_str() + at + key.size(), &end);
  return end != first_line.c_str() + at + key.size() && std::isfinite(value) ? value : kNaN;
}

void read_response_rows(CsvReader& reader, EstimatorResponseTable& r) {
  reader.select({reader.require_column("frequency"), reader.require_column("magnitude")});
  while (reader.read_row()) {
    if (!std::isfinite(reader.value(0)) || !std::isfinite(reader.value(1)))
      throw CsvError(reader.source(), reader.line(), "frequency and magnitude must be numbers");
    r.frequency.push_back(reader.value(0)), r.magnitude.push_back(reader.value(1));
  }
  if (r.frequency.empty()) throw CsvError(reader.source(), reader.line(), "no rows (give --table frequency)");
}

std::optional<double> parse_utc_time(const std::string& text) {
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
    return std::nullopt;
  }
  tm.tm_year = year - 1900, tm.tm_mon = month - 1, tm.tm_mday = day, tm.tm_hour = hour, tm.tm_min = minute;
  return static_cast<double>(timegm(&tm)) + second;
}

std::string gravity_status_word(GravityStatus s, const std::string& estimate_status) {
  switch (s) {
    case GravityStatus::kOk: return "ok";
    case GravityStatus::kEstimate: return estimate_status == "ok" ? "no_accel" : estimate_status;
    case GravityStatus::kNoNav: return "no_nav";
    case GravityStatus::kEdge: return "edge";
  }
  return "ok";
}

double combined_cutoff(const EstimatorResponseTable& response, const SurveyFilter& filter, double dt) {
  if (response.frequency.empty() || !(dt > 0.0)) return kNaN;
  try {
    return filter_cutoff_hz(filter_taps(filter, dt), dt, 0.5, response.frequency, response.magnitude);
  } catch (const std::invalid_argument& e) { throw std::runtime_error(response.path + ": " + e.what()); }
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

std::pair<double, std::string> estimator_delay(std::optional<double> given, const EstimateRows& est,
                                               const EstimatorResponseTable& response) {
  if (given) return {*given, "--estimator-delay"};
  std::vector<double> d;
  for (std::size_t i = 0; i < est.t_ref.size(); ++i) {
    if (est.ok[i] && std::isfinite(est.t_ref[i])) d.push_back(est.t[i] - est.t_ref[i]);
  }
  // Without a t_ref, the row refers to its alpha_P response's centroid (the mean delay, the group delay at
  // 0 Hz, as t_ref is the LSQ window's centroid): for the skewed responses of kalman and adaptive the 50 %
  // step delay falls short of it. A table without the centroid gives its step delay.
  if (d.empty() && std::isfinite(response.mean_delay)) {
    return {response.mean_delay, "the mean delay (centroid) of " + response.path};
  }
  if (d.empty() && std::isfinite(response.step_delay)) {
    return {response.step_delay, "the step delay of " + response.path};
  }
  if (d.empty()) {
    return {0.0,
            est.t_ref.empty()
                ? "the estimate has no t_ref column: give --estimator-delay S or --response, e.g. "
                  "the mean delay of accelid response"
                : "no ok row has a t_ref"};
  }
  const auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return {*mid, "the median of t - t_ref"};
}

double nav_lag_from_data(const NavTrack& nav, const GravityOptions& o, const EstimateRows& est,
                         double max_lag) {
  const NavKinematics kin = nav_kinematics(nav, o.differentiator);
  std::vector<double> t(est.t);
  for (double& x : t) x -= o.estimator_delay;
  return estimate_nav_lag(nav, kin, t, est.accel, est.ok, max_lag);
}

const std::vector<std::string>& gravity_output_columns() {
  static const std::vector<std::string> columns{
      "t",        "lat",  "lon",     "h",       "accel",       "vert_accel", "eotvos", "normal_gravity",
      "free_air", "tide", "gravity", "anomaly", "anomaly_std", "status"};
  return columns;
}

void write_gravity_row(CsvWriter& w, const GravityRow& row, const std::string& word) {
  const double mgal = 1.0 / kMgal;
  w.add(row.time).add(row.lat).add(row.lon).add(row.h).add(row.accel * mgal).add(row.vert_accel * mgal);
  w.add(row.eotvos * mgal).add(row.normal_gravity * mgal).add(row.free_air * mgal).add(row.tide * mgal);
  w.add(row.gravity * mgal).add(row.anomaly * mgal).add(row.anomaly_std * mgal).add(word).end_row();
}

void write_gravity_rows(CsvWriter& w, const GravityResult& r, const EstimateRows& est,
                        std::map<std::string, std::size_t>& counts) {
  GravityRow row;
  for (std::size_t i = 0; i < est.t.size(); ++i) {
    const std::string word = gravity_status_word(r.status[i], est.status[i]);
    ++counts[word];
    row.time = r.time[i], row.lat = r.lat[i], row.lon = r.lon[i], row.h = r.h[i], row.accel = r.accel[i];
    row.vert_accel = r.vert_accel[i], row.eotvos = r.eotvos[i], row.normal_gravity = r.normal_gravity[i];
    row.free_air = r.free_air[i], row.tide = r.tide[i], row.gravity = r.gravity[i],
    row.anomaly = r.anomaly[i];
    row.anomaly_std = r.anomaly_std[i];
    write_gravity_row(w, row, word);
  }
}

std::string gravity_summary(const std::map<std::string, std::size_t>& counts, std::size_t rows,
                            const std::string& resolution) {
  std::ostringstream summary;
  summary << rows << " rows (";
  bool first = true;
  for (const auto& [word, count] : counts)
    summary << (first ? "" : ", ") << word << " " << count, first = false;
  summary << "); " << resolution;
  return summary.str();
}

FollowingReduction::FollowingReduction(const NavTrack& nav, GravityOptions options,
                                       std::optional<double> given_delay, bool has_t_ref,
                                       EstimatorResponseTable response, std::string source, Start start,
                                       Row row)
    : nav_(nav),
      options_(std::move(options)),
      given_delay_(given_delay),
      has_t_ref_(has_t_ref),
      response_(std::move(response)),
      source_(std::move(source)),
      start_(std::move(start)),
      row_(std::move(row)) {}

FollowingReduction::~FollowingReduction() = default;

void FollowingReduction::write(const GravityRow& row) {
  const auto it = words_.find(row.index);
  const std::string word = gravity_status_word(row.status, it->second);
  words_.erase(it);
  ++counts_[word];
  row_(row, word);
}

void FollowingReduction::begin() {
  std::string delay_source = "--estimator-delay";
  if (!given_delay_) {
    options_.estimator_delay = 0.0;
    delay_source =
        !has_t_ref_ ? "the estimate has no t_ref column: give --estimator-delay S" : "no t_ref yet";
    for (const EstimateRow& r : held_) {
      if (r.ok && std::isfinite(r.t_ref)) {
        options_.estimator_delay = r.t - r.t_ref, delay_source = "t - t_ref of the first ok row";
        break;
      }
    }
  } else {
    options_.estimator_delay = *given_delay_;
  }
  const double dt = held_.size() > 1 ? held_[1].t - held_[0].t : 1.0;
  try {
    follower_ = std::make_unique<GravityFollower>(nav_, options_, dt);
  } catch (const std::invalid_argument& e) { throw std::runtime_error(source_ + ": " + e.what()); }
  const ResolutionFacts facts{follower_->taps(),
                              dt,
                              follower_->median_speed(),
                              follower_->filter_length(),
                              follower_->cutoff_hz(),
                              "causal: each row written " + format_number(follower_->delay()) +
                                  " s after its time, the filter's delay",
                              combined_cutoff(response_, options_.filter, dt)};
  resolution_ = resolution_text(facts, options_.filter, options_, delay_source);
  start_(resolution_);
}

void FollowingReduction::feed(const EstimateRow& r) {
  words_[rows_++] = r.status;
  if (const auto row = follower_->push(r.t, r.accel, r.accel_std, r.ok)) write(*row);
}

void FollowingReduction::push(const EstimateRow& r) {
  if (follower_) return feed(r);
  held_.push_back(r);
  const bool delay_known = given_delay_ || !has_t_ref_ ||
      std::any_of(held_.begin(), held_.end(),
                  [](const EstimateRow& h) { return h.ok && std::isfinite(h.t_ref); });
  if (held_.size() < 2 || !delay_known) return;
  begin();
  for (const EstimateRow& h : held_) feed(h);
  held_.clear();
}

bool FollowingReduction::finish() {
  if (!follower_) {
    if (held_.size() < 2) return false;
    begin();
    for (const EstimateRow& h : held_) feed(h);
    held_.clear();
  }
  for (const GravityRow& row : follower_->finish()) write(row);
  return true;
}

}  // namespace accelid
