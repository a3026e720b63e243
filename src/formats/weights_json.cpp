#include "accelid/formats/weights_json.hpp"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

namespace accelid {
namespace {

// Insertion order is kept so the file reads top-down like the header comment.
using Json = nlohmann::ordered_json;

// Larger windows than this are certainly not a real configuration (10 h at 100 Hz is 3.6e6); the limit
// keeps a corrupted K from turning into a huge allocation.
constexpr std::int64_t kMaxWindow = 10'000'000;

Json neuron_list(unsigned neurons) {
  Json list = Json::array();
  for (int i = 0; i < 3; ++i) {
    if (has_neuron(neurons, i)) list.push_back(kNeuronNames[i]);
  }
  return list;
}

/// NaN (e.g. "no validation set") is written as null, which is what nlohmann does for non-finite numbers;
/// stated here so the reader's null -> NaN is visibly the inverse.
Json number_or_null(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

/// Checked access to the parsed document; every failure names the source and the field path.
class FieldReader {
 public:
  explicit FieldReader(std::string_view source) : source_(source) {}

  [[noreturn]] void fail(std::string_view path, std::string_view problem) const {
    const std::string where = path.empty() ? "the document" : "field '" + std::string(path) + "'";
    throw WeightsFileError(source_ + ": " + where + ": " + std::string(problem));
  }

  /// `object` must be a JSON object holding exactly `keys`.
  void require_keys(const Json& object, std::string_view path,
                    std::initializer_list<const char*> keys) const {
    if (!object.is_object()) fail(path, std::string("must be an object, found ") + object.type_name());
    for (const char* key : keys) {
      if (!object.contains(key)) fail(join(path, key), "is missing");
    }
    for (auto it = object.begin(); it != object.end(); ++it) {
      bool known = false;
      for (const char* key : keys) known = known || it.key() == key;
      if (!known) fail(join(path, it.key()), "is not a field of this format version (misspelt?)");
    }
  }

  double number(const Json& value, std::string_view path, bool null_is_nan = false) const {
    if (null_is_nan && value.is_null()) return kNaN;
    if (!value.is_number()) fail(path, std::string("must be a number, found ") + value.type_name());
    const double x = value.get<double>();
    if (!std::isfinite(x)) fail(path, "must be finite");
    return x;
  }

  std::int64_t integer(const Json& value, std::string_view path, std::int64_t min, std::int64_t max) const {
    if (!value.is_number_integer()) fail(path, std::string("must be an integer, found ") + value.type_name());
    if (value.is_number_unsigned() &&
        value.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      fail(path, "is out of range");
    }
    const auto x = value.get<std::int64_t>();
    if (x < min || x > max) {
      fail(path,
           std::to_string(x) + " is out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
    return x;
  }

  std::uint64_t unsigned_integer(const Json& value, std::string_view path) const {
    if (!value.is_number_unsigned()) fail(path, "must be a non-negative integer");
    return value.get<std::uint64_t>();
  }

  bool boolean(const Json& value, std::string_view path) const {
    if (!value.is_boolean()) fail(path, std::string("must be true or false, found ") + value.type_name());
    return value.get<bool>();
  }

  std::string string(const Json& value, std::string_view path) const {
    if (!value.is_string()) fail(path, std::string("must be a string, found ") + value.type_name());
    return value.get<std::string>();
  }

  /// A parse_* function of the library, its std::invalid_argument turned into a field error.
  template <typename Parse>
  auto parsed(const Json& value, std::string_view path, Parse parse) const {
    const std::string text = string(value, path);
    try {
      return parse(text);
    } catch (const std::invalid_argument& e) { fail(path, e.what()); }
  }

  unsigned neurons(const Json& value, std::string_view path) const {
    if (!value.is_array())
      fail(path, std::string("must be an array of neuron names, found ") + value.type_name());
    unsigned mask = 0u;
    for (std::size_t n = 0; n < value.size(); ++n) {
      const std::string item_path = std::string(path) + "[" + std::to_string(n) + "]";
      const std::string name = string(value[n], item_path);
      int bit = -1;
      for (int i = 0; i < 3; ++i) {
        if (name == kNeuronNames[i]) bit = i;
      }
      if (bit < 0) fail(item_path, "'" + name + "' is not a neuron: use alpha_p, alpha_c or alpha_s");
      if ((mask & (1u << bit)) != 0u) fail(item_path, "'" + name + "' is listed twice");
      mask |= 1u << bit;
    }
    return mask;
  }

  static std::string join(std::string_view path, std::string_view key) {
    return path.empty() ? std::string(key) : std::string(path) + "." + std::string(key);
  }

 private:
  std::string source_;
};

OscillatorParameters read_nominal(const FieldReader& r, const Json& j, double dt) {
  r.require_keys(j, "nominal", {"omega0", "xi", "equilibrium", "units"});
  OscillatorParameters p;
  p.omega0 = r.number(j["omega0"], "nominal.omega0");
  p.xi = r.number(j["xi"], "nominal.xi");
  p.dt = dt;
  p.equilibrium = r.parsed(j["equilibrium"], "nominal.equilibrium",
                           [](const std::string& s) { return parse_equilibrium(s, "equilibrium"); });
  p.units = r.parsed(j["units"], "nominal.units",
                     [](const std::string& s) { return parse_angle_unit(s, "units"); });
  try {
    p.validate();
  } catch (const std::invalid_argument& e) { r.fail("nominal", e.what()); }
  return p;
}

void read_training(const FieldReader& r, const Json& j, AdalineWeightsFile& file) {
  r.require_keys(
      j, "training",
      {"gamma", "eps", "max_epochs", "stopping", "sigma_dk", "reference_variance", "patience",
       "min_relative_improvement", "neurons", "shuffle", "seed", "training_windows", "validation_windows"});
  constexpr std::int64_t kIntMax = std::numeric_limits<int>::max();
  TrainingOptions& t = file.training;
  t.gamma = r.number(j["gamma"], "training.gamma");
  t.eps = r.number(j["eps"], "training.eps");
  t.max_epochs = static_cast<int>(r.integer(j["max_epochs"], "training.max_epochs", 1, kIntMax));
  t.stopping = r.parsed(j["stopping"], "training.stopping",
                        [](const std::string& s) { return parse_stopping_rule(s, "stopping"); });
  t.sigma_dk = r.number(j["sigma_dk"], "training.sigma_dk");
  t.reference_variance = r.number(j["reference_variance"], "training.reference_variance");
  t.patience = static_cast<int>(r.integer(j["patience"], "training.patience", 1, kIntMax));
  t.min_relative_improvement = r.number(j["min_relative_improvement"], "training.min_relative_improvement");
  t.neurons = r.neurons(j["neurons"], "training.neurons");
  t.shuffle = r.boolean(j["shuffle"], "training.shuffle");
  t.seed = r.unsigned_integer(j["seed"], "training.seed");
  file.training_windows = r.unsigned_integer(j["training_windows"], "training.training_windows");
  file.validation_windows = r.unsigned_integer(j["validation_windows"], "training.validation_windows");
  try {
    t.validate();
  } catch (const std::invalid_argument& e) { r.fail("training", e.what()); }
}

Status parse_training_status(const std::string& text) {
  for (const Status s : {Status::kOk, Status::kNumericalFailure}) {
    if (text == to_string(s)) return s;
  }
  throw std::invalid_argument("status = '" + text +
                              "' is not a training status: use ok or numerical_failure");
}

void read_result(const FieldReader& r, const Json& j, TrainingResult& result) {
  r.require_keys(
      j, "result",
      {"epochs", "updates", "neurons", "train_mse", "validation_mse", "bound", "stop_reason", "status"});
  result.epochs =
      static_cast<int>(r.integer(j["epochs"], "result.epochs", 0, std::numeric_limits<int>::max()));
  result.updates = r.unsigned_integer(j["updates"], "result.updates");
  result.neurons = r.neurons(j["neurons"], "result.neurons");
  const auto mse = [&](const char* key) {
    const std::string path = std::string("result.") + key;
    const double value = r.number(j[key], path, /*null_is_nan=*/true);
    if (value < 0.0) r.fail(path, "a mean squared error must be >= 0");
    return value;
  };
  result.train_mse = mse("train_mse");
  result.validation_mse = mse("validation_mse");
  result.bound = mse("bound");
  result.reason = r.parsed(j["stop_reason"], "result.stop_reason",
                           [](const std::string& s) { return parse_stop_reason(s, "stop_reason"); });
  result.status = r.parsed(j["status"], "result.status", parse_training_status);
}

AdalineWeights read_weights(const FieldReader& r, const Json& j, int window) {
  r.require_keys(j, "weights", {kNeuronNames[0], kNeuronNames[1], kNeuronNames[2]});
  AdalineWeights weights(3, window);
  for (int i = 0; i < 3; ++i) {
    const std::string path = std::string("weights.") + kNeuronNames[i];
    const Json& row = j[kNeuronNames[i]];
    if (!row.is_array()) r.fail(path, std::string("must be an array of numbers, found ") + row.type_name());
    if (row.size() != static_cast<std::size_t>(window)) {
      r.fail(path, "has " + std::to_string(row.size()) + " weights, but window = " + std::to_string(window));
    }
    for (int c = 0; c < window; ++c) {
      weights(i, c) = r.number(row[static_cast<std::size_t>(c)], path + "[" + std::to_string(c) + "]");
    }
  }
  return weights;
}

void check_expectation(const FieldReader& r, const AdalineWeightsFile& file,
                       const WeightsExpectation& expected) {
  if (expected.window > 0 && file.window() != expected.window) {
    r.fail("window",
           "the weights are for K = " + std::to_string(file.window()) +
               " samples, but the estimator expects K = " + std::to_string(expected.window));
  }
  if (expected.dt > 0.0 &&
      std::abs(file.nominal.dt - expected.dt) > expected.dt_relative_tolerance * expected.dt) {
    std::ostringstream message;
    message.precision(17);
    message << "the weights are for dt = " << file.nominal.dt << " s, but the signal has dt = " << expected.dt
            << " s (train again for this sampling)";
    r.fail("dt", message.str());
  }
}

}  // namespace

std::string weights_to_json(const AdalineWeightsFile& file) {
  const int k = file.window();
  if (file.weights.rows() != 3 || k < 3 || !file.weights.allFinite()) {
    throw WeightsFileError("weights_to_json: field 'weights': must be 3 x K (K >= 3) finite numbers");
  }
  const TrainingOptions& t = file.training;
  const TrainingResult& res = file.result;
  Json j;
  j["format"] = std::string(kWeightsFormatName);
  j["version"] = kWeightsFormatVersion;
  j["window"] = k;
  j["dt"] = file.nominal.dt;
  j["nominal"] = {{"omega0", file.nominal.omega0},
                  {"xi", file.nominal.xi},
                  {"equilibrium", std::string(to_string(file.nominal.equilibrium))},
                  {"units", std::string(to_string(file.nominal.units))}};
  j["init"] = std::string(to_string(file.init));
  j["training"] = {{"gamma", t.gamma},
                   {"eps", t.eps},
                   {"max_epochs", t.max_epochs},
                   {"stopping", std::string(to_string(t.stopping))},
                   {"sigma_dk", t.sigma_dk},
                   {"reference_variance", t.reference_variance},
                   {"patience", t.patience},
                   {"min_relative_improvement", t.min_relative_improvement},
                   {"neurons", neuron_list(t.neurons)},
                   {"shuffle", t.shuffle},
                   {"seed", t.seed},
                   {"training_windows", file.training_windows},
                   {"validation_windows", file.validation_windows}};
  j["result"] = {{"epochs", res.epochs},
                 {"updates", res.updates},
                 {"neurons", neuron_list(res.neurons)},
                 {"train_mse", number_or_null(res.train_mse)},
                 {"validation_mse", number_or_null(res.validation_mse)},
                 {"bound", number_or_null(res.bound)},
                 {"stop_reason", std::string(to_string(res.reason))},
                 {"status", std::string(to_string(res.status))}};
  Json weights = Json::object();
  for (int i = 0; i < 3; ++i) {
    Json row = Json::array();
    for (int c = 0; c < k; ++c) row.push_back(file.weights(i, c));
    weights[kNeuronNames[i]] = std::move(row);
  }
  j["weights"] = std::move(weights);
  return j.dump(2) + "\n";
}

void save_weights_json(const std::filesystem::path& path, const AdalineWeightsFile& file) {
  const std::string text = weights_to_json(file);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw WeightsFileError(path.string() + ": cannot open for writing: " + std::strerror(errno));
  out << text;
  out.close();
  if (!out) throw WeightsFileError(path.string() + ": write failed: " + std::strerror(errno));
}

AdalineWeightsFile parse_weights_json(std::string_view text, std::string_view source,
                                      const WeightsExpectation& expected) {
  const FieldReader r(source);
  Json j;
  try {
    j = Json::parse(text.begin(), text.end());
  } catch (const std::exception& e) {
    throw WeightsFileError(std::string(source) + ": not valid JSON (truncated or corrupted?): " + e.what());
  }
  r.require_keys(j, "",
                 {"format", "version", "window", "dt", "nominal", "init", "training", "result", "weights"});
  if (r.string(j["format"], "format") != kWeightsFormatName) {
    r.fail("format",
           "is '" + j["format"].get<std::string>() + "', expected '" + std::string(kWeightsFormatName) +
               "' (not an ADALINE weights file)");
  }
  const auto version = r.integer(j["version"], "version", 0, std::numeric_limits<std::int64_t>::max());
  if (version != kWeightsFormatVersion) {
    r.fail("version",
           "is " + std::to_string(version) + ", this build reads version " +
               std::to_string(kWeightsFormatVersion));
  }
  AdalineWeightsFile file;
  const int window = static_cast<int>(r.integer(j["window"], "window", 3, kMaxWindow));
  const double dt = r.number(j["dt"], "dt");
  if (!(dt > 0.0)) r.fail("dt", "must be > 0 s");
  file.nominal = read_nominal(r, j["nominal"], dt);
  file.init = r.parsed(j["init"], "init", [](const std::string& s) { return parse_weight_init(s, "init"); });
  read_training(r, j["training"], file);
  read_result(r, j["result"], file.result);
  // Check the expectation before reading K numbers per row: the common mistake gets the clearest message.
  file.weights.resize(3, window);
  check_expectation(r, file, expected);
  file.weights = read_weights(r, j["weights"], window);
  return file;
}

AdalineWeightsFile load_weights_json(const std::filesystem::path& path, const WeightsExpectation& expected) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw WeightsFileError(path.string() + ": is a directory, not a weights file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw WeightsFileError(path.string() + ": cannot open weights file: " + std::strerror(errno));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw WeightsFileError(path.string() + ": read failed");
  return parse_weights_json(text, path.string(), expected);
}

}  // namespace accelid
