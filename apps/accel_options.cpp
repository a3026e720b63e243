#include "accel_options.hpp"

namespace accelid::cli {

void add_accel_options(CLI::App& cmd, AccelerationSpec& f) {
  auto* group = cmd.add_option_group("acceleration", "Acceleration columns accel, accel_std (every method)");
  group->add_option("--accel", f.file,
                    "Calibration JSON from `accelid calibrate` (model, K, bias, covariance)");
  group->add_option(
      "--accel-scale", f.scale,
      "Scale factor K: linear, signal units per acceleration unit; pendulum, signal units per rad "
      "(default: nominal)");
  group->add_option("--accel-bias", f.bias, "Bias (alpha_P at a = 0), signal units (default 0)");
  group->add_option("--accel-k2", f.k2,
                    "Linear model's second-order term K2, signal units per unit^2 (default 0)");
  group
      ->add_option("--accel-model", f.model,
                   "linear: alpha_P - bias = K a + K2 a^2 | pendulum: alpha_P - bias = "
                   "K atan(a / g)")
      ->check(CLI::IsMember({"linear", "pendulum"}));
  group
      ->add_option("--accel-units", f.units,
                   "Units of accel: m/s2 | mGal | ug | g (default: the file's, or m/s2)")
      ->check(CLI::IsMember({"m/s2", "mGal", "ug", "g"}));
  group->add_option("--accel-g", f.g, "Pendulum model's g, m/s2 (default 9.80665)");
}

}  // namespace accelid::cli
