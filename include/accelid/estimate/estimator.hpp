// accelid/estimate/estimator.hpp: the streaming-estimator concept and the one run-time interface the command
// line, the evaluation and Python use.
//
// Each estimator is a concrete class that satisfies StreamingEstimator: `Estimate step(double alpha) noexcept`
// (one sample, taken dt after the previous one; NaN/Inf is a gap) and `void reset() noexcept`; those are what
// real-time code should call directly. `Estimator` type-erases them for tools that pick the method at run time
// (estimate/registry.hpp builds one from a method name and options): one virtual call per sample, nothing
// allocated.
//
// Method-specific abilities are optional hooks of the interface with a neutral default, so that no caller
// needs to know the concrete type behind an Estimator:
//   extra_outputs()         values beyond Estimate, with their column names (the LSQ's amplitudes at t = 0);
//   step_with_reference()   a step that also learns from a reference (Z where known: the ADALINE's --adapt);
//   identifies_parameters() Estimate::omega0/xi are estimated (the adaptive estimator);
//   can_smooth(), smooth()  a whole-record (batch) estimate from all samples (the adaptive smoother);
//   startup_samples()       the length of a start-up batch, if the method has one.
// EstimatorAdapter<T> provides the first two when T has the matching members (the concepts below); the
// registry's adapters provide the others. An estimator whose model can take the actual time since the previous
// sample (jittered time stamps, docs/time-stamps.md) satisfies TimedStreamingEstimator; Estimator::step(alpha,
// dt) forwards to it, and ignores dt (the nominal grid) for the others.
#pragma once

#include <cassert>
#include <concepts>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "accelid/estimate/consistency_monitor.hpp"
#include "accelid/types.hpp"

namespace accelid {

/// One sample in, one Estimate out, no exception, no allocation (tested per estimator); reset() goes back to
/// the state right after construction.
template <typename T>
concept StreamingEstimator = requires(T& e, double alpha) {
  { e.step(alpha) }
  noexcept->std::same_as<Estimate>;
  { e.reset() }
  noexcept;
};

/// A streaming estimator that also takes samples on an irregular time grid: step(alpha, dt) with the time
/// since the previous sample.
template <typename T>
concept TimedStreamingEstimator = StreamingEstimator<T> && requires(T& e, double alpha, double dt) {
  { e.step(alpha, dt) }
  noexcept->std::same_as<Estimate>;
};

/// A streaming estimator that learns online from a reference (alpha_P, alpha_C, alpha_S; NaN entries are
/// unknown and not learnt from), returning the a-priori estimate.
template <typename T>
concept ReferenceLearningEstimator = StreamingEstimator<T> && requires(T& e, double alpha, const Vector3& z) {
  { e.step_with_reference(alpha, z) }
  noexcept->std::same_as<Estimate>;
};

/// A streaming estimator with method-specific outputs: `T::kExtraOutputs` (their names, a fixed-size array of
/// string_view) and extra_outputs(t, estimate, out) writing one value per name.
template <typename T>
concept ExtraOutputEstimator = StreamingEstimator<T> &&
    requires(const T& e, double t, const Estimate& est, std::span<double> out) {
  {std::span<const std::string_view>(T::kExtraOutputs)};
  { e.extra_outputs(t, est, out) }
  noexcept;
};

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

  /// Block form: out[i] = step(alpha[i]). Requires out.size() == alpha.size().
  void run(std::span<const double> alpha, std::span<Estimate> out) noexcept {
    assert(alpha.size() == out.size() && "Estimator::run: output span must match the input span");
    for (std::size_t i = 0; i < alpha.size(); ++i) out[i] = step(alpha[i]);
  }

  /// Names of the method-specific outputs (empty for most methods).
  virtual std::span<const std::string_view> extra_output_names() const noexcept { return {}; }
  /// Writes the method-specific outputs of `estimate`, the estimate at time `t` (s), one per name.
  virtual void extra_outputs(double /*t*/, const Estimate& /*estimate*/,
                             std::span<double> /*out*/) const noexcept {}
  /// True when the method learns online from a reference (step_with_reference()).
  virtual bool learns_from_reference() const noexcept { return false; }
  /// As step(alpha), then learns from the finite entries of `reference` (methods that learn online; the others
  /// ignore it).
  virtual Estimate step_with_reference(double alpha, const Vector3& /*reference*/) noexcept {
    return step(alpha);
  }
  /// True when Estimate::omega0, omega0_std, xi, xi_std are estimated (not NaN by design).
  virtual bool identifies_parameters() const noexcept { return false; }
  /// True when smooth() is available.
  virtual bool can_smooth() const noexcept { return false; }
  /// The whole-record estimate (one Estimate per sample, from all the samples) by a method that has one, with
  /// the estimator's configuration; the streaming state is not touched. Throws std::logic_error otherwise.
  virtual std::vector<Estimate> smooth(std::span<const double> /*alpha*/) const {
    throw std::logic_error(std::string(name()) + ": this method has no whole-record smoother");
  }
  /// Samples of the start-up batch a method collects before its first estimate; 0 when it has none.
  virtual long long startup_samples() const noexcept { return 0; }
  /// The estimator's consistency test (consistency_monitor.hpp), nullptr if it has none.
  virtual const ConsistencyMonitor* consistency_monitor() const noexcept { return nullptr; }
};

/// Wraps a concrete estimator `T`. Not final: a registry adapter may add hooks T itself does not have.
template <StreamingEstimator T>
class EstimatorAdapter : public Estimator {
 public:
  template <typename... Args>
  explicit EstimatorAdapter(std::string name, Args&&... args)
      : name_(std::move(name)), estimator_(std::forward<Args>(args)...) {}
  Estimate step(double alpha) noexcept final { return estimator_.step(alpha); }
  Estimate step(double alpha, double dt) noexcept final {
    if constexpr (TimedStreamingEstimator<T>) {
      return estimator_.step(alpha, dt);
    } else {
      (void)dt;
      return estimator_.step(alpha);
    }
  }
  bool uses_sample_times() const noexcept final { return TimedStreamingEstimator<T>; }
  void reset() noexcept final { estimator_.reset(); }
  std::string_view name() const noexcept final { return name_; }
  T& get() noexcept { return estimator_; }
  const T& get() const noexcept { return estimator_; }

  std::span<const std::string_view> extra_output_names() const noexcept final {
    if constexpr (ExtraOutputEstimator<T>) {
      return T::kExtraOutputs;
    } else {
      return {};
    }
  }
  void extra_outputs(double t, const Estimate& estimate, std::span<double> out) const noexcept final {
    if constexpr (ExtraOutputEstimator<T>) estimator_.extra_outputs(t, estimate, out);
  }
  const ConsistencyMonitor* consistency_monitor() const noexcept override {
    if constexpr (requires(const T& t) {
                    { t.monitor() } -> std::convertible_to<const ConsistencyMonitor&>;
                  }) {
      return &estimator_.monitor();
    } else {
      return nullptr;
    }
  }
  bool learns_from_reference() const noexcept final { return ReferenceLearningEstimator<T>; }
  Estimate step_with_reference(double alpha, const Vector3& reference) noexcept final {
    if constexpr (ReferenceLearningEstimator<T>) {
      return estimator_.step_with_reference(alpha, reference);
    } else {
      return estimator_.step(alpha);
    }
  }

 private:
  std::string name_;
  T estimator_;
};

template <typename T, typename... Args>
std::unique_ptr<Estimator> make_estimator(std::string name, Args&&... args) {
  return std::make_unique<EstimatorAdapter<T>>(std::move(name), std::forward<Args>(args)...);
}

}  // namespace accelid
