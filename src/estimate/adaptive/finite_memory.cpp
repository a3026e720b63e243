#include "accelid/estimate/adaptive/finite_memory.hpp"

#include "accelid/estimate/adaptive/covariance_kernels.hpp"

namespace accelid::adaptive {

double FiniteMemory::predict(const Jacobian& transition, const Covariance& process_noise, double ratio,
                             double r) noexcept {
  const double walk = ratio * offset_variance(r) + pending_inflation_;
  Covariance predicted;
  predict_covariance(transition, covariance_, process_noise, predicted);
  covariance_ = predicted;
  covariance_(kOffset, kOffset) += pending_inflation_;
  pending_inflation_ = 0.0;
  since_change_ += 1.0;
  return walk;
}

void FiniteMemory::update(const State& gain, double r) noexcept { joseph_update(gain, r, covariance_); }

}  // namespace accelid::adaptive
