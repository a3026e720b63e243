// apps/accel_options.hpp: the --accel* options of `accelid estimate` (accel, accel_std columns, every method):
// the flags of an AccelerationSpec (accelid/pipeline/acceleration_spec.hpp).
#pragma once

#include "accelid/pipeline/acceleration_spec.hpp"
#include "cli_common.hpp"

namespace accelid::cli {

/// Adds --accel, --accel-scale, --accel-bias, --accel-k2, --accel-model, --accel-units, --accel-g.
void add_accel_options(CLI::App& cmd, AccelerationSpec& flags);

}  // namespace accelid::cli
