#include "accelid/formats/weights_json.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <unistd.h>

#include "test_util.hpp"

namespace accelid {
namespace {

constexpr int kWindow = 20;
constexpr const char* kSource = "trained.json";

AdalineWeightsFile sample_file() {
  AdalineWeightsFile f;
  f.nominal = {.omega0 = 0.1, .xi = 0.005, .dt = 1.0, .units = AngleUnit::kArcsec};
  f.init = WeightInit::kLeastSquares;
  f.training.gamma = 0.05;
  f.training.eps = 1e-9;
  f.training.max_epochs = 20;
  f.training.stopping = StoppingRule::kValidation;
  f.training.sigma_dk = 1.0;
  f.training.reference_variance = 0.25;
  f.training.patience = 3;
  f.training.min_relative_improvement = 1e-3;
  f.training.neurons = kNeuronP | kNeuronS;
  f.training.shuffle = false;
  f.training.seed = std::numeric_limits<std::uint64_t>::max();  // the full unsigned range survives
  f.training_windows = 3000;
  f.validation_windows = 1000;
  f.result.epochs = 3;
  f.result.updates = 9000;
  f.result.neurons = kNeuronP;
  f.result.train_mse = 0.0123;
  f.result.validation_mse = std::numeric_limits<double>::quiet_NaN();  // "no validation set" -> null
  f.result.bound = 1.0 / 126.0;
  f.result.reason = StopReason::kReachedBound;
  f.result.status = Status::kOk;
  std::mt19937_64 rng(77);
  std::normal_distribution<double> normal(0.0, 1.0);
  f.weights.resize(3, kWindow);
  for (int i = 0; i < 3; ++i) {
    // Values that need all 17 significant digits, tiny and huge exponents, and a negative zero.
    for (int j = 0; j < kWindow; ++j) f.weights(i, j) = normal(rng) * std::pow(10.0, (j % 7) * 50 - 150);
  }
  f.weights(0, 0) = 1.0 / 3.0;
  f.weights(1, 1) = -0.0;
  f.weights(2, 2) = std::numeric_limits<double>::denorm_min();
  return f;
}

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "accelid_" + std::to_string(::getpid()) + "_" + name;
}

/// The message of the WeightsFileError that parsing `text` throws ("" if none).
std::string load_error(const std::string& text, const WeightsExpectation& expected = {}) {
  try {
    parse_weights_json(text, kSource, expected);
  } catch (const WeightsFileError& e) { return e.what(); }
  return {};
}

/// `text` with the first occurrence of `from` replaced (the test fails if there is none).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the file";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

/// The span of the first number in the array of neuron `row` ("alpha_p", ...).
std::pair<std::size_t, std::size_t> first_weight(const std::string& text, const std::string& row) {
  const std::size_t open = text.find('[', text.find("\"" + row + "\": ["));
  const std::size_t begin = text.find_first_not_of(" \n", open + 1);
  return {begin, text.find(',', begin) - begin};
}

TEST(WeightsJson, RoundTripIsExact) {
  const AdalineWeightsFile original = sample_file();
  const std::string path = temp_path("round_trip.json");
  save_weights_json(path, original);
  const AdalineWeightsFile loaded = load_weights_json(path, {.window = kWindow, .dt = 1.0});
  std::filesystem::remove(path);

  ASSERT_EQ(loaded.weights.rows(), 3);
  ASSERT_EQ(loaded.window(), kWindow);
  // Bit for bit, including the sign of zero and the denormal.
  EXPECT_EQ(std::memcmp(loaded.weights.data(), original.weights.data(), sizeof(double) * 3 * kWindow), 0);
  EXPECT_EQ(loaded.nominal.omega0, original.nominal.omega0);
  EXPECT_EQ(loaded.nominal.xi, original.nominal.xi);
  EXPECT_EQ(loaded.nominal.dt, original.nominal.dt);
  EXPECT_EQ(loaded.nominal.equilibrium, original.nominal.equilibrium);
  EXPECT_EQ(loaded.nominal.units, original.nominal.units);
  EXPECT_EQ(loaded.init, original.init);
  const TrainingOptions& a = loaded.training;
  const TrainingOptions& b = original.training;
  EXPECT_EQ(a.gamma, b.gamma);
  EXPECT_EQ(a.eps, b.eps);
  EXPECT_EQ(a.max_epochs, b.max_epochs);
  EXPECT_EQ(a.stopping, b.stopping);
  EXPECT_EQ(a.sigma_dk, b.sigma_dk);
  EXPECT_EQ(a.reference_variance, b.reference_variance);
  EXPECT_EQ(a.patience, b.patience);
  EXPECT_EQ(a.min_relative_improvement, b.min_relative_improvement);
  EXPECT_EQ(a.neurons, b.neurons);
  EXPECT_EQ(a.shuffle, b.shuffle);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(loaded.training_windows, original.training_windows);
  EXPECT_EQ(loaded.validation_windows, original.validation_windows);
  EXPECT_EQ(loaded.result.epochs, original.result.epochs);
  EXPECT_EQ(loaded.result.updates, original.result.updates);
  EXPECT_EQ(loaded.result.neurons, original.result.neurons);
  EXPECT_EQ(loaded.result.train_mse, original.result.train_mse);
  EXPECT_TRUE(std::isnan(loaded.result.validation_mse));
  EXPECT_EQ(loaded.result.bound, original.result.bound);
  EXPECT_EQ(loaded.result.reason, original.result.reason);
  EXPECT_EQ(loaded.result.status, original.result.status);
  // Writing what was read gives the same text: nothing is lost or reformatted.
  EXPECT_EQ(weights_to_json(loaded), weights_to_json(original));
}

TEST(WeightsJson, RejectsAFileMadeForAnotherWindowOrSampling) {
  const std::string text = weights_to_json(sample_file());
  const std::string wrong_k = load_error(text, {.window = 1257});
  EXPECT_NE(wrong_k.find(kSource), std::string::npos) << wrong_k;
  EXPECT_NE(wrong_k.find("field 'window'"), std::string::npos) << wrong_k;
  EXPECT_NE(wrong_k.find("K = 1257"), std::string::npos) << wrong_k;
  const std::string wrong_dt = load_error(text, {.window = kWindow, .dt = 0.1});
  EXPECT_NE(wrong_dt.find("field 'dt'"), std::string::npos) << wrong_dt;
  EXPECT_NE(wrong_dt.find("0.1"), std::string::npos) << wrong_dt;
  // A dt read back from a CSV time column may differ in the last digits: accepted within the tolerance.
  EXPECT_EQ(load_error(text, {.window = kWindow, .dt = 1.0 + 1e-12}), "");
}

TEST(WeightsJson, CorruptedFilesAreRejectedNamingTheField) {
  const std::string good = weights_to_json(sample_file());
  ASSERT_EQ(load_error(good), "");
  const auto [w_at, w_len] = first_weight(good, "alpha_c");
  std::string bad_weight_string = good;
  bad_weight_string.replace(w_at, w_len, "\"x\"");
  std::string null_weight = good;
  null_weight.replace(w_at, w_len, "null");
  std::string huge_weight = good;
  huge_weight.replace(w_at, w_len, "1e999");
  std::string missing_weight = good;
  const auto [s_at, s_len] = first_weight(good, "alpha_s");
  missing_weight.erase(s_at, s_len + 1);  // the number and its comma

  struct Case {
    const char* what;
    std::string text;
    const char* expected;  // a piece of the message
  };
  const Case cases[] = {
      {"truncated", good.substr(0, good.size() / 2), "not valid JSON"},
      {"empty", "", "not valid JSON"},
      {"NaN literal", replaced(good, "\"gamma\": 0.05", "\"gamma\": NaN"), "not valid JSON"},
      {"not an object", "[1, 2, 3]", "the document: must be an object"},
      {"other format", replaced(good, "accelid-adaline-weights", "accelid-kalman"), "field 'format'"},
      {"newer version", replaced(good, "\"version\": 1", "\"version\": 2"), "field 'version'"},
      {"fractional window", replaced(good, "\"window\": 20", "\"window\": 20.5"),
       "field 'window': must be an integer"},
      {"tiny window", replaced(good, "\"window\": 20", "\"window\": 2"), "field 'window'"},
      {"bad dt", replaced(good, "\"dt\": 1.0", "\"dt\": -1.0"), "field 'dt'"},
      {"missing field", replaced(good, "\"xi\": 0.005,", ""), "field 'nominal.xi': is missing"},
      {"unknown field", replaced(good, "{\n", "{\n  \"comment\": \"hand-edited\",\n"), "field 'comment'"},
      {"bad unit", replaced(good, "\"arcsec\"", "\"furlong\""), "field 'nominal.units'"},
      {"bad nominal", replaced(good, "\"omega0\": 0.1", "\"omega0\": 0.0"), "field 'nominal': omega0"},
      {"gamma out of range", replaced(good, "\"gamma\": 0.05", "\"gamma\": 1.5"), "field 'training': gamma"},
      {"gamma as text", replaced(good, "\"gamma\": 0.05", "\"gamma\": \"0.05\""),
       "field 'training.gamma': must be a number"},
      {"negative seed", replaced(good, "\"seed\": 18446744073709551615", "\"seed\": -1"),
       "field 'training.seed'"},
      {"duplicate neuron", replaced(good, "\"alpha_s\"\n", "\"alpha_p\"\n"), "field 'training.neurons[1]'"},
      {"bad stop reason", replaced(good, "reached_bound", "bored"), "field 'result.stop_reason'"},
      {"negative error", replaced(good, "\"train_mse\": 0.0123", "\"train_mse\": -0.0123"),
       "field 'result.train_mse'"},
      {"weight is text", bad_weight_string, "field 'weights.alpha_c[0]': must be a number"},
      {"weight is null", null_weight, "field 'weights.alpha_c[0]'"},
      {"weight overflows", huge_weight, "number overflow parsing '1e999'"},
      {"weight missing", missing_weight, "field 'weights.alpha_s': has 19 weights, but window = 20"},
  };
  for (const Case& c : cases) {
    const std::string message = load_error(c.text);
    EXPECT_NE(message.find(kSource), std::string::npos) << c.what << ": '" << message << "'";
    EXPECT_NE(message.find(c.expected), std::string::npos) << c.what << ": '" << message << "'";
  }
}

TEST(WeightsJson, FileErrorsNameThePath) {
  const std::string missing = temp_path("does_not_exist.json");
  try {
    load_weights_json(missing);
    ADD_FAILURE() << "a missing file loaded";
  } catch (const WeightsFileError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string truncated = temp_path("truncated.json");
  {
    const std::string text = weights_to_json(sample_file());
    std::ofstream(truncated) << text.substr(0, text.size() - 10);
  }
  try {
    load_weights_json(truncated);
    ADD_FAILURE() << "a truncated file loaded";
  } catch (const WeightsFileError& e) {
    EXPECT_NE(std::string(e.what()).find(truncated), std::string::npos) << e.what();
  }
  std::filesystem::remove(truncated);
  EXPECT_THROW(save_weights_json(temp_path("no_such_dir/w.json"), sample_file()), WeightsFileError);
}

TEST(WeightsJson, RefusesToWriteNonFiniteWeights) {
  AdalineWeightsFile f = sample_file();
  f.weights(2, 5) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(weights_to_json(f), WeightsFileError);
}

}  // namespace
}  // namespace accelid
