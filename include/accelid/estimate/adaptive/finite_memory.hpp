// accelid/estimate/adaptive/finite_memory.hpp: the adaptive filter's finite memory for alpha_P, and the
// covariance that its alpha_p_std reports.
//
// The filter's R (= alpha_P) gets a random walk sized from the memory N (samples): q_R = 4 r / n^2 per sample,
// n = effective_memory(). For a level in white noise of variance r this walk gives the steady gain K = 2 / N,
// an exponential memory with the error variance K r / (2 - K) and the mean delay (1 - K) / K of an N-sample
// box window. After a detected change (restart()) the memory is change_memory N and grows by one sample per
// sample back to N, so a level that began at the change is estimated from the samples since; the change's
// size squared is added once to the variance of R at the next prediction (pending inflation).
//
// covariance(): the error covariance of the filter's estimate when alpha_P is constant and the model holds:
// the filter's transition and gains (Joseph form, valid for any gain) applied to a covariance without the
// memory's walk and without the model-error walks, only the model's own process noise Q and the detector's
// inflation (a real uncertainty about the new level). The filter's own P describes a walking truth; it drives
// the gains.
//
// Coloured sensor noise (set_coloured_noise()): with an AR(1) part a_i = phi a_{i-1} + e_i of the sensor noise
// (stationary variance q) besides the white part r, the same gains weigh correlated samples, and the error of
// the estimate has the weights' quadratic form sum_ij w_i w_j cov(v_i, v_j) of the AR(1)-plus-white
// covariance, not r sum w_i^2 scaled by a long-run ratio. It is built up recursively as the covariance of an
// augmented model (error e, AR(1) state a) in the filter's own terms. Everything is linear in q, so a unit-q
// part is carried (P_u, c_u = cov(e, a) / q, v_u = var(a) / q) beside the white covariance P:
//     predict:  P_u- = F P_u F^T,   c_u- = phi F c_u,   v_u- = phi^2 v_u + 1 - phi^2
//     update:   e = A e- - K a - K w,  A = I - K H:
//               P_u = A P_u- A^T + K v_u- K^T - d K^T - K d^T,  d = A c_u-,   c_u = d - K v_u-
// and the error covariance is P + q P_u. The prior innovation's variance under the model is
//     E[y^2] = (H P- H^T + r) + q (H P_u- H^T + v_u- + 2 H c_u-)   (white_innovation_variance(),
// unit_innovation_variance()), which the estimator matches to the measured mean square to find q
// (adaptive_ekf.hpp, "Coloured noise"). White (set_coloured_noise(0)): P_u is not carried; P is bit for bit
// that of the white form above.
//
// innovation_scale(): the running mean over N of the NIS clipped at gate^2, floored at 1; its excess over 1
// sizes the filter's model-error walks and scales the change detector's input.
//
// Every member is O(1) (one 6 x 6 covariance kernel at most), noexcept and allocation-free.
//
// References: F. Gustafsson, "Adaptive Filtering and Change Detection", Wiley 2000, ch. 5 (random-walk
// memory of a Kalman filter) and 9 (memory reset after a change); Bar-Shalom, Li, Kirubarajan 2001, ch. 5
// (Joseph form).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "accelid/estimate/adaptive/adaptive_model.hpp"
#include "accelid/types.hpp"

namespace accelid::adaptive {

class FiniteMemory {
 public:
  /// `memory_samples` N >= 1; `change_memory` in (0, 1], the memory right after a change as a fraction of N.
  FiniteMemory(double memory_samples, double change_memory) noexcept
      : memory_samples_(memory_samples), change_memory_(change_memory) {}

  /// The start (a fit of the start-up window, or a prior with covariance `p0`): a level over the whole
  /// memory, no pending inflation, innovation scale 1.
  void start(const Covariance& p0) noexcept {
    covariance_ = p0;
    since_change_ = std::numeric_limits<double>::infinity();
    pending_inflation_ = 0.0;
    innovation_scale_ = 1.0;
    unit_.setZero();
    unit_cross_.setZero();
    unit_variance_ = coloured_ ? 1.0 : 0.0;
  }
  /// Back to the state after construction (covariance NaN).
  void reset() noexcept { start(Covariance::Constant(kNaN)); }

  /// One prediction over `ratio` nominal samples with transition F and process noise Q: returns the
  /// variance to add to the filter's R, ratio q_R + the pending inflation (the memory of before this
  /// sample); the memory's covariance gets F P F^T + Q and the inflation.
  double predict(const Jacobian& transition, const Covariance& process_noise, double ratio,
                 double r) noexcept;
  /// The filter's update with gain K and noise variance r, applied to the memory's covariance.
  void update(const State& gain, double r) noexcept;
  /// Gate recovery (covariance matching): `excess` added to the variance of a, w0^2 excess to that of a'.
  void add_phase_plane(double excess, double omega0) noexcept {
    covariance_(kAngle, kAngle) += excess;
    covariance_(kRate, kRate) += omega0 * omega0 * excess;
  }
  /// Held parameters: d decays by `decay` per step (rows and columns of d scaled).
  void decay_drift(double decay) noexcept {
    covariance_.row(kDrift) *= decay;
    covariance_.col(kDrift) *= decay;
    unit_.row(kDrift) *= decay;
    unit_.col(kDrift) *= decay;
    unit_cross_(kDrift) *= decay;
  }
  /// The sensor noise's AR(1) part (header "Coloured sensor noise"): coefficient phi in (0, 1) per nominal
  /// sample for the next predictions and updates; phi <= 0: white (the unit-q part is dropped, and starts
  /// from 0 when set again).
  void set_coloured_noise(double phi) noexcept {
    if (!(phi > 0.0)) {
      if (coloured_) {
        unit_.setZero();
        unit_cross_.setZero();
        unit_variance_ = 0.0;
      }
      coloured_ = false;
      return;
    }
    if (!coloured_) unit_variance_ = 1.0;  // the AR(1) state starts stationary, uncorrelated with the error
    coloured_ = true;
    ar_phi_ = std::min(phi, 1.0 - 1e-12);
  }
  bool coloured() const noexcept { return coloured_; }
  /// The unit-q part P_u of the error covariance (0 while white).
  const Covariance& unit_covariance() const noexcept { return unit_; }
  /// Of the last update's prior: H P- H^T + r and H P_u- H^T + v_u- + 2 H c_u- (header).
  double white_innovation_variance() const noexcept { return white_innovation_variance_; }
  double unit_innovation_variance() const noexcept { return unit_innovation_variance_; }
  /// A detected change of alpha_P whose size squared is `inflation` (rad^2): added to the variance of R at
  /// the next prediction, and the memory restarts short.
  void restart(double inflation) noexcept {
    pending_inflation_ = inflation;
    since_change_ = 0.0;
  }
  /// One accepted NIS, clipped at `gate`^2, into the running mean over N (floored at 1).
  void observe(double nis, double gate) noexcept {
    innovation_scale_ += (std::min(nis, gate * gate) - innovation_scale_) / memory_samples_;
    innovation_scale_ = std::max(innovation_scale_, 1.0);
  }
  /// The memory's covariance replaced (the filter's rollback after a numerical failure).
  void restore(const Covariance& p) noexcept {
    covariance_ = p;
    if (coloured_) {
      unit_ = saved_unit_;
      unit_cross_ = saved_unit_cross_;
    }
  }

  double memory_samples() const noexcept { return memory_samples_; }
  /// The memory in use now, samples: N in steady state, shorter after a change.
  double effective_memory() const noexcept {
    return std::min(memory_samples_, change_memory_ * memory_samples_ + since_change_);
  }
  /// q_R = 4 r / n^2 per sample for the effective memory n.
  double offset_variance(double r) const noexcept {
    const double n = effective_memory();
    return 4.0 * r / (n * n);
  }
  double innovation_scale() const noexcept { return innovation_scale_; }
  /// max(0, innovation_scale() - 1): the excess that sizes the model-error walks.
  double excess() const noexcept { return std::max(0.0, innovation_scale_ - 1.0); }
  const Covariance& covariance() const noexcept { return covariance_; }

 private:
  double memory_samples_;
  double change_memory_;
  Covariance covariance_ = Covariance::Constant(kNaN);
  double since_change_ = std::numeric_limits<double>::infinity();
  double pending_inflation_ = 0.0;  // rad^2, added to the variance of R at the next prediction
  double innovation_scale_ = 1.0;
  // The unit-q part of the coloured noise (header "Coloured sensor noise").
  bool coloured_ = false;
  double ar_phi_ = 0.0;
  Covariance unit_ = Covariance::Zero();  // P_u
  State unit_cross_ = State::Zero();  // c_u
  double unit_variance_ = 0.0;  // v_u
  Covariance saved_unit_ = Covariance::Zero();  // before the last update (restore())
  State saved_unit_cross_ = State::Zero();
  double white_innovation_variance_ = kNaN;
  double unit_innovation_variance_ = 0.0;
};

}  // namespace accelid::adaptive
