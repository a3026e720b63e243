// accelid/estimate/adaptive/adaptive_fit.hpp: batch nonlinear least squares of equation (1) over a span of samples.
//
// Purpose. Fits the six numbers theta = x(t_0) = [a_0, a'_0, R, w0, xi, d] (adaptive_model.hpp, internal
// units; d, the drift of w0, only if estimate_drift, else held at 0) that make the exact nonlinear model
// reproduce a recorded span of the angle signal:
//     min_theta  sum_k (alpha*_k - R - a_k(theta))^2,   a_k(theta) = the RK4 solution of (1) at t_k = k dt.
// It is used twice: (a) to start the adaptive EKF (adaptive_ekf.hpp) from the first couple of periods, so
// first guesses 10 % off in w0 and 50 % off in xi (or worse) do not matter; (b) as the batch reference of the
// whole record that the fixed-interval smoother (adaptive_smoother.hpp) must reproduce.
//
// Method.
//  1. Frequency search (docs/theory.md 3.3, variable projection). On the first `search_periods` periods of the
//     first guess, the damped-sinusoid model alpha* = P + e^{-xi t}(C sin mu t + S cos mu t) is linear in
//     (P, C, S); for each trial rate mu on a geometric grid [search_min_ratio, search_max_ratio] times the
//     first-guess rate its residual is a 3-column least-squares problem (RowQr<3>); the best grid point is
//     refined by a parabola in log(mu). Near the unstable equilibrium the basis is (sinh, cosh).
//  2. Start values: a_0 = S, a'_0 = mu C - xi S, R = P, w0^2 = mu_lin^2 + s xi^2 with the amplitude
//     correction of the pendulum, mu_lin = mu 2 K(k) / pi, k = sin(A/2) (K: complete elliptic integral of
//     the first kind; the period of (1) is 4 K(k) / w0), A the fitted amplitude in the middle of the window.
//  3. Levenberg-Marquardt on the exact nonlinear model, with the residual Jacobian from the variational
//     equations (the cumulative product of the exact one-step Jacobians of adaptive_model.hpp), solved by
//     QR (RowQr<5> with the damping rows sqrt(lambda) D e_i, D = running maximum of the column norms;
//     More 1978). The span is fitted in doubling lengths (2, 4, 8, ... search windows) so that the
//     phase extrapolated from the previous length stays well inside the basin of convergence.
//  4. Robust refit: residuals beyond `outlier_gate` times the robust scale 1.4826 median|r| are excluded and
//     the fit is repeated once. NaN/Inf samples are gaps and never enter.
// Covariance: noise_std^2 (J^T J)^{-1} at the solution (the Gauss-Newton / Cramer-Rao approximation), with
// noise_std the rms residual of the used samples (n - 5 degrees of freedom).
//
// Guarantees: fit() and refine() allocate nothing when the span is no longer than `capacity` (the EKF sizes
// it to its start-up window); they never throw for bad data: failure is reported in AdaptiveFit::status.
// Cost: (grid points) x (search samples) x 40 flops for the search, then about 300 flops per sample and
// LM iteration.
//
// Conditions: the span should hold at least about one period of a visible oscillation (amplitude well above
// the noise) or w0/xi are not identifiable: that is reported as Status::kRankDeficient.
//
// References: the paper (see docs/theory.md 3.3 for the 5-parameter model and its Cramer-Rao bound);
// G. H. Golub, V. Pereyra, "Separable nonlinear least squares: the variable projection method and its
// applications", Inverse Problems 19 (2003) R1-R26; J. J. More, "The Levenberg-Marquardt algorithm:
// implementation and theory", Lecture Notes in Mathematics 630 (1978) 105-116; H. B. Nielsen, "Damping
// parameter in Marquardt's method", IMM-REP-1999-05 (the lambda update); for the pendulum period,
// M. Abramowitz, I. Stegun, "Handbook of Mathematical Functions", 17.3.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_model.hpp"
#include "accelid/estimate/adaptive/adaptive_row_qr.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

struct AdaptiveFitOptions {
  double search_periods = 2.0;  ///< frequency-search window, in periods of the first guess; >= 0.5
  double search_min_ratio = 0.4;  ///< lowest trial rate / first-guess rate; in (0, search_max_ratio)
  double search_max_ratio = 1.6;  ///< highest trial rate / first-guess rate; > search_min_ratio
  double search_step = 0.01;  ///< relative spacing of the trial rates; in (0, 0.1]
  int max_iterations = 60;  ///< Levenberg-Marquardt iterations per stage; >= 1
  double tolerance = 1e-10;  ///< stop when ||D step|| <= tolerance (||D theta|| + tolerance); in (0, 1e-3]
  double outlier_gate = 5.0;  ///< refit without residuals beyond this many robust stds; > 1 (inf: never)
  double max_substep_phase =
      0.02;  ///< RK4 sub-step bound w0 h, rad; in (0, 0.1] (adaptive_model.hpp: its bias)
  bool estimate_drift = true;  ///< fit d = dw0/dt too (else d = 0); AdaptiveEkf sets it from its own option

  /// Throws std::invalid_argument naming the field and its valid range.
  void validate() const;
};

/// Result of a batch fit. States are in internal units (adaptive_model.hpp).
struct AdaptiveFit {
  adaptive::State x0 = adaptive::State::Constant(kNaN);  ///< theta: the state at the first sample of the span
  adaptive::Covariance covariance =
      adaptive::Covariance::Constant(kNaN);  ///< noise_std^2 (J^T J)^{-1}; d row 0 if not fitted
  double noise_std = kNaN;  ///< rms residual of the used samples (n - p dof, p = 5 or 6), rad
  double robust_std = kNaN;  ///< 1.4826 median |residual| of all finite samples, rad
  double cost = kNaN;  ///< sum of squared residuals of the used samples, rad^2
  long used_samples = 0;  ///< finite samples inside the outlier gate
  long rejected_samples = 0;  ///< finite samples outside it
  int iterations = 0;  ///< Levenberg-Marquardt iterations, all stages
  /// kOk; kWarmup (fewer than 7 finite samples); kRankDeficient (w0/xi/R not separable on this span, or the
  /// oscillation is too weak to identify them: std(w0) >= 1 % of w0 or std(xi) >= 0.1 w0);
  /// kNumericalFailure (the model could not be integrated, e.g. a search that diverged).
  Status status = Status::kNumericalFailure;

  bool ok() const noexcept { return status == Status::kOk; }
};

namespace adaptive {
/// The frequency search's damped-sinusoid least squares P + b_C(t) C + b_S(t) S, one row per add (the basis
/// by a rotation recurrence), so that a fit over every sample can be spread over calls (adaptive_fit.cpp).
struct SinusoidRows {
  RowQr<3> qr;
  double decay = 1.0, turn_s = 0.0, turn_c = 1.0, cross = -1.0, basis_s = 0.0, basis_c = 1.0;
  std::size_t stride = 1, next = 0;
};
}  // namespace adaptive

class AdaptiveFitter {
 public:
  /// `first_guess`: w0, xi (only as starting points), dt, equilibrium, units of the signal. `capacity`: the
  /// longest span fitted without allocating. Throws std::invalid_argument on bad parameters or options.
  AdaptiveFitter(const OscillatorParameters& first_guess, const AdaptiveFitOptions& options = {},
                 std::size_t capacity = 0);

  /// Full fit of `alpha` (signal units; NaN = gap): search, LM in doubling lengths, robust refit.
  AdaptiveFit fit(std::span<const double> alpha);
  /// LM over the whole span from `start` (internal units), then the robust refit; no search.
  AdaptiveFit refine(std::span<const double> alpha, const adaptive::State& start);
  /// Step 1 and 2 only: the start values from the damped-sinusoid search on the first search window.
  /// Returns NaNs when the span holds fewer than 6 finite samples.
  adaptive::State search(std::span<const double> alpha) const noexcept;

  /// Sum of squared residuals of the model started at `x0` against `alpha` (gaps skipped), rad^2.
  double cost(std::span<const double> alpha, const adaptive::State& x0) const noexcept;
  /// Cramer-Rao bound of theta for `samples` consecutive samples with white noise `noise_std` (rad):
  /// noise_std^2 (J^T J)^{-1} with J evaluated at the true `x0` (the Fisher information of the model).
  /// `with_drift` false: d known (the 5-parameter bound of docs/theory.md 3.3); its row is then 0.
  adaptive::Covariance cramer_rao_bound(const adaptive::State& x0, long samples, double noise_std,
                                        bool with_drift) const noexcept;

  /// The fit as a resumable job, for a caller with a time budget per call (the adaptive filter's start-up):
  /// begin() a full fit of `alpha` (or begin_refine() from `start`), which must stay valid and no longer than
  /// the capacity (asserted) until the job is done; advance(budget) runs the job's work units until `budget`
  /// (decremented by the work done) is spent or the fit is done (then true, and result() holds it). A unit is
  /// one sample of a model march (a propagation, with sensitivities and a QR row in the LM stages) or one row
  /// of the frequency search; the indivisible pieces cost at most max_chunk() units (the search's full-sample
  /// sinusoid fit, the median of the residuals), so one call does at most budget + max_chunk() - 1 units.
  /// fit() and refine() are begin + advance without a limit: the same result, bit for bit.
  void begin(std::span<const double> alpha) noexcept;
  void begin_refine(std::span<const double> alpha, const adaptive::State& start) noexcept;
  bool advance(long& budget) noexcept;
  const AdaptiveFit& result() const noexcept { return job_.result; }
  /// An upper bound of the work units of a fit of `samples` samples (every LM stage at max_iterations).
  long max_work(std::size_t samples) const noexcept;
  /// The largest indivisible piece of a job on a span of `samples`, units.
  static long max_chunk(std::size_t samples) noexcept { return static_cast<long>(samples) + 1; }

  const OscillatorParameters& first_guess() const noexcept { return first_guess_; }
  const AdaptiveFitOptions& options() const noexcept { return options_; }

  /// search() in pieces, for a caller with a budget per call (the window fit's acquisition): the finite count,
  /// one trial rate per piece, the parabola's two neighbours, the start values' rows one per piece.
  /// search_begin() on `alpha` (which must stay valid until done), then search_step() until phase is kDone;
  /// each returns the piece's work units (one per row of the search); start holds the result (search()'s,
  /// bit for bit).
  struct SearchJob {
    enum class Phase { kCount, kGrid, kBelow, kAbove, kStartValues, kStartRows, kDone };
    Phase phase = Phase::kCount;
    std::span<const double> window;
    std::size_t stride = 1;
    double spacing = 0.0, low = 0.0;
    int points = 0, next = 0, best = -1;
    double best_ssq = std::numeric_limits<double>::infinity(), below = 0.0, log_ratio = 0.0;
    adaptive::State start = adaptive::State::Constant(kNaN);
    adaptive::SinusoidRows rows;  // the start values' fit over every sample
    double rate = 0.0;
  };
  SearchJob search_begin(std::span<const double> alpha) const noexcept;
  long search_step(SearchJob& job) const noexcept;

 private:
  // A march of the model from x over alpha[0, length), one sample per march_step().
  struct March {
    adaptive::State x;
    adaptive::Jacobian sensitivity;
    RowQr<adaptive::kStateSize> qr;
    double cost = 0.0;
    std::size_t k = 0, length = 0;
    bool use_mask = false, jacobian = false, failed = false;
  };
  // Levenberg-Marquardt in pieces: one march sample, or the solve of one iteration, per lm_step().
  struct Lm {
    adaptive::State theta, trial, scale;
    RowQr<adaptive::kStateSize> qr;
    March march;
    double cost = 0.0, damping = 0.0, growth = 2.0, predicted = 0.0, scaled_step = 0.0, scaled_theta = 0.0;
    int iteration = 0;
    bool trial_phase = false, done = true;
  };
  // The whole fit: search, LM stages, the residual pass, the median, the gate, the refit, the final march.
  struct Job {
    enum class Phase { kIdle, kSearch, kStages, kResiduals, kMedian, kGate, kRefit, kFinal, kDone };
    Phase phase = Phase::kIdle;
    std::span<const double> alpha;
    SearchJob search;
    Lm lm;
    March march;
    adaptive::State theta;
    std::size_t length = 0;
    int iterations = 0;
    long finite = 0, rejected = 0;
    double limit = 0.0;
    AdaptiveFit result;
  };
  double search_ssq(const SearchJob& job, double log_ratio) const noexcept;
  adaptive::State start_values(std::span<const double> window, double rate,
                               const adaptive::SinusoidRows& rows) const noexcept;
  void march_begin(March& m, const adaptive::State& x0, std::size_t length, bool use_mask,
                   bool jacobian) const noexcept;
  bool march_step(March& m, std::span<const double> alpha) const noexcept;
  void lm_begin(Lm& lm, const adaptive::State& theta, std::size_t length, bool use_mask) const noexcept;
  long lm_step(Lm& lm, std::span<const double> alpha) const noexcept;
  long job_step() noexcept;
  void conclude() noexcept;

  // Integrates from x0 over alpha[0, count): cost of the samples with mask 1 (all finite ones if the mask is
  // not used), and, if qr != nullptr, the rows of the residual Jacobian. Returns +inf if the model blows up.
  double march(std::span<const double> alpha, const adaptive::State& x0, bool use_mask,
               RowQr<adaptive::kStateSize>* qr) const noexcept;
  // Levenberg-Marquardt from `theta` over `alpha`; returns the iterations used (theta updated in place).
  int levenberg_marquardt(std::span<const double> alpha, adaptive::State& theta,
                          bool use_mask) const noexcept;
  void ensure_capacity(std::size_t samples);
  // Number of fitted parameters (leading columns): 6 with the drift, 5 without.
  int parameters() const noexcept {
    return options_.estimate_drift ? adaptive::kStateSize : adaptive::kStateSize - 1;
  }

  OscillatorParameters first_guess_;
  AdaptiveFitOptions options_;
  double radians_per_signal_unit_;
  adaptive::OscillatorPropagator propagator_;
  long search_samples_;
  std::vector<double> residual_workspace_;
  std::vector<std::uint8_t> mask_;
  Job job_;
};

}  // namespace accelid
