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
  if (coloured_) {
    // P_u- = F P_u F^T, c_u- = phi F c_u, v_u- = phi^2 v_u + 1 - phi^2, over `ratio` nominal samples.
    const double phi = ratio == 1.0 ? ar_phi_ : std::pow(ar_phi_, ratio);
    predict_covariance(transition, unit_, Covariance::Zero(), predicted);
    unit_ = predicted;
    unit_cross_ = phi * (transition * unit_cross_);
    unit_variance_ = phi * phi * unit_variance_ + (1.0 - phi * phi);
  }
  return walk;
}

void FiniteMemory::update(const State& gain, double r) noexcept {
  white_innovation_variance_ =
      covariance_(kAngle, kAngle) + 2.0 * covariance_(kAngle, kOffset) + covariance_(kOffset, kOffset) + r;
  joseph_update(gain, r, covariance_);
  if (!coloured_) {
    unit_innovation_variance_ = 0.0;
    return;
  }
  saved_unit_ = unit_;
  saved_unit_cross_ = unit_cross_;
  const double h_c = unit_cross_(kAngle) + unit_cross_(kOffset);
  unit_innovation_variance_ = unit_(kAngle, kAngle) + 2.0 * unit_(kAngle, kOffset) + unit_(kOffset, kOffset) +
      unit_variance_ + 2.0 * h_c;
  // P_u = A P_u- A^T + K v_u K^T - d K^T - K d^T, d = A c_u- = c_u- - K (H c_u-); c_u = d - K v_u.
  joseph_update(gain, unit_variance_, unit_);
  const State d = unit_cross_ - gain * h_c;
  const Covariance correlation = d * gain.transpose();
  unit_ -= correlation + correlation.transpose();
  unit_cross_ = d - gain * unit_variance_;
}

}  // namespace accelid::adaptive
