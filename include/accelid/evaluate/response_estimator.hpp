// accelid/evaluate/response_estimator.hpp: the estimator whose response `accelid response` measures
// (response.hpp): the method's configuration of MethodFactory (methods.hpp) plus the options it is given.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "accelid/estimate/estimator.hpp"
#include "accelid/estimate/registry.hpp"
#include "accelid/evaluate/methods.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid {

/// The options of the measured method; the names in messages are the flags of `accelid response`.
struct ResponseMethodOptions {
  double window_periods = MethodOptions{}.window_periods;  ///< lsq, adaline: window, damped periods
  double q_r = 0.0;  ///< kalman: random-walk variance of alpha_P per step
  /// adaptive: alpha_P memory (damped periods, s), change detector's h; not given: the factory's.
  std::optional<double> memory_periods, memory_s, change_threshold;
  std::string memory = "finite";  ///< adaptive: finite | whole
  double alpha_p_walk = 0.0;  ///< adaptive: extra random walk of alpha_P
};

/// A maker of fresh estimators of `method` for `scenario` (thread-safe, independent of `scenario`'s lifetime).
/// std::invalid_argument naming the flag for an option of another method or a bad option.
std::function<std::unique_ptr<Estimator>()> response_estimator(const Scenario& scenario, Method method,
                                                               const ResponseMethodOptions& options);

}  // namespace accelid
