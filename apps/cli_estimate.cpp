// accelid estimate: placeholder until the estimators land.
#include "cli_common.hpp"

namespace accelid::cli {
void add_estimate_command(CLI::App&) {}
}  // namespace accelid::cli
