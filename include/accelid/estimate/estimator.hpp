// accelid/estimate/estimator.hpp: the one run-time interface the command line and the evaluation use.
//
// Each estimator is a concrete class with `Estimate step(double alpha) noexcept` (one sample, taken dt after
// the previous one; NaN/Inf is a gap) and `void reset() noexcept`; those are what real-time code should call
// directly. `Estimator` type-erases them for tools that pick the method at run time: one virtual call per
// sample, nothing allocated.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <utility>

#include "accelid/types.hpp"

namespace accelid {

class Estimator {
 public:
  virtual ~Estimator() = default;
  /// Consumes one sample (signal units; NaN/Inf = gap) and returns the estimate at that sample.
  virtual Estimate step(double alpha) noexcept = 0;
  /// Back to the state right after construction.
  virtual void reset() noexcept = 0;
  /// Short method name ("kalman", "lsq", ...).
  virtual std::string_view name() const noexcept = 0;
};

/// Wraps a concrete estimator `T` (anything with step(double) and reset()).
template <typename T>
class EstimatorAdapter final : public Estimator {
 public:
  template <typename... Args>
  explicit EstimatorAdapter(std::string name, Args&&... args)
      : name_(std::move(name)), estimator_(std::forward<Args>(args)...) {}
  Estimate step(double alpha) noexcept override { return estimator_.step(alpha); }
  void reset() noexcept override { estimator_.reset(); }
  std::string_view name() const noexcept override { return name_; }
  T& get() noexcept { return estimator_; }
  const T& get() const noexcept { return estimator_; }

 private:
  std::string name_;
  T estimator_;
};

template <typename T, typename... Args>
std::unique_ptr<Estimator> make_estimator(std::string name, Args&&... args) {
  return std::make_unique<EstimatorAdapter<T>>(std::move(name), std::forward<Args>(args)...);
}

}  // namespace accelid
