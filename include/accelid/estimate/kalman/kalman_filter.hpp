// accelid/estimate/kalman/kalman_filter.hpp: the paper's discrete Kalman filter, eqs. (3)-(18), for both state
// models and both equilibria (docs/theory.md 2.2-2.5).
//
// Purpose. Identifies Z = (alpha_P, alpha_C, alpha_S) sample by sample from alpha*(t_i) = alpha_P +
// alpha_ZM(t_i) + v_i, given only w0, xi and dt (OscillatorParameters). alpha_P is the state R; alpha_C,
// alpha_S are the oscillation amplitudes at the current time (types.hpp), computed from the filter's current
// oscillation state with the model's own eigen-structure (oscillation_basis(model, p), transition.hpp).
//
// Real-time guarantees. step() is O(1) (a fixed number of 3x3 operations), noexcept and allocation-free:
// every matrix is a fixed-size Eigen member, Phi and Q are computed once at construction (a timed step,
// step(alpha, dt), computes its own: "Time steps"). Outputs are
// available for every input sample, gaps and rejected samples included. Cost: about 200 instructions per
// sample with the release flags (docs/performance.md; scripts/callgrind), because the products skip what the
// structure makes 0 or 1 (C = [1 0 0], the R row of Phi = [0 0 1], A = I - K C differs from I in one column), P
// is computed as one triangle, and rows 0 and 1 travel as 2-vectors (one SSE2 register).
//
// Equations (x, P, Phi, C, Q, L, K, S, y as in docs/theory.md, "Notation"; state models in transition.hpp):
//     predict   (9), (10):  x- = Phi x+,   P- = Phi P+ Phi^T + Q                  (paper: Q = 0)
//     innovation (11):      y = z - C x-,   S = C P- C^T + L,   NIS = y^2 / S     (scalar; L = sigma^2, (18))
//     gain      (12):       K = P- C^T / S                                          (a division, no inverse)
//     update:               x+ = x- + K y
//                           P+ = (I - K C) P- (I - K C)^T + K L K^T                 (Joseph form)
//                           P exactly symmetric: one triangle computed, mirrored
// The first finite sample z_1 initialises the state at its own time, as (16)-(17) reconstructed in docs/theory.md
// 2.4 (no prediction before it):
//     kOde:        x = [z_1, 0, r0],        P = diag(a_max^2, (w0 a_max)^2, sigma_r0^2)
//     kPrecession: x = [z_1 - r0, r0, 0],   P = diag(a_max^2, sigma_r0^2, a_max^2)       (beta~ rescaled)
// and is then updated with z_1. `diffuse` replaces P by kDiffuseVarianceRatio * sigma^2 * diag(1, w0^2, 1)
// (kOde) or * diag(1, 1, 1) (kPrecession): the batch-LS limit of docs/theory.md 2.5.
//
// Numerics. Both models are propagated in coordinates in which the measured angle is the first state and R
// the last: kOde as it is, kPrecession as x_int = T x with T = [[1,1,0],[0,0,1],[0,1,0]], i.e.
// [alpha, beta~, R], C_int = C T^{-1} = [1 0 0]. The Kalman filter is covariant under a change of state
// variables, so this is the same filter in exact arithmetic; state(), covariance(), transition() etc. are
// reported in the model's own coordinates. It matters in floating point: with C = [1 1 0] taken literally the
// large a-priori variance of R sits in the unobserved direction (1, -1, 0) of the oscillation coordinate,
// every Phi product carries it and the measured combination must cancel it again; in the diffuse-prior test against batch LS that lost
// 7 digits or more (1e-4 relative or worse instead of ~1e-12).
//
// Process noise (an addition to the paper, Q = 0 by default):
//   * q_r: random walk of R, variance q_r per step. It moves the equilibrium and the measured angle together
//     and leaves the oscillation a = alpha - R untouched (as the simulator's alpha_P(t), docs/theory.md 5.2):
//     kOde adds q_r g g^T with g = (1, 0, 1); kPrecession adds q_r to P(R, R).
//   * q_osc: random walk of the oscillation's quadrature amplitude a'/w0, variance q_osc per step (signal
//     units^2): kOde adds q_osc w0^2 to P(alpha', alpha'); kPrecession adds q_osc to P(beta~, beta~), which is
//     the same kick because beta~ enters a' as w0 beta~. Near N the two models stay exactly equivalent.
//   Choosing q_r. A change delta of alpha_P spread over N_steps samples is a random walk of variance
//   N_steps q_r, so q_r ~ delta^2 / N_steps; a random-walk rate rho (signal units / sqrt(s)) gives
//   q_r = rho^2 dt. The price: for q_r << L the filter's memory for R is about sqrt(L / q_r) samples and its
//   steady-state std about (q_r L)^(1/4) (scalar random walk plus white noise: the steady Riccati solution
//   P- = (q + sqrt(q^2 + 4 q L)) / 2 ~ sqrt(q L), gain ~ sqrt(q / L)). Example (docs/theory.md 2.5): sigma = 1",
//   q_r = 1e-4 "^2/step gives a memory of ~100 samples (10 s at 10 Hz), follows a 10" step to well under
//   1" within 200 s, with a std near 0.1"; with q_r = 0 the estimate is a growing-memory average.
//
// Time steps (jittered time stamps, docs/time-stamps.md). step(alpha, dt) takes a sample dt s after the previous
// one instead of the nominal parameters().dt: the same predict and update, on Phi(dt) = e^{A dt} (closed form,
// or the series (13) with the same N, computed for this step) and Q(dt) = Q dt / dt_nominal (q_r and q_osc are
// random walks, whose variance grows in proportion to time). Bounded cost (one 2x2 exponential, a few 3x3
// products, no allocation); the nominal step(alpha) is unchanged. The model allows it because A does not depend
// on dt: the sampled system is e^{A t} at whatever times the samples were taken. Any dt is accepted: a dt that is
// not finite or not > 0 (a time stamp that does not follow the previous one) is a gap row (kGap, nis NaN) whose
// sample is not used and over which nothing is predicted; a very long step (3e8 s, 1e300 s) is the exact
// Phi(dt), Q(dt): the oscillation has decayed to 0 and R's variance has grown by q_r dt. Near the unstable
// equilibrium such a step overflows (e^{nu dt}): that row is kNumericalFailure and the filter starts again at
// its sample from the prior, as at the first sample.
//
// Gaps and outliers. A non-finite sample is a gap: predict only, the output is still written (status kGap,
// nis NaN). With gate_chi2 > 0 a sample whose NIS exceeds the gate is rejected the same way (status
// kOutlier, nis = the rejected value). Under the model NIS ~ chi^2(1): P(NIS > 10.83) = 1e-3,
// P(NIS > 23.93) = 1e-6, P(NIS > 29.72) = 5e-8 per sample. The gate only bites once the state is determined
// by the data (after a few samples); early innovations are dominated by the prior.
//
// Stability conditions. Observability: (A, C) has rank 3 for both models and equilibria (docs/theory.md 2.2/2.3),
// so with Q = 0 the filter is recursive least squares and converges like the batch LS of docs/theory.md 2.5
// (equal to it for a diffuse prior). S >= L = sigma^2 > 0 by construction. Near the unstable equilibrium the
// motion grows like e^{(nu - xi) t} (kOde) or e^{(nu + xi) t} (kPrecession) and overflows after ~700 / rate
// seconds; overflow and a non-finite or non-positive S are reported as kNumericalFailure (state kept at the
// prediction; remedy: reset(), or records short enough for the growth). The series Phi is only as good as its
// truncation (transition.hpp); with Q = 0 a truncated Phi makes the filter a consistent LS fit of a wrong
// model.
//
// Consistency test (consistency_monitor.hpp, docs/consistency.md). Every accepted sample's NIS = y^2 / S is
// chi^2(1) under the model and the innovations are white (Bar-Shalom et al. sec. 5.4), so the monitor sums the
// last W of them (W = consistency_window, default one period, at most 100 samples) and compares the sum with
// the upper alarm_rate quantile of chi^2(m), m = min(W, samples tested): while it is above, rows that would be
// kOk are kModelMismatch. A clean record flags an expected share alarm_rate of its rows.
//
// Gate recovery. With the gate on, a filter whose state is off (a wrong start, a jump the model does not
// have) can reject every later sample and freeze. After gate_recovery consecutive rejections the filter
// re-initialises from the current sample with the (16)-(17) prior, as after reset(), except that the std of R
// is at least a_max (a confident wrong r0 is one way to get there); the test window is emptied too. Under the
// model gate_recovery consecutive rejections have probability P(NIS > gate)^N, e.g. (5e-8)^10 at the 29.7
// gate.
//
// References: the paper, "Algorithmic methods of high-precision determination of linear accelerations",
// eqs. (3)-(18) as numbered in docs/theory.md; R. E. Kalman, "A new approach to linear filtering and prediction
// problems", J. Basic Eng. 82 (1960); D. Simon, "Optimal State Estimation", Wiley 2006, sec. 3.3 (recursive
// least squares and the Joseph form) and ch. 5 (the discrete-time Kalman filter); Y. Bar-Shalom, X. R. Li,
// T. Kirubarajan, "Estimation with Applications to Tracking and Navigation", Wiley 2001, ch. 5 (the NIS
// consistency test, sec. 5.4).
#pragma once

#include <cmath>
#include <cstdint>
#include <span>

#include "accelid/estimate/consistency_monitor.hpp"
#include "accelid/model/oscillation.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/model/transition.hpp"
#include "accelid/types.hpp"

namespace accelid {

namespace detail {
/// The per-sample constants of KalmanFilter in the form its step uses them (kalman_filter.cpp): rows 0 and 1 of
/// Phi and Q in the internal coordinates [alpha, o, R] (the R row of Phi is [0 0 1]). 2-vectors hold rows 0 and 1
/// (one SIMD register); an entry that multiplies a whole 2-vector is stored in both lanes, so that no broadcast
/// is needed per sample.
struct KalmanStepConstants {
  Vector2 f_col0, f_col1, f_col2;  // Phi(0:1, j)
  Vector2 f00, f01, f02, f10, f11, f12;  // (Phi(i, j), Phi(i, j))
  Vector2 q_col0, q_col1, q_col2;  // Q(0:1, j)
  double q22 = 0.0;  // Q(2, 2)
  Vector2 l = Vector2::Ones();  // (L, L), L = sigma^2
};
}  // namespace detail

/// Configuration of KalmanFilter (also spelled KalmanFilter::Options). "Signal units" are those of
/// OscillatorParameters::units; a NaN default is replaced by resolved() with the docs/theory.md 4.2 value.
struct KalmanFilterOptions {
  /// The diffuse prior variance per angle coordinate, in units of sigma^2 (P0 = 1e12 sigma^2, a prior std
  /// of 1e6 sigma). Why this value: the prior's pull on the estimate is ~ (data-limited variance / prior
  /// variance) * (prior mean error) ~ (sigma^2 / K) / (1e12 sigma^2) * |x0 - x|, far below 1e-9 relative;
  /// a larger ratio only costs rounding in the first Joseph updates (measured against batch LS over two
  /// periods: 2e-12 at a ratio of 3e12, 2e-8 at 3e16). Tied to sigma, it is the same in every unit system.
  static constexpr double kDiffuseVarianceRatio = 1e12;

  StateModel model = StateModel::kOde;  ///< kOde (approach 2, default) or kPrecession (approach 1)
  PhiChoice phi = {};  ///< Phi: closed form (default) or the series (13) with N powers
  double sigma = kNaN;  ///< measurement std, signal units; > 0; NaN: 1" in the signal units
  double q_r = 0.0;  ///< random-walk variance of R per step, signal units^2; >= 0
  double q_osc = 0.0;  ///< random-walk variance of a'/w0 per step, signal units^2; >= 0
  double gate_chi2 = 0.0;  ///< NIS gate; 0 = off, else > 0 (e.g. 29.7: 5e-8 false alarms)
  double r0 = 0.0;  ///< prior mean of R (16), signal units; finite
  double a_max = kNaN;  ///< largest release amplitude (17), signal units; > 0; NaN: 0.5 deg
  double sigma_r0 = kNaN;  ///< prior std of R (17), signal units; > 0; NaN: equal to a_max
  bool diffuse = false;  ///< true: P0 = 1e12 sigma^2 (batch-LS limit), not (17)
  int gate_recovery = 10;  ///< consecutive rejections that re-initialise the filter; >= 1
  double alarm_rate = 1e-4;  ///< consistency test: share of clean rows flagged; 0 = off, else (0, 0.5)
  int consistency_window = 0;  ///< consistency test window W, samples; 0 = one period (<= 100), else >= 1
  /// Noise model of the consistency test and the std (noise_model.hpp): white, ar1 or auto (AR(1) while the
  /// innovations' correlation is significant); the AR(1) model scales alpha_p_std by sqrt(s^2 f).
  NoiseModelKind noise_model = NoiseModelKind::kWhite;

  /// Throws std::invalid_argument naming the field and its valid range (a NaN default is valid).
  void validate() const;
  /// The options with every NaN default replaced by its value in `p.units`, validated.
  KalmanFilterOptions resolved(const OscillatorParameters& p) const;
};

class KalmanFilter {
 public:
  using Options = KalmanFilterOptions;
  static constexpr double kDiffuseVarianceRatio = KalmanFilterOptions::kDiffuseVarianceRatio;

  /// Validates `p` and `options` (std::invalid_argument naming the field) and precomputes Phi, Q, C.
  explicit KalmanFilter(const OscillatorParameters& p, const Options& options = {});

  /// Consumes the sample taken dt after the previous one (NaN/Inf = gap) and returns the estimate there.
  Estimate step(double alpha) noexcept;
  /// The same for a sample taken `dt` s after the previous one (jittered time stamps): Phi(dt) and Q(dt) for
  /// this step ("Time steps" above); dt == parameters().dt is step(alpha). A dt that is NaN, Inf or <= 0 is a
  /// gap row: the sample is not used, nothing is predicted.
  Estimate step(double alpha, double dt) noexcept;
  /// Block form: out[i] = step(alpha[i]). Requires out.size() == alpha.size() (asserted).
  void run(std::span<const double> alpha, std::span<Estimate> out) noexcept;
  /// Back to the state right after construction (the next finite sample initialises the state again).
  void reset() noexcept;

  /// The estimate from the current state (status kOk, nis NaN), e.g. after a run of gaps.
  Estimate current_estimate() const noexcept { return make_estimate(Status::kOk, kNaN); }

  /// x+ (or x- after a gap) in the model's coordinates (transition.hpp).
  Vector3 state() const noexcept { return to_model_ * x_; }
  /// P in the model's coordinates.
  Matrix3 covariance() const noexcept {
    const Matrix3 p = p_.selfadjointView<Eigen::Upper>();
    return to_model_ * p * to_model_.transpose();
  }
  /// Phi, Q and C in the model's coordinates.
  const Matrix3& transition() const noexcept { return phi_model_; }
  const Matrix3& process_noise() const noexcept { return q_model_; }
  const RowVector3& measurement() const noexcept { return c_model_; }
  /// The amplitude basis: oscillation_basis(options().model, parameters()).
  const OscillationBasis& basis() const noexcept { return basis_; }
  /// The options actually in use (NaN defaults resolved).
  const Options& options() const noexcept { return options_; }
  const OscillatorParameters& parameters() const noexcept { return params_; }
  /// True once a finite sample has initialised the state.
  bool initialised() const noexcept { return initialised_; }
  /// Samples consumed since construction or reset(), gaps included.
  std::int64_t sample_count() const noexcept { return sample_count_; }
  /// The consistency test (its window and current statistic).
  const ConsistencyMonitor& monitor() const noexcept { return monitor_; }

 private:
  /// One step on the given per-step constants (constants_ for the nominal dt).
  Estimate step_with(const detail::KalmanStepConstants& constants, double alpha) noexcept;
  /// The per-step constants of a step of `dt` s (timed step).
  detail::KalmanStepConstants timed_constants(double dt) const noexcept;
  /// step() of the first sample after reset() (out of line: see step()).
  Estimate first_step(double alpha) noexcept;
  /// The status of an update after the consistency test and the gate recovery (which may restart the state).
  Status checked(Status status, double nis, double alpha) noexcept;
  /// The output from the current state (inline: it is part of every step).
  Estimate make_estimate(Status status, double nis) const noexcept {
    Estimate e;
    const double a = x_(0) - x_(kR);  // alpha_ZM = alpha - R, the oscillation angle
    e.alpha_p = x_(kR);
    e.alpha_c = alpha_c_per_a_ * a + alpha_c_per_o_ * x_(1);
    e.alpha_s = a;
    // sqrt(max(P_RR, 0)) (rounding can leave a tiny negative), NaN kept; the sqrt under a test the compiler
    // can see needs no errno path.
    const double variance = p_(kR, kR);
    e.alpha_p_std = variance > 0.0 ? std::sqrt(variance) : (variance <= 0.0 ? 0.0 : variance);
    e.alpha_p_std *= monitor_.std_factor();  // the noise model's sqrt(f) (1 when white)
    e.nis = nis;
    e.status = status;
    return e;
  }

  OscillatorParameters params_;
  Options options_;
  // The model's own matrices (for the accessors) ...
  Matrix3 phi_model_;
  Matrix3 q_model_;
  RowVector3 c_model_;
  // ... and the ones the filter runs on, in the internal coordinates x_int = T x (see "Numerics").
  Matrix3 to_model_;  // T^{-1}
  Matrix3 to_internal_;  // T
  Matrix3 q_internal_;  // T Q T^T for the nominal dt (scaled by a timed step)
  detail::KalmanStepConstants constants_;  // T Phi T^{-1}, T Q T^T and L as step() uses them
  RowVector3 c_;  // C T^{-1} = [1 0 0]
  Vector3 x_prior_;  // T x0 (before the first sample sets the measured coordinate)
  Matrix3 p_prior_;  // T P0 T^T
  Matrix3 p_recovery_;  // the prior of a gate recovery (sigma_r0 at least a_max), internal coordinates
  Matrix2 block_;  // the oscillation block M of A (for alpha_ZM' in the precession model)
  OscillationBasis basis_;
  double gate_ = 0.0;  // options_.gate_chi2, or the largest double when the gate is off (one comparison)
  double alpha_c_per_a_ =
      0.0;  // alpha_C = alpha_c_per_a_ * (x(0) - x(2)) + alpha_c_per_o_ * x(1), internally
  double alpha_c_per_o_ = 0.0;
  static constexpr int kR = 2;  // index of R in the internal coordinates (both models)
  Vector3 x_;
  Matrix3 p_;  // P in the internal coordinates: the upper triangle and P(1, 0) are kept (symmetric)
  bool initialised_ = false;
  std::int64_t sample_count_ = 0;
  ConsistencyMonitor monitor_;
  int consecutive_rejections_ = 0;
};

}  // namespace accelid
