// accelid/formats/weights_json.hpp: the ADALINE weights file (`accelid train` writes it, `accelid estimate
// --method adaline --weights FILE` reads it).
//
// Layout (format "accelid-adaline-weights", version 1; every field is required):
//   {
//     "format": "accelid-adaline-weights", "version": 1,
//     "window": K, "dt": 0.1,
//     "nominal": {"omega0": 0.1, "xi": 0.005, "equilibrium": "stable", "units": "arcsec"},
//     "init": "lsq" | "zero",
//     "training": {"gamma", "eps", "max_epochs", "stopping": "validation" | "paper", "sigma_dk",
//                  "reference_variance", "patience", "min_relative_improvement", "neurons": ["alpha_p", ...],
//                  "shuffle", "seed", "training_windows", "validation_windows"},
//     "result": {"epochs", "updates", "neurons": [...], "train_mse", "validation_mse", "bound",
//                "stop_reason", "status"},
//     "weights": {"alpha_p": [K numbers], "alpha_c": [K numbers], "alpha_s": [K numbers]}
//   }
// Column K-1 of each weight row multiplies the newest sample. Numbers are written in the shortest form
// that reads back to the same double, so a save/load round trip is exact. A NaN error ("no validation
// set") is written as null; weights must be finite.
//
// Loading checks every field: presence, JSON type, integer ranges, finiteness, array sizes (3 rows of K),
// the format name and version, the nominal parameters (parameters.hpp) and the training settings
// (adaline_training.hpp). It rejects a file made for another K or dt than the caller expects. Every failure
// throws WeightsFileError with "<file>: field '<path>': <problem>"; a malformed or truncated file gives
// the parser's position, never a crash.
#pragma once

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/adaline/adaline_training.hpp"
#include "accelid/model/parameters.hpp"

namespace accelid {

inline constexpr std::string_view kWeightsFormatName = "accelid-adaline-weights";
inline constexpr int kWeightsFormatVersion = 1;

/// Everything a weights file holds.
struct AdalineWeightsFile {
  OscillatorParameters nominal{};  ///< nominal parameters; nominal.dt is the file's "dt"
  WeightInit init = WeightInit::kLeastSquares;  ///< how the weights started
  TrainingOptions training{};  ///< the settings used
  std::size_t training_windows = 0;
  std::size_t validation_windows = 0;
  TrainingResult result{};  ///< epochs, final errors and why training stopped
  AdalineWeights weights;  ///< 3 x K

  int window() const noexcept { return static_cast<int>(weights.cols()); }
};

/// What the caller needs the file to be made for; 0 = accept any.
struct WeightsExpectation {
  int window = 0;  ///< K, samples
  double dt = 0.0;  ///< sampling interval, s
  double dt_relative_tolerance = 1e-9;  ///< |dt_file - dt| <= this * dt (dt read back from a CSV time column)
};

/// Thrown for any problem with a weights file; the message names the file and the field.
class WeightsFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The JSON text of `file` (throws WeightsFileError if the weights are not 3 x K finite numbers).
std::string weights_to_json(const AdalineWeightsFile& file);
/// Writes weights_to_json(file) to `path`; throws WeightsFileError naming the path on an I/O error.
void save_weights_json(const std::filesystem::path& path, const AdalineWeightsFile& file);
/// Parses and checks `text`; `source` names it in messages.
AdalineWeightsFile parse_weights_json(std::string_view text, std::string_view source,
                                      const WeightsExpectation& expected = {});
/// Reads, parses and checks the file at `path`.
AdalineWeightsFile load_weights_json(const std::filesystem::path& path,
                                     const WeightsExpectation& expected = {});

}  // namespace accelid
