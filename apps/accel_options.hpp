// apps/accel_options.hpp: the --accel* options of `accelid estimate` (accel, accel_std columns, every method).
#pragma once

#include <optional>
#include <string>

#include "accelid/model/acceleration.hpp"
#include "cli_common.hpp"

namespace accelid::cli {

struct AccelFlags {
  std::string file;  ///< --accel cal.json
  std::optional<double> scale, bias, k2, g;
  std::string model;  ///< --accel-model (empty: not given)
  std::string units;  ///< --accel-units (empty: the file's, or m/s2)
};

/// Adds --accel, --accel-scale, --accel-bias, --accel-k2, --accel-model, --accel-units, --accel-g.
void add_accel_options(CLI::App& cmd, AccelFlags& flags);

/// The model the flags describe, or nullopt when none of them is given. CliError naming the flag for a
/// conflicting or incomplete set (code 2), an unreadable file (3) or a bad file (1; units mismatch: 2).
std::optional<AccelerationModel> accel_model_from(const AccelFlags& flags, AngleUnit signal_units);

}  // namespace accelid::cli
