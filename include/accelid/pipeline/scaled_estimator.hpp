// accelid/pipeline/scaled_estimator.hpp: a signal in units that are not an angle (--units NAME --signal-scale S, or
// --units linear): the estimator runs on alpha S (radians, for equation (1)'s sin), and its alpha_P,
// alpha_C, alpha_S and alpha_p_std are divided by S again, so every output stays in the input's units.
// w0, xi and the NIS do not depend on the scale.
#pragma once

#include <memory>
#include <vector>

#include "accelid/estimate/estimator.hpp"

namespace accelid {

class ScaledEstimator final : public Estimator {
 public:
  ScaledEstimator(std::unique_ptr<Estimator> inner, double radians_per_unit)
      : inner_(std::move(inner)), scale_(radians_per_unit) {}
  Estimate step(double alpha) noexcept override { return back(inner_->step(alpha * scale_)); }
  Estimate step(double alpha, double dt) noexcept override { return back(inner_->step(alpha * scale_, dt)); }
  bool uses_sample_times() const noexcept override { return inner_->uses_sample_times(); }
  void reset() noexcept override { inner_->reset(); }
  std::string_view name() const noexcept override { return inner_->name(); }
  std::span<const std::string_view> extra_output_names() const noexcept override {
    return inner_->extra_output_names();
  }
  void extra_outputs(double t, const Estimate& estimate, std::span<double> out) const noexcept override {
    inner_->extra_outputs(t, estimate, out);
  }
  bool learns_from_reference() const noexcept override { return inner_->learns_from_reference(); }
  Estimate step_with_reference(double alpha, const Vector3& reference) noexcept override {
    return back(inner_->step_with_reference(alpha * scale_, reference * scale_));
  }
  bool identifies_parameters() const noexcept override { return inner_->identifies_parameters(); }
  bool can_smooth() const noexcept override { return inner_->can_smooth(); }
  std::vector<Estimate> smooth(std::span<const double> alpha) const override {
    std::vector<double> scaled(alpha.begin(), alpha.end());
    for (double& a : scaled) a *= scale_;
    std::vector<Estimate> out = inner_->smooth(scaled);
    for (Estimate& e : out) e = back(e);
    return out;
  }
  long long startup_samples() const noexcept override { return inner_->startup_samples(); }
  /// The innovations are scale-free: the whiteness and NIS tests of the inner estimator apply as they are.
  const ConsistencyMonitor* consistency_monitor() const noexcept override {
    return inner_->consistency_monitor();
  }

 private:
  Estimate back(Estimate e) const noexcept {
    e.alpha_p /= scale_;
    e.alpha_c /= scale_;
    e.alpha_s /= scale_;
    e.alpha_p_std /= scale_;
    return e;
  }
  std::unique_ptr<Estimator> inner_;
  double scale_;
};

}  // namespace accelid
