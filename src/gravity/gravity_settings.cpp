#include "accelid/gravity/gravity_settings.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "accelid/gravity/survey_filter.hpp"
#include "accelid/gravity/tide.hpp"

namespace accelid {
namespace {

double parse_t0(const std::string& text) {
  if (const auto t = parse_utc_time(text)) return *t;
  throw std::invalid_argument(
      "--t0 '" + text + "': give the UTC time of t = 0 as Unix seconds or YYYY-MM-DDTHH:MM:SS[.fff][Z]");
}

}  // namespace

std::optional<double> seconds_or_auto(const std::string& text, std::string_view flag,
                                      std::string_view seconds) {
  if (text == "auto") return std::nullopt;
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
    throw std::invalid_argument(std::string(flag) + " '" + text + "': give auto or " + std::string(seconds));
  }
  return value;
}

GravityOptions gravity_options(const GravitySettings& s) {
  GravityOptions o;
  o.filter = parse_survey_filter(s.filter, "--filter");
  o.differentiator = {.degree = s.diff_degree, .half_width = s.diff_half_width};
  o.tide = s.tide == "longman" ? TideModel::kLongman : TideModel::kNone;
  if (o.tide == TideModel::kLongman) {
    if (s.t0.empty()) throw std::invalid_argument("--tide longman needs --t0 (the UTC time of t = 0)");
    o.t0_unix = parse_t0(s.t0);
  } else if (!s.t0.empty()) {
    o.t0_unix = parse_t0(s.t0);
  }
  try {
    o.differentiator.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--diff-degree/--diff-half-width: ") + e.what());
  }
  return o;
}

void require_nav_rows(const NavTrack& nav, const GravityOptions& o, const std::string& source) {
  const std::size_t needed = 2 * static_cast<std::size_t>(o.differentiator.half_width) + 1;
  if (nav.t.size() < needed) {
    throw std::runtime_error(source + ": " + std::to_string(nav.t.size()) +
                             " rows; the differentiator (--diff-half-width) needs at least " +
                             std::to_string(needed));
  }
}

void apply_resolution(const GravitySettings& s, const NavTrack& nav, GravityOptions& o) {
  if (!s.resolution) return;
  o.filter = filter_for_resolution(*s.resolution, track_median_speed(nav_kinematics(nav, o.differentiator)));
}

EstimateRowStream::EstimateRowStream(CsvReader& reader, double unit) : reader_(reader), unit_(unit) {
  const int time = reader.require_column("t"), accel = reader.find_column("accel");
  if (accel < 0) throw CsvError(reader.source(), 1, "no column 'accel': estimate with an acceleration model");
  std_col_ = reader.find_column("accel_std");
  status_ = reader.find_column("status");
  t_ref_ = reader.find_column("t_ref");
  std::vector<int> columns{time, accel};
  std_index_ = columns.size();
  if (std_col_ >= 0) columns.push_back(std_col_);
  t_ref_index_ = columns.size();
  if (t_ref_ >= 0) columns.push_back(t_ref_);
  reader.select(columns);
  reader.select_text(status_);
}

bool EstimateRowStream::next(EstimateRow& r) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  if (!reader_.read_row()) return false;
  r = EstimateRow{reader_.value(0),
                  reader_.value(1) * unit_,
                  std_col_ >= 0 ? reader_.value(std_index_) * unit_ : kNaN,
                  status_ >= 0 ? reader_.text() : std::string("ok"),
                  false,
                  t_ref_ >= 0 ? reader_.value(t_ref_index_) : kNaN};
  if (!std::isfinite(r.t)) throw CsvError(reader_.source(), reader_.line(), "t is empty or not finite");
  r.ok = r.status == "ok" && std::isfinite(r.accel);
  return true;
}

}  // namespace accelid
