// accelid/estimate/estimator.hpp: the one run-time interface the command line and the evaluation use.
//
// Each estimator is a concrete class with `Estimate step(double alpha) noexcept` (one sample, taken dt after
// the previous one; NaN/Inf is a gap) and `void reset() noexcept`; those are what real-time code should call
// directly. `Estimator` type-erases them for tools that pick the method at run time: one virtual call per
// sample, nothing allocated. An estimator whose model can take the actual time since the previous sample
// (jittered time stamps, docs/time-stamps.md) also has `Estimate step(double alpha, double dt) noexcept`;
// the others run on the nominal grid, and Estimator::step(alpha, dt) ignores dt for them.
#pragma once

#include <concepts>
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
  /// Consumes one sample taken `dt` s after the previous one. Default: the nominal grid (dt ignored).
  virtual Estimate step(double alpha, double dt) noexcept {
    (void)dt;
    return step(alpha);
  }
  /// True when step(alpha, dt) uses dt (the estimator has its own timed step).
  virtual bool uses_sample_times() const noexcept { return false; }
  /// Back to the state right after construction.
  virtual void reset() noexcept = 0;
  /// Short method name ("kalman", "lsq", ...).
  virtual std::string_view name() const noexcept = 0;
};

/// Wraps a concrete estimator `T` (anything with step(double) and reset(); step(double, double) if it has one).
template <typename T>
class EstimatorAdapter final : public Estimator {
 public:
  template <typename... Args>
  explicit EstimatorAdapter(std::string name, Args&&... args)
      : name_(std::move(name)), estimator_(std::forward<Args>(args)...) {}
  Estimate step(double alpha) noexcept override { return estimator_.step(alpha); }
  Estimate step(double alpha, double dt) noexcept override {
    if constexpr (kTimed) {
      return estimator_.step(alpha, dt);
    } else {
      (void)dt;
      return estimator_.step(alpha);
    }
  }
  bool uses_sample_times() const noexcept override { return kTimed; }
  void reset() noexcept override { estimator_.reset(); }
  std::string_view name() const noexcept override { return name_; }
  T& get() noexcept { return estimator_; }
  const T& get() const noexcept { return estimator_; }

 private:
  static constexpr bool kTimed = requires(T & t, double a, double h) {
    { t.step(a, h) } -> std::same_as<Estimate>;
  };
  std::string name_;
  T estimator_;
};

template <typename T, typename... Args>
std::unique_ptr<Estimator> make_estimator(std::string name, Args&&... args) {
  return std::make_unique<EstimatorAdapter<T>>(std::move(name), std::forward<Args>(args)...);
}

}  // namespace accelid
