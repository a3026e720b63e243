#include "accelid/estimate/adaptive/finite_memory.hpp"

#include "accelid/estimate/adaptive/covariance_kernels.hpp"

namespace accelid::adaptive {

void FiniteMemory::start_candidates() noexcept {
  white_lag_cross_.setZero();
  measured_lag_state_ = 0.0;
  white_lag_power_ = 0.0;
  for (Candidate& c : candidates_) {
    c.unit.setZero();
    c.cross.setZero();
    c.variance = 1.0;  // the AR(1) state starts stationary, uncorrelated with the error
    c.lag_cross.setZero();
    c.lag_ar = 0.0;
  }
}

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
    // Over `ratio` nominal samples: P_u- = F P_u F^T, c_u- = phi F c_u, v_u- = phi^2 v_u + 1 - phi^2, and the
    // lag sum's cross terms m- = beta F m, n- = beta phi n, g- = beta g.
    const double beta = ratio == 1.0 ? lag_discount_ : std::pow(lag_discount_, ratio);
    measured_lag_state_ *= beta;
    white_lag_power_ *= beta * beta;
    white_lag_cross_ = beta * (transition * white_lag_cross_);
    for (Candidate& c : candidates_) {
      const double phi = ratio == 1.0 ? c.phi : std::pow(c.phi, ratio);
      predict_covariance(transition, c.unit, Covariance::Zero(), predicted);
      c.unit = predicted;
      c.cross = phi * (transition * c.cross);
      c.variance = phi * phi * c.variance + (1.0 - phi * phi);
      c.lag_cross = beta * (transition * c.lag_cross);
      c.lag_ar *= beta * phi;
    }
  }
  return walk;
}

void FiniteMemory::update(const State& gain, double r, double innovation) noexcept {
  const double h_p_h =
      covariance_(kAngle, kAngle) + 2.0 * covariance_(kAngle, kOffset) + covariance_(kOffset, kOffset);
  white_innovation_variance_ = h_p_h + r;
  if (!coloured_) {
    joseph_update(gain, r, covariance_);
    return;
  }
  const State p_ht = covariance_.col(kAngle) + covariance_.col(kOffset);
  joseph_update(gain, r, covariance_);
  // A x = x - K (H x), A = I - K H.
  const auto apply_a = [&gain](const State& x) -> State { return x - gain * (x(kAngle) + x(kOffset)); };
  // The identification's running means: y^2 and y g measured, their predictions per part (header).
  updates_ += 1.0;
  const double weight = 1.0 / std::min(updates_, kIdentificationMemories * memory_samples_);
  white_lag_ = white_lag_cross_(kAngle) + white_lag_cross_(kOffset);
  mean_square_ += weight * (innovation * innovation - mean_square_);
  const double lag_term = innovation * measured_lag_state_;
  mean_lag_ += weight * (lag_term - mean_lag_);
  // Under white innovations the terms y g are uncorrelated with variance E[y^2] E[g^2].
  mean_lag_variance_ = (1.0 - weight) * (1.0 - weight) * mean_lag_variance_ +
      weight * weight * white_innovation_variance_ * white_lag_power_;
  white_lag_power_ += white_innovation_variance_;
  mean_white_innovation_ += weight * (white_innovation_variance_ - mean_white_innovation_);
  mean_white_lag_ += weight * (white_lag_ - mean_white_lag_);
  // The white part's cov(e, g + y): A m + A P- H^T - K r.
  white_lag_cross_ = apply_a(white_lag_cross_) + apply_a(p_ht) - gain * r;
  measured_lag_state_ += innovation;
  for (Candidate& c : candidates_) {
    const double h_c = c.cross(kAngle) + c.cross(kOffset);
    const State unit_ht = c.unit.col(kAngle) + c.unit.col(kOffset);
    c.innovation = unit_ht(kAngle) + unit_ht(kOffset) + c.variance + 2.0 * h_c;
    c.lag = c.lag_cross(kAngle) + c.lag_cross(kOffset) + c.lag_ar;
    c.mean_innovation += weight * (c.innovation - c.mean_innovation);
    c.mean_lag += weight * (c.lag - c.mean_lag);
    // cov(e, g + y) / q = A m - K n + A (P_u- H^T + c_u-) - K (H c_u- + v_u-);  cov(a, g + y) / q = n + H c + v.
    c.lag_cross =
        apply_a(c.lag_cross) - gain * c.lag_ar + apply_a(unit_ht + c.cross) - gain * (h_c + c.variance);
    c.lag_ar += h_c + c.variance;
    // P_u = A P_u- A^T + K v_u K^T - d K^T - K d^T, d = A c_u- = c_u- - K (H c_u-); c_u = d - K v_u.
    joseph_update(gain, c.variance, c.unit);
    const State d = c.cross - gain * h_c;
    const Covariance correlation = d * gain.transpose();
    c.unit -= correlation + correlation.transpose();
    c.cross = d - gain * c.variance;
  }
}

FiniteMemory::ColouredFit FiniteMemory::coloured_fit() const noexcept {
  ColouredFit fit;
  if (!coloured_ || updates_ == 0.0) return fit;
  // Per candidate: q from the lag-0 match, then the lag sum's residual D_k = predicted - measured; the
  // identification is where D crosses 0, interpolated in log correlation time (log variance alike).
  const double excess = mean_square_ - mean_white_innovation_;
  std::array<double, kCandidates> residual{}, variance{}, q{};
  for (std::size_t k = 0; k < kCandidates; ++k) {
    const Candidate& c = candidates_[k];
    q[k] = c.mean_innovation > 0.0 ? std::max(0.0, excess / c.mean_innovation) : 0.0;
    residual[k] = mean_white_lag_ + q[k] * c.mean_lag - mean_lag_;
    variance[k] = covariance_(kOffset, kOffset) + q[k] * c.unit(kOffset, kOffset);
  }
  std::size_t upper = 0;
  while (upper < kCandidates && residual[upper] < 0.0) ++upper;
  if (upper == 0 || upper == kCandidates) {
    const std::size_t k = upper == 0 ? 0 : kCandidates - 1;
    fit.phi = candidates_[k].phi;
    fit.q = q[k];
    fit.offset_variance = variance[k];
    return fit;
  }
  const std::size_t lower = upper - 1;
  const double t = residual[lower] / (residual[lower] - residual[upper]);  // in [0, 1]
  const auto log_time = [this](std::size_t k) { return std::log(kCandidateTimes[k] * memory_samples_); };
  fit.phi = std::exp(-1.0 / std::exp(log_time(lower) + t * (log_time(upper) - log_time(lower))));
  fit.q = q[lower] + t * (q[upper] - q[lower]);
  const double low = std::max(variance[lower], 1e-300), high = std::max(variance[upper], 1e-300);
  fit.offset_variance = std::exp(std::log(low) + t * (std::log(high) - std::log(low)));
  return fit;
}

}  // namespace accelid::adaptive
