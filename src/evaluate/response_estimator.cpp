#include "accelid/evaluate/response_estimator.hpp"

#include <stdexcept>

namespace accelid {

std::function<std::unique_ptr<Estimator>()> response_estimator(const Scenario& scenario, Method method,
                                                               const ResponseMethodOptions& f) {
  const bool adaptive_flags = f.memory_periods || f.memory_s || f.change_threshold || f.memory != "finite";
  if (method != Method::kAdaptive && (adaptive_flags || f.alpha_p_walk != 0.0)) {
    throw std::invalid_argument(
        "--memory, --memory-periods, --memory-s, --change-threshold and --alpha-p-walk are "
        "for --method adaptive");
  }
  if (method != Method::kKalman && f.q_r != 0.0) throw std::invalid_argument("--q-r is for --method kalman");
  MethodOptions mo;
  mo.window_periods = f.window_periods;
  mo.kalman_q_r = f.q_r;
  mo.adaptive_alpha_p_walk = f.alpha_p_walk;
  const auto factory = std::make_shared<const MethodFactory>(scenario, std::vector<Method>{method}, mo);
  if (method != Method::kAdaptive || !adaptive_flags)
    return [factory, method] { return factory->make(method); };
  // The factory's configuration (evaluate/methods.hpp) plus the memory flags.
  EstimatorSettings settings;
  settings.adaptive.noise_std = factory->sigma();
  settings.adaptive.alpha_p_walk = f.alpha_p_walk;
  if (f.memory_periods) settings.adaptive.memory_periods = *f.memory_periods;
  if (f.memory_s) settings.adaptive.memory_s = *f.memory_s;
  if (f.change_threshold) settings.adaptive.change_threshold = *f.change_threshold;
  settings.adaptive.memory_whole = f.memory == "whole";
  const OscillatorParameters p = scenario.assumed_parameters();
  (void)make_estimator(method, p,
                       settings);  // validates the options (std::invalid_argument naming the field)
  return [settings, p, method] { return make_estimator(method, p, settings); };
}

}  // namespace accelid
