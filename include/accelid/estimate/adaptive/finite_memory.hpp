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
// Coloured sensor noise (set_coloured(true)): with an AR(1) part a_i = phi a_{i-1} + e_i of the sensor noise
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
// unit_innovation_variance()).
// phi is identified through the same augmented model (the innovations' own correlation time is short: the
// filter's model-error walk absorbs the noise's slow part). kCandidates values phi_k (correlation times
// kCandidateTimes N) are carried from the start, each with its P_u, c_u, v_u, and with the cross terms of the
// discounted lag sum g_i = beta (g_{i-1} + y_{i-1}) (beta = exp(-1 / (kLagTime N))): m = cov(e, g), n = cov(a, g)
// per unit q, m_w for the white part,
//     predict:  m- = beta F m,   n- = beta phi n
//     update:   m = A m - K n + A (P_u- H^T + c_u-) - K (H c_u- + v_u-),   n = n + H c_u- + v_u-
//               (white: m_w = A m_w + A P- H^T - K r),   E[y g] = H m- + n- (+ q) and H m_w-.
// Running means over up to kIdentificationMemories N updates of the measured y^2 and y g and of their
// predictions give, per candidate, q_k from the lag-0 match (mean y^2 = mean white + q_k mean unit) and the
// lag sum's residual D_k = (white + q_k unit) - measured; coloured_fit() takes phi where D crosses 0,
// interpolated in log correlation time, and alpha_P's variance P_RR + q P_u,RR interpolated in log variance
// (the shortest or the longest candidate outside the grid). coloured_significance(): the lag sum's excess over
// the white prediction in std of its mean under white innovations (terms y g uncorrelated, variance
// E[y^2] E[g^2]), a test of correlation. White (set_coloured(false)): nothing is carried; P is bit for bit that
// of the white form above, and is the same in the coloured form (the candidates never touch it).
//
// innovation_scale(): the running mean over N of the NIS clipped at gate^2, floored at 1; its excess over 1
// sizes the filter's model-error walks and scales the change detector's input.
//
// Every member is O(1) (one 6 x 6 covariance kernel, kCandidates + 1 of them while coloured), noexcept and
// allocation-free.
//
// References: F. Gustafsson, "Adaptive Filtering and Change Detection", Wiley 2000, ch. 5 (random-walk
// memory of a Kalman filter) and 9 (memory reset after a change); Bar-Shalom, Li, Kirubarajan 2001, ch. 5
// (Joseph form).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "accelid/estimate/adaptive/adaptive_model.hpp"
#include "accelid/types.hpp"

namespace accelid::adaptive {

class FiniteMemory {
 public:
  /// `memory_samples` N >= 1; `change_memory` in (0, 1], the memory right after a change as a fraction of N.
  FiniteMemory(double memory_samples, double change_memory) noexcept
      : memory_samples_(memory_samples),
        change_memory_(change_memory),
        lag_discount_(std::exp(-1.0 / (kLagTime * memory_samples))) {
    for (int k = 0; k < kCandidates; ++k) {
      candidates_[static_cast<std::size_t>(k)].phi =
          std::exp(-1.0 / (kCandidateTimes[static_cast<std::size_t>(k)] * memory_samples));
    }
  }

  /// The start (a fit of the start-up window, or a prior with covariance `p0`): a level over the whole
  /// memory, no pending inflation, innovation scale 1.
  void start(const Covariance& p0) noexcept {
    covariance_ = p0;
    since_change_ = std::numeric_limits<double>::infinity();
    pending_inflation_ = 0.0;
    innovation_scale_ = 1.0;
    start_candidates();
    updates_ = 0.0;
    mean_square_ = mean_lag_ = mean_lag_variance_ = mean_white_innovation_ = mean_white_lag_ = 0.0;
    for (Candidate& c : candidates_) c.mean_innovation = c.mean_lag = 0.0;
  }
  /// Back to the state after construction (covariance NaN).
  void reset() noexcept { start(Covariance::Constant(kNaN)); }

  /// One prediction over `ratio` nominal samples with transition F and process noise Q: returns the
  /// variance to add to the filter's R, ratio q_R + the pending inflation (the memory of before this
  /// sample); the memory's covariance gets F P F^T + Q and the inflation.
  double predict(const Jacobian& transition, const Covariance& process_noise, double ratio,
                 double r) noexcept;
  /// The filter's update with gain K, noise variance r and innovation y (rad), applied to the memory's
  /// covariance (and the coloured candidates' and the identification's running means).
  void update(const State& gain, double r, double innovation) noexcept;
  /// Gate recovery (covariance matching): `excess` added to the variance of a, w0^2 excess to that of a'.
  void add_phase_plane(double excess, double omega0) noexcept {
    covariance_(kAngle, kAngle) += excess;
    covariance_(kRate, kRate) += omega0 * omega0 * excess;
  }
  /// Held parameters: d decays by `decay` per step (rows and columns of d scaled).
  void decay_drift(double decay) noexcept {
    covariance_.row(kDrift) *= decay;
    covariance_.col(kDrift) *= decay;
    if (!coloured_) return;
    white_lag_cross_(kDrift) *= decay;
    for (Candidate& c : candidates_) {
      c.unit.row(kDrift) *= decay;
      c.unit.col(kDrift) *= decay;
      c.cross(kDrift) *= decay;
      c.lag_cross(kDrift) *= decay;
    }
  }
  /// Candidates of the AR(1) coefficient the coloured memory carries (header "Coloured sensor noise").
  static constexpr int kCandidates = 5;
  /// The candidates' correlation times, fractions of the memory N (phi_k = exp(-1 / (t_k N))).
  static constexpr std::array<double, kCandidates> kCandidateTimes = {1.0 / 128, 1.0 / 32, 1.0 / 8, 0.5, 2.0};
  /// The discount of the lag sum g, its time constant as a fraction of N.
  static constexpr double kLagTime = 1.0 / 8;
  /// The identification's running means average over this many memories N (fewer samples at the start).
  static constexpr double kIdentificationMemories = 2.0;

  /// The AR(1) parameters and alpha_P's variance the candidates identify (header "Coloured sensor noise").
  struct ColouredFit {
    double phi = 0.0;  ///< AR(1) coefficient per nominal sample
    double q = 0.0;  ///< the AR(1) part's stationary variance, rad^2
    double offset_variance = kNaN;  ///< alpha_P's error variance P_RR + q P_u,RR, rad^2
  };

  /// Carry the coloured candidates from the next start() on (or not: the white form alone, bit for bit).
  void set_coloured(bool coloured) noexcept { coloured_ = coloured; }
  bool coloured() const noexcept { return coloured_; }
  /// Candidate k's AR(1) coefficient and its unit-q covariance P_u (0 while white).
  double candidate_phi(int k) const noexcept { return candidates_[static_cast<std::size_t>(k)].phi; }
  const Covariance& unit_covariance(int k) const noexcept {
    return candidates_[static_cast<std::size_t>(k)].unit;
  }
  /// Of the last update's prior: H P- H^T + r and candidate k's H P_u- H^T + v_u- + 2 H c_u- (header).
  double white_innovation_variance() const noexcept { return white_innovation_variance_; }
  double unit_innovation_variance(int k) const noexcept {
    return candidates_[static_cast<std::size_t>(k)].innovation;
  }
  /// Of the last update's prior: the predicted E[y g] of the white part and candidate k's unit-q part.
  double white_lag_sum() const noexcept { return white_lag_; }
  double unit_lag_sum(int k) const noexcept { return candidates_[static_cast<std::size_t>(k)].lag; }
  /// The discounted sum g of the innovations before the last update (header).
  double lag_sum() const noexcept { return measured_lag_state_; }
  /// The measured lag sum's excess over the white part's prediction, in std of its running mean (header): a
  /// test of the innovations' correlation (0 while white or before any update).
  double coloured_significance() const noexcept {
    return mean_lag_variance_ > 0.0 ? (mean_lag_ - mean_white_lag_) / std::sqrt(mean_lag_variance_) : 0.0;
  }
  /// The identification from the running means (header); offset_variance NaN while white or before any update.
  ColouredFit coloured_fit() const noexcept;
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
  /// The coloured candidates' covariances start again from 0 (their update is not undone).
  void restore(const Covariance& p) noexcept {
    covariance_ = p;
    if (coloured_) start_candidates();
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
  // The coloured candidates (header "Coloured sensor noise").
  struct Candidate {
    double phi = 0.0;
    Covariance unit = Covariance::Zero();  // P_u
    State cross = State::Zero();  // c_u = cov(e, a) / q
    double variance = 0.0;  // v_u = var(a) / q
    State lag_cross = State::Zero();  // cov(e, g) / q
    double lag_ar = 0.0;  // cov(a, g) / q
    double innovation = 0.0;  // the last prior's E[y^2] / q
    double lag = 0.0;  // the last prior's E[y g] / q
    double mean_innovation = 0.0, mean_lag = 0.0;  // their running means
  };
  void start_candidates() noexcept;
  bool coloured_ = false;
  double lag_discount_ = 0.0;  // beta per nominal sample
  std::array<Candidate, kCandidates> candidates_{};
  State white_lag_cross_ = State::Zero();  // cov(e, g) of the white part
  double measured_lag_state_ = 0.0;  // g, rad
  double updates_ = 0.0;
  double mean_square_ = 0.0, mean_lag_ = 0.0;  // running means of y^2 and y g
  double mean_lag_variance_ = 0.0;  // the variance of mean_lag_ if the innovations were white
  double white_lag_power_ = 0.0;  // E[g^2] if the innovations were white
  double mean_white_innovation_ = 0.0, mean_white_lag_ = 0.0;
  double white_innovation_variance_ = kNaN;
  double white_lag_ = 0.0;
};

}  // namespace accelid::adaptive
