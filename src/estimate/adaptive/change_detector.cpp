#include "accelid/estimate/adaptive/change_detector.hpp"

#include <algorithm>
#include <cmath>

namespace accelid::adaptive {

void ChangeDetector::reset() noexcept {
  up_ = down_ = 0.0;
  run_up_ = run_sum_up_ = run_down_ = run_sum_down_ = 0.0;
  shift_ = 0.0;
}

bool ChangeDetector::push(double v_in, double variance_ratio) noexcept {
  const double v = std::clamp(v_in, -clip_, clip_);
  const double w = variance_ratio > 1.0 ? v / std::sqrt(variance_ratio) : v;
  const auto accumulate = [&](double& sum, double& run, double& run_sum, double signed_w, double signed_v) {
    if (sum == 0.0) run = run_sum = 0.0;
    sum = std::max(0.0, sum + signed_w - drift_);
    run += 1.0;
    run_sum += signed_v;
  };
  accumulate(up_, run_up_, run_sum_up_, w, v);
  accumulate(down_, run_down_, run_sum_down_, -w, -v);
  const bool up = up_ > threshold_;
  if (!up && !(down_ > threshold_)) return false;
  shift_ = up ? run_sum_up_ / run_up_ : -(run_sum_down_ / run_down_);
  up_ = down_ = 0.0;
  return true;
}

}  // namespace accelid::adaptive
