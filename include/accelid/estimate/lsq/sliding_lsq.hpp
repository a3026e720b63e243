// accelid/estimate/lsq/sliding_lsq.hpp: the paper's least squares with constant coefficients, streamed over a
// sliding window of the latest K samples (docs/theory.md 3.1-3.2).
//
// Purpose. alpha_P_hat(n) = sum_j l_P,j alpha*_{n-K+1+j} (and likewise alpha_C, alpha_S with l_C, l_S), with
// the constant coefficients L = (H^T H)^{-1} H^T of lsq_coefficients.hpp, computed once by QR at construction.
// Every window uses its own time origin at its newest sample, which is what makes the coefficients constant;
// (alpha_C, alpha_S) are therefore the amplitudes at the current time (types.hpp). lsq_analysis.hpp converts
// them to docs/theory.md 3.2's window-start convention and to the absolute time axis.
//
// Real-time guarantees. The constructor validates, computes the coefficients and allocates everything;
// step() and reset() never allocate (tested with Eigen's malloc guard) and never throw.
//   * kDirect: a doubled ring buffer (every sample written at p and p + K) keeps the window contiguous, so each
//     output is one pass over the K samples: O(K) per sample, exact to rounding at every sample. The rows of L
//     lie in the span of the columns of H, whose first column is the constant 1; with B = [1/sqrt(K), q_C, q_S]
//     an orthonormal basis of that span (thin QR of H at construction), L = (L B) B^T, so
//         Z = L y = (L B) diag(1/sqrt(K), 1, 1) (sum y, q_C . y, q_S . y):
//     two dot products in one pass (kernels/window_dots.hpp, two_dots), the window's sum, and a constant 3 x 3 map. The
//     sum slides: y_new - y_old is added as one compensated difference (two TwoSums, compensated_sum.hpp) and
//     the sum is recomputed from the buffer every K max(1, floor(4096 / K)) <= max(K, 4096) samples (when the
//     ring wraps), so it is accurate to one rounding of itself plus ~4e-24 of the magnitudes that passed
//     through since the recompute (a spike of 1e12 that has left: ~4e-12, where a plain running sum would keep
//     ~1e-4). While the running sum is not finite (samples near 1e308 whose sum overflows) it is recomputed at
//     every sample, an extra O(K) pass per output until they have left; a NaN or Inf sample (a gap) enters the
//     sum as it comes, and the recompute after it, with the gap stored as 0, is that sample's finiteness test.
//     So a sample costs 3 loads and 2 multiply-adds. The map's first column, L 1 / K, is e_0 / K exactly
//     (L H = I), so the offset alpha_P passes without the rounding of L's row sums. B is orthonormal, so this
//     adds only rounding of the size L itself carries (eps kappa(H)); tested against L y directly.
//   * kRecursive: O(1) per sample, except one O(K) re-anchor (as costly as one direct output) every N
//     samples, N = `reanchor_period` (automatic by default: N = K for the default element). It keeps
//     u = H^T y = (sum y_j, sum y_j b_C(tau_j), sum y_j b_S(tau_j)) and slides it with the shift matrix M(-dt)
//     of lsq_analysis.hpp (b(tau - dt) = M(-dt) b(tau)):
//         u_P(n+1)  = u_P(n) + y_new - y_old
//         u_CS(n+1) = M(-dt) u_CS(n) - y_old b(-K dt) + y_new b(0)
//     and outputs Z = (H^T H)^{-1} u, with (H^T H)^{-1} = L L^T taken from the QR coefficients. Every N
//     samples u is recomputed exactly from the buffer (a sum and two dot products), so rounding cannot
//     accumulate. Between re-anchors the sums pick up ~eps |u| per step and old errors grow
//     by ||M(-dt)|| = e^{g dt} per step, g = xi (stable) or xi + nu (unstable); Z = (H^T H)^{-1} u turns that
//     into a relative error of up to ~ N eps kappa(H)^2 e^{g N dt}. For windows of a period or more near the
//     stable equilibrium kappa(H) ~ 1-5 and the two forms agree to ~1e-13 (tested: 1e-12 over 1e7 samples in
//     optimised builds, 1e6 in Debug); for ill-conditioned windows (much shorter than a period, or long near
//     the unstable equilibrium, where cosh/sinh columns become collinear with the offset) prefer kDirect.
//
// Gaps (NaN/Inf samples). A gap is stored as 0 and its stream index is recorded in its slot; a present sample
// records nothing, so a sample costs no bookkeeping for gaps. While the window holds a gap, the estimate is the LS
// solution on the samples that are present: the missing rows of H are zeroed (a zero row changes neither
// H^T H nor H^T y), the columns are equilibrated and a pivoted Householder QR is computed into workspace
// preallocated at construction; Z = D^{-1} P R^{-1} Q^T y and alpha_p_std = sigma sqrt([(H^T H)^{-1}]_11) of
// that reduced window. Such outputs carry status kGap; this costs one O(K) QR per output while a gap is in
// the window (about 20 direct steps; bench/lsq_bench.cpp BM_LsqGapWindow), in either form. If the present
// samples cannot separate alpha_P (rank < 3 at `rank_tolerance`, unless the missing direction is an oscillation
// column zero at every sample, lsq_coefficients.hpp's silent_column) the status is kRankDeficient and every
// estimate field is NaN. With LsqGapPolicy::kFlag the estimate is not recomputed: status kGap and NaN fields.
// Either way a gap never yields a silently wrong number. The sums of both forms treat a gap as 0 (the direct
// form's sum is recomputed from the buffer at the gap sample) and need no repair once it leaves the window.
// A window whose complete form is rank deficient reports kRankDeficient, with gaps or without.
//
// Status per output: kWarmup (fewer than K samples since reset; NaN fields), kGap, kRankDeficient, kOk.
//
// Consistency test (consistency_monitor.hpp, docs/consistency.md). After a complete clean window, the next
// sample is predicted from that window's estimate, y_hat = alpha_P + alpha_C b_C(dt) + alpha_S b_S(dt) plus
// the ramp term kappa r^T y (consistency_monitor.hpp, "Ramps": r the residual of the window's times off the
// columns of H, so that a ramp of alpha_P, which the estimate follows with its centroid's delay, does not read
// as a misfit; r^T y from the window's first moment, O(1)), and the prediction error e = y - y_hat is
// normalised: the new sample's noise is independent of the window's, so under the model with white noise
//     var(e) = sigma^2 (1 + h^T (H^T H)^{-1} h + kappa^2 r^T r),   h = (1, b_C(dt), b_S(dt)),
//     e^2 / var(e) ~ chi^2(1)
// ((H^T H)^{-1} = L L^T, constant, computed at construction). Consecutive errors share K - 1 window samples and
// are correlated only through the estimate, by O(1/K) (the weight h^T l_{K-1} of one sample); the window test
// treats them as independent (docs/consistency.md measures the false-alarm rate this gives). The value is
// reported as `nis`; while the test alarms rows that would be kOk are kModelMismatch. Needs sigma; O(1) per
// sample, nothing allocated. The first complete clean window after a reset or a gap has no prediction yet; its
// own residuals test it instead, so that no row is kOk untested: r = y - H Z, r^T r / sigma^2 ~ chi^2(K - 3)
// under the model, and the row is kModelMismatch when that exceeds the upper alarm_rate quantile (one O(K) pass
// per window start; skipped while the noise model, seeded from the same residuals, is in use).
//
// Stability conditions. K >= 3; the full window must have rank 3 (else every full window reports
// kRankDeficient: e.g. w dt a multiple of pi aliases the oscillation onto the offset); windows shorter than one
// period are legal but inflate the CRLB (docs/theory.md 3.3 table), see shorter_than_period(). The estimate is
// unbiased only if w and xi are right: a relative error eps in w biases alpha_P by about |eps| A
// (docs/theory.md 3.4; lsq_analysis.hpp gives the exact response).
//
// Reference: "Algorithmic methods of high-precision determination of linear accelerations", the LS method with
// constant coefficients over j = n-k+1..n (docs/theory.md 3.1-3.3); QR least squares: Golub & Van Loan, Matrix
// Computations, 4th ed., 5.3; sliding (recursive) DFT-style updates: Jacobsen & Lyons, "The sliding DFT",
// IEEE Signal Processing Magazine 20(2), 2003.
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>
#include <cstdint>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

#include "accelid/estimate/kernels/compensated_sum.hpp"
#include "accelid/estimate/consistency_monitor.hpp"
#include "accelid/estimate/lsq/window_noise_variance.hpp"
#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "accelid/model/oscillation.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

enum class LsqForm : std::uint8_t {
  kDirect,  ///< ring buffer and one pass (a sum, two dot products) per output: O(K), exact every sample
  kRecursive  ///< sliding sums u = H^T y, O(1) per sample, re-anchored periodically
};

enum class LsqGapPolicy : std::uint8_t {
  kRecompute,  ///< estimate from the samples present (QR into preallocated workspace), status kGap
  kFlag  ///< no estimate while a gap is in the window: NaN fields, status kGap
};

struct SlidingLsqOptions {
  int window = 1257;  ///< K, samples per window; >= 3 (1257 = 2 periods at w0 = 0.1 rad/s, dt = 0.1 s)
  LsqForm form = LsqForm::kDirect;  ///< how each output is computed (same numbers to rounding)
  int reanchor_period = 0;  ///< kRecursive: exact recompute of the sums every N samples, >= 0; 0 = automatic:
      ///< N = K, or less so that the error growth e^{(xi + nu_h) N dt} stays <= 2
  LsqGapPolicy gaps = LsqGapPolicy::kRecompute;  ///< what a window with NaN samples yields
  double sigma = kNaN;  ///< white noise std of alpha*, signal units; > 0 gives alpha_p_std, NaN = none
  double rank_tolerance =
      kDefaultRankTolerance;  ///< relative rank threshold of the (reduced) window; in (0, 1)
  double alarm_rate = 1e-4;  ///< consistency test: share of clean rows flagged; 0 = off, else (0, 0.5)
  int consistency_window = 0;  ///< consistency test window W, samples; 0 = one period (<= 100), else >= 1
  /// Noise model of the consistency test and the std (noise_model.hpp): white, ar1 or auto (AR(1) while the
  /// innovations' correlation is significant); the std is alpha_P's variance under it (window_noise_variance.hpp).
  NoiseModelKind noise_model = NoiseModelKind::kWhite;

  /// Throws std::invalid_argument naming the field and its valid range.
  void validate() const;
};

class SlidingLsq {
 public:
  using Options = SlidingLsqOptions;
  /// kDirect recomputes the window's sum from the buffer when the ring wraps, every K max(1, floor(this / K))
  /// samples: within K below this for K <= this, every K samples above. The period is <= max(K, this), which bounds
  /// the TwoSums since the recompute to n <= K + 2 max(K, this), and so the sum's error to u |sum| + gamma_n^2
  /// sum |terms| ~ u |sum| + 2e-24 sum |terms| for K <= 4096 (compensated_sum.hpp); a recompute every K samples
  /// would cost 5 % of each output of a short window (BM_LsqDirect/64) for no measurable accuracy.
  static constexpr int kSumRecomputePeriod = 4096;

  /// Validates `params` and `options` (std::invalid_argument naming the field and its range), computes the
  /// coefficients and allocates all workspace.
  SlidingLsq(const OscillatorParameters& params, const Options& options);

  /// Consumes one sample (signal units; NaN/Inf = gap), taken dt after the previous one, and returns the
  /// estimate for the window ending at it. Never allocates.
  Estimate step(double alpha) noexcept;
  /// Empties the window (back to warm-up).
  void reset() noexcept;
  /// Block form: out[i] = step(alpha[i]). Requires out.size() == alpha.size() (asserted).
  void run(std::span<const double> alpha, std::span<Estimate> out) noexcept;

  /// The outputs beyond Estimate (estimator.hpp, ExtraOutputEstimator): (alpha_C, alpha_S) referred to the
  /// absolute time origin t = 0 instead of the newest sample (amplitudes_at_absolute_origin, lsq_analysis.hpp),
  /// and t_ref, the time alpha_P refers to: the l_P-weighted centroid t + sum_j l_P,j tau_j of the window's
  /// sample times (tau_j <= 0 relative to the newest; sum_j l_P,j = 1), of the samples present in a window
  /// with gaps (NaN when there is no estimate). alpha_P is a weighted mean over the window, so a ramp
  /// c t of alpha_P is estimated as c t_ref exactly (L H = I and l_P tau = t_ref - t): the row is off by
  /// -c (t - t_ref) at t; its std does not include that (docs/cli.md, "--method lsq").
  static constexpr std::string_view kExtraOutputs[3] = {"alpha_c_abs", "alpha_s_abs", "t_ref"};
  /// Writes kExtraOutputs of `estimate`, the estimate at time `t` (s) returned by the last step();
  /// out.size() == 3 (asserted).
  void extra_outputs(double t, const Estimate& estimate, std::span<double> out) const noexcept;
  /// t_ref - t of a complete window without gaps, s (<= 0; NaN when the window is rank deficient).
  double full_window_t_ref_offset() const noexcept { return full_t_ref_offset_; }

  const Options& options() const noexcept { return options_; }
  const OscillatorParameters& parameters() const noexcept { return params_; }
  /// The oscillation basis b(tau) of the parameters (model/oscillation.hpp).
  const OscillationBasis& basis() const noexcept { return basis_; }
  /// The constant coefficients of a complete window (rows l_P, l_C, l_S; column K-1 = newest sample).
  const LsqCoefficients& coefficients() const noexcept { return coefficients_; }
  int window() const noexcept { return window_; }
  /// Rank of the complete window's H; < 3 means every full window reports kRankDeficient.
  int rank() const noexcept { return coefficients_.rank; }
  /// Warning: the window is shorter than one damped period (stable equilibrium), see lsq_analysis.hpp.
  bool shorter_than_period() const noexcept { return shorter_than_period_; }
  /// The re-anchor period N in use by the recursive form (Options::reanchor_period resolved).
  int reanchor_period() const noexcept { return reanchor_period_; }
  /// sigma ||l_P|| of a complete window (NaN when sigma is not given).
  double crlb() const noexcept { return full_window_std_; }
  /// Missing samples in the current window (counted on demand: O(K)).
  int gaps_in_window() const noexcept;
  /// The consistency test.
  const ConsistencyMonitor& monitor() const noexcept { return monitor_; }
  /// The alpha_P variance under the identified noise (window_noise_variance.hpp; off with a white model).
  const WindowNoiseVariance& window_noise() const noexcept { return window_noise_; }
  /// var(e) / sigma^2 = 1 + h^T (H^T H)^{-1} h + kappa^2 r^T r of the one-step prediction error (header).
  double prediction_variance_factor() const noexcept { return prediction_factor_; }

 private:
  Estimate step_unchecked(double alpha) noexcept;
  double noise_std_factor() noexcept;
  // The window, oldest first: K contiguous values (a gap reads as 0) starting at values_[head_ + 1].
  Eigen::Map<const Eigen::VectorXd> window_values() const noexcept {
    return {values_.data() + head_ + 1, window_};
  }
  bool advance() noexcept;  // moves the head to the new sample's slot; true when it wrapped to 0
  void record_gap() noexcept;  // the sample at the head is missing
  void store(double value) noexcept;  // writes the new sample at the head (both copies)
  // store() of a sample as it comes: a NaN or Inf is recorded as a gap and stored as 0. Returns the value stored.
  double store_sample(double alpha) noexcept;
  // The direct form's step when the window is not complete and clean or the sum must be recomputed; and the
  // recursive form's step.
  Estimate step_direct_otherwise(double alpha, bool recompute_due) noexcept;
  Estimate step_recursive(double alpha) noexcept;
  void update_sums(double y_new, double y_old) noexcept;
  // Stream index of the window's oldest sample (negative during the warm-up).
  long long oldest_index() const noexcept { return newest_ - window_ + 1; }
  void reanchor() noexcept;
  Vector2 direct_dots() const noexcept;  // (q_C . y, q_S . y) without the newest sample
  // Z of a complete window, direct form, from direct_dots() and the newest sample.
  Vector3 direct_solution(const Vector2& older_dots, double newest) const noexcept;
  Estimate full_window_estimate(const Vector3& z) const noexcept;
  Estimate incomplete_window_estimate() noexcept;  // warm-up, rank deficient or gaps
  Estimate estimate_with_gaps() noexcept;

  OscillatorParameters params_;
  Options options_;
  OscillationBasis basis_;
  int window_;
  int reanchor_period_;
  int wraps_per_sum_recompute_;  // max(1, kSumRecomputePeriod / K): recompute period K * this <= max(K, 4096)
  bool shorter_than_period_;
  LsqCoefficients coefficients_;
  double full_window_std_;

  Eigen::MatrixXd design_;  // H, K x 3, rows oldest..newest
  // q_C, q_S: orthonormal and orthogonal to the constant (kDirect). Two vectors, not one K x 2 matrix: each
  // allocation is aligned to the SIMD packet, while a second column starts K doubles on, off the packet grid for
  // odd K, and its loads then straddle cache lines (BM_LsqDirect/1257 ran 15 % slower so placed).
  // Stored one place on, behind a zero: entry j + 1 weighs the window's sample j; the newest sample's weights
  // w = (q_C, q_S)(K - 1) enter Z through newest_map_ (direct_factorisation() in the .cpp, direct_dots()).
  Eigen::VectorXd direct_c_, direct_s_;
  Matrix3 direct_map_ = Matrix3::Zero();  // Z = direct_map_ (sum y, q_C . y, q_S . y); column 0 = e_0 / K
  Vector3 newest_map_ = Vector3::Zero();  // direct_map_ columns 1, 2 times w
  Matrix3 gram_inverse_;  // (H^T H)^{-1} = L L^T, for the recursive form
  Matrix2 shift_back_;  // M(-dt)
  Vector2 basis_leaving_;  // b(-K dt): the weight the leaving sample had after the shift

  // Doubled ring buffer: sample i of the stream lives at i mod K and at i mod K + K.
  Eigen::VectorXd values_;  // 2K, gaps stored as 0
  int head_ = 0;  // slot of the newest sample (0..K-1)
  long long newest_ = -1;  // stream index of the newest sample since reset (-1: none yet)
  // Gaps are marked by time, not by a flag per sample: slot i holds the stream index of the last gap written to
  // it. The window's samples have the indices oldest_index()..newest_, one per slot, so an index >= oldest_index()
  // is a gap in the window (at row index - oldest_index()) and an older one has left. A present sample writes nothing,
  // and one comparison, newest_ >= first_clean_index_, tells that the window is complete, free of gaps and of
  // full rank: first_clean_index_ = max(K - 1, last gap + K), or never when the full window is rank deficient.
  // 64-bit indices: 2^63 samples (29,000 years at 10 MHz) before they could overflow.
  static constexpr long long kNoGap = std::numeric_limits<long long>::min();  // older than any window
  std::vector<long long> gap_index_;  // K
  long long first_clean_index_ = 0;

  // Recursive form.
  Vector3 sums_ = Vector3::Zero();  // u = H^T y of the current window
  int since_reanchor_ = 0;

  // Direct form: sum y of the window, slid by one compensated addition and subtraction per sample and
  // recomputed from the buffer every wraps_per_sum_recompute_ wraps of the ring.
  CompensatedSum window_sum_;
  int wraps_since_sum_recompute_ = 0;

  // Gap path workspace (sized at construction).
  Eigen::MatrixXd masked_design_;  // K x 3
  Eigen::VectorXd rotated_values_;  // K: Q^T y
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr_;  // (K, 3)
  Eigen::VectorXd rotated_times_;  // K: Q^T tau (t_ref of a window with gaps)
  double full_t_ref_offset_ = 0.0;  // l_P . tau of a complete window
  double gap_t_ref_offset_ = kNaN;  // the same for the last window with gaps

  // Consistency test: the prediction of the next sample from the last complete window (NaN: none).
  ConsistencyMonitor monitor_;
  Vector2 next_basis_ = Vector2::Zero();  // b(dt)
  Vector3 next_h_ = Vector3::Zero();  // h = (1, b_C(dt), b_S(dt))
  RampPrediction ramp_;  // the prediction's ramp term (consistency_monitor.hpp, "Ramps")
  WindowMoment moment_;  // the window's first moment, slid while the consistency test is on
  double prediction_factor_ = 1.0;
  double inverse_prediction_variance_ = kNaN;  // 1 / (sigma^2 prediction_factor_), NaN without sigma
  double predicted_next_ = kNaN;
  // sigma^2 Q_{chi^2(K - 3)}(1 - alarm_rate): the first window's residual test (header); infinite when off.
  double first_window_threshold_ = std::numeric_limits<double>::infinity();
  bool first_window_misfit(const Vector3& z) const noexcept;
  // The exact alpha_P variance under the identified AR(1) noise (window_noise_variance.hpp), while the noise
  // model is in use.
  WindowNoiseVariance window_noise_;
};

}  // namespace accelid
