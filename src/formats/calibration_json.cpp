#include "accelid/formats/calibration_json.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace accelid {
namespace {

using Json = nlohmann::ordered_json;

Json number_or_null(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

class Reader {
 public:
  explicit Reader(std::string_view source) : source_(source) {}

  [[noreturn]] void fail(std::string_view field, std::string_view problem) const {
    throw CalibrationFileError(source_ + ": field '" + std::string(field) + "': " + std::string(problem));
  }
  const Json& at(const Json& object, const char* key) const {
    if (!object.contains(key)) fail(key, "is missing");
    return object[key];
  }
  double number(const Json& object, const char* key) const {
    const Json& v = at(object, key);
    if (!v.is_number()) fail(key, std::string("must be a number, found ") + v.type_name());
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(key, "must be finite");
    return x;
  }
  std::string string(const Json& object, const char* key) const {
    const Json& v = at(object, key);
    if (!v.is_string()) fail(key, std::string("must be a string, found ") + v.type_name());
    return v.get<std::string>();
  }
  template <typename Parse>
  auto parsed(const Json& object, const char* key, Parse parse) const {
    const std::string text = string(object, key);
    try {
      return parse(text);
    } catch (const std::invalid_argument& e) { fail(key, e.what()); }
  }
  const std::string& source() const noexcept { return source_; }

 private:
  std::string source_;
};

}  // namespace

std::string calibration_to_json(const CalibrationResult& r, const CalibrationOptions& o,
                                std::string_view source) {
  const AccelerationModel& m = r.model;
  Json j;
  j["format"] = kCalibrationFormat;
  j["version"] = kCalibrationVersion;
  j["status"] = r.status;
  j["model"] = std::string(to_string(m.kind));
  j["units"] = std::string(to_string(m.units));
  j["signal_units"] = std::string(to_string(m.signal_units));
  j["g"] = m.g;
  j["second_order"] = o.second_order;
  j["scale_factor"] = m.scale_factor;
  j["scale_factor_std"] = std::sqrt(m.covariance(1, 1));
  j["bias"] = m.bias;
  j["bias_std"] = std::sqrt(m.covariance(0, 0));
  j["k2"] = m.k2;
  j["k2_std"] = std::sqrt(m.covariance(2, 2));
  Json matrix = Json::array();
  for (int i = 0; i < 3; ++i) {
    Json row = Json::array();
    for (int k = 0; k < 3; ++k) row.push_back(m.covariance(i, k));
    matrix.push_back(row);
  }
  j["covariance"] = {{"order", {"bias", "scale_factor", "k2"}}, {"matrix", matrix}};
  j["fit"] = {{"chi2", r.chi2},
              {"dof", r.dof},
              {"p_value", r.p_value},
              {"chi2_threshold", number_or_null(r.chi2_threshold)},
              {"flag_threshold", r.flag_threshold},
              {"false_alarm", o.false_alarm},
              {"flagged", r.flagged_count()}};
  j["settings"] = {{"method", std::string(to_string(o.method))},
                   {"omega0", o.omega0},
                   {"xi", o.xi},
                   {"dt", number_or_null(o.dt)},
                   {"equilibrium", std::string(to_string(o.equilibrium))},
                   {"sigma", number_or_null(o.sigma)},
                   {"settle", o.settle},
                   {"min_periods", o.min_periods},
                   {"source", std::string(source)}};
  Json positions = Json::array();
  for (const PositionResult& p : r.positions) {
    positions.push_back({{"index", p.index + 1},
                         {"first_line", p.first_line},
                         {"last_line", p.last_line},
                         {"t_start", p.t_start},
                         {"t_end", p.t_end},
                         {"samples", p.samples},
                         {"known", p.known},
                         {"alpha_p", p.alpha_p},
                         {"alpha_p_std", p.alpha_p_std},
                         {"status", std::string(to_string(p.status))},
                         {"fitted", p.fitted},
                         {"residual", p.residual},
                         {"normalised_residual", p.normalised_residual},
                         {"flagged", p.flagged}});
  }
  j["positions"] = positions;
  return j.dump(2) + "\n";
}

AccelerationModel parse_calibration_json(std::string_view text, std::string_view source,
                                         const CalibrationExpectation& expected) {
  Json j;
  try {
    j = Json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    throw CalibrationFileError(std::string(source) +
                               ": not valid JSON (truncated or corrupted?): " + e.what());
  }
  const Reader r(source);
  if (!j.is_object())
    throw CalibrationFileError(std::string(source) + ": not a calibration file (not a JSON object)");
  const std::string format = r.string(j, "format");
  if (format != kCalibrationFormat) {
    r.fail(
        "format",
        "'" + format + "' is not " + kCalibrationFormat + " (not a calibration file of accelid calibrate)");
  }
  const Json& version = r.at(j, "version");
  if (!version.is_number_integer() || version.get<std::int64_t>() != kCalibrationVersion) {
    r.fail("version",
           version.dump() + " is not a version this accelid reads (" + std::to_string(kCalibrationVersion) +
               "): calibrate again with this version");
  }
  const std::string status = r.string(j, "status");
  if (status != "ok") {
    r.fail("status",
           "'" + status +
               "': the calibration did not pass its goodness-of-fit test (see its positions "
               "table); fix the data and calibrate again");
  }
  AccelerationModel m;
  m.kind = r.parsed(j, "model", [](const std::string& s) { return parse_accel_model(s, "model"); });
  m.units = r.parsed(j, "units", [](const std::string& s) { return parse_accel_unit(s, "units"); });
  m.signal_units =
      r.parsed(j, "signal_units", [](const std::string& s) { return parse_angle_unit(s, "signal_units"); });
  m.g = r.number(j, "g");
  m.scale_factor = r.number(j, "scale_factor");
  m.bias = r.number(j, "bias");
  m.k2 = r.number(j, "k2");
  const Json& cov = r.at(j, "covariance");
  if (!cov.is_object() || !cov.contains("matrix") || !cov["matrix"].is_array() || cov["matrix"].size() != 3) {
    r.fail("covariance", "must be an object with a 3 x 3 'matrix' (order bias, scale_factor, k2)");
  }
  for (int i = 0; i < 3; ++i) {
    const Json& row = cov["matrix"][static_cast<std::size_t>(i)];
    if (!row.is_array() || row.size() != 3) r.fail("covariance.matrix", "must be 3 x 3");
    for (int k = 0; k < 3; ++k) {
      const Json& v = row[static_cast<std::size_t>(k)];
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        r.fail("covariance.matrix", "must hold finite numbers");
      m.covariance(i, k) = v.get<double>();
    }
  }
  const char* std_fields[3] = {"bias_std", "scale_factor_std", "k2_std"};
  for (int i = 0; i < 3; ++i) {
    const double s = r.number(j, std_fields[i]);
    const double from_cov = std::sqrt(std::max(m.covariance(i, i), 0.0));
    if (!(std::abs(s - from_cov) <= 1e-9 * std::max(from_cov, 1e-300) + 1e-300)) {
      std::ostringstream msg;
      msg.precision(17);
      msg << s << " disagrees with the covariance's diagonal (sqrt = " << from_cov << "): an edited file?";
      r.fail(std_fields[i], msg.str());
    }
  }
  try {
    m.validate();
  } catch (const std::invalid_argument& e) { r.fail("model", e.what()); }
  if (expected.units && *expected.units != m.units) {
    throw CalibrationUnitsError(std::string(source) + ": field 'units': the calibration is in " +
                                std::string(to_string(m.units)) + ", not the requested " +
                                std::string(to_string(*expected.units)) +
                                " (omit --accel-units or calibrate again)");
  }
  if (expected.signal_units && *expected.signal_units != m.signal_units) {
    throw CalibrationUnitsError(std::string(source) +
                                ": field 'signal_units': the calibration is for a signal in " +
                                std::string(to_string(m.signal_units)) + ", but the signal is in " +
                                std::string(to_string(*expected.signal_units)) + " (--units)");
  }
  return m;
}

AccelerationModel load_calibration_json(const std::filesystem::path& path,
                                        const CalibrationExpectation& expected) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CalibrationFileError("cannot read '" + path.string() + "': " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  return parse_calibration_json(text.str(), path.string(), expected);
}

}  // namespace accelid
