// accelid/estimate/adaptive/adaptive_ekf.hpp: the self-calibrating estimator: alpha_P, alpha_C, alpha_S
// together with w0 and xi, sample by sample, on the exact nonlinear equation (1). Only first guesses of w0
// and xi are needed; sin(alpha), not its linearisation, is used, so swings of tens of degrees are handled.
// The choices behind it and what they were measured against: docs/tracking.md ("Design choices").
//
// State and model (adaptive_model.hpp). x = [a, a', R, w0, xi, d], d = dw0/dt; f = the RK4 map of (1) over
// one sample (sub-steps w0 h <= max_substep_phase) with its exact Jacobian F; z = R + a + v,
// H = [1 0 1 0 0 0], v ~ N(0, sigma_DK^2).
//     predict:  x- = f(x),  P- = F P F^T + Q + W
//     update:   y = z - H x-,  S = H P- H^T + sigma^2,  K = P- H^T / S,  x = x- + K y,
//               P = (I - K H) P- (I - K H)^T + K sigma^2 K^T              (Joseph form, symmetrised)
// (covariance_kernels.hpp). Q: random walks with continuous densities times dt: alpha_p_walk on R;
// omega0_walk, xi_walk, drift_walk on w0, xi, d, each "std of the change over one period of the first
// guess"; (w0, d) is an integrated walk, Q_ww += q dt^3/3, Q_wd = q dt^2/2, Q_dd = q dt; amplitude_walk, a
// white torque on a''. W: the finite memory's walks below (none with memory_whole).
//
// Start-up (startup_controller.hpp). The first startup_periods periods are fitted by batch nonlinear least
// squares (adaptive_fit.hpp); the start-up check drops a leading stretch the model does not explain; the
// filter starts at the window's first sample from the fit, its covariance times startup_inflation (the
// window's information then counts 1 + 1/inflation times), and re-reads the window (and the samples that
// arrived while the fit was deferred, "Bounded step"). Rows until then are kWarmup with NaN values. After
// reacquire_periods periods of kModelMismatch/kOutlier rows in a row, a refit of the recent window that
// explains it twice as well (rms) restarts the start-up on the samples since the run began. sigma_DK:
// noise_std, or the robust std (1.4826 MAD) of the start-up fit's residuals.
//
// Finite memory for alpha_P (finite_memory.hpp; the default, memory_whole = true gives the growing memory).
// R gets the walk q_R = 4 sigma_DK^2 / N^2 per sample, N = memory_periods damped periods of the first guess
// (or memory_s): the steady gain 2 / N of an N-sample box window. The change detector (change_detector.hpp:
// a two-sided CUSUM on y / sqrt(S m), m the running mean NIS over N, clipped at the outlier gate, drift
// change_drift, threshold change_threshold) adds the missed level squared to the variance of R once and
// restarts the memory at change_memory N. At the alarm, what the alarming run's updates K y put into a and a'
// (propagated with F; the outlier gate's recovery puts most of a step there, as if the phase were lost) is
// taken out of the phase plane and a's part added to R (a + R unchanged): left there, it separates from R
// only over the memory while the std does not know of it. Only with noise_std told and where the model-error
// evidence (below) was within its quantile for a known scale before the run: amid model error the updates
// partly follow unmodelled motion, and a scale estimated from the start-up fit absorbs model error, so that
// evidence does not show it (on hard records the move raised the RMSE, docs/tracking.md). Also only where the NIS
// test passed at the run's start and a's part has the detected shift's sign and at most its size, as a step's
// has: on a real record with dry friction a false alarm's part is neither, and moving it shifted w0 there.
// Model error: the phase plane (a, a' / w0) walks by
// amplitude_walk_sigma sigma_DK per period times max(0, m - 1), and xi by damping_walk_sigma w0 per period
// times the same excess (dry friction's equivalent damping 2 c / (pi w0 A)); both vanish where the model
// fits. alpha_p_std, omega0_std, xi_std come from memory_covariance(): the same gains applied to a
// covariance without the memory's walk and the model-error walks (the error covariance when alpha_P is
// constant and the model holds).
//
// Coloured noise (noise_model ar1, or auto while it identifies AR(1) noise; the finite memory only). alpha_P's
// error is the memory weights' quadratic form with the noise's covariance, not the white variance times the
// innovations' long-run ratio s^2 f: the filter absorbs the noise's low-frequency power into its states (the
// phase plane's model-error walk most, alpha_P's memory too), so its innovations see a fraction of it, and f
// and s^2 identified from them are biased low. So the memory's covariance carries the AR(1) as an augmented
// state with the filter's own F and gains (finite_memory.hpp, "Coloured sensor noise"; exact for any gains,
// checked against the dense quadratic form). phi and the AR(1) variance q are identified through that model,
// not from the noise model's phi (which the absorption biases short, 1.5-3x): over kCandidates phi the memory
// matches the innovations' predicted and measured mean square and discounted lag sum (finite_memory.hpp), and
// alpha_p_std is the larger of sqrt(P_RR + q P_u,RR) (times the noise model's sampling-error inflation of f)
// and the white std times sqrt(s^2 f). The candidates are carried from the start whenever noise_model is not
// white, so the coloured part is complete when the model switches on; it is used while the noise model is in
// use, or before that once the memory's own lag-sum test exceeds kColouredSignificance (the first rows after a
// start, before the noise model's test has power). An augmented EKF state was not chosen: the estimates would
// change with an identification, and the fixed 6-state kernels would grow for every method user. The estimates
// are unchanged either way (docs/tracking.md, "Coloured noise: the adaptive estimator").
//
// Robustness. |y| > outlier_gate sqrt(S) is kOutlier (predict only); after max_consecutive_outliers in a row
// the sample is used with P_aa += y^2 - S and P_a'a' += w0^2 (y^2 - S) (covariance matching: a 1-sigma
// innovation; the parameters untouched). NaN/Inf input is kGap (predict only). A non-positive S or a
// negative diagonal is kNumericalFailure with the state of before the update kept. The consistency monitor
// (consistency_monitor.hpp) tests each NIS y^2 / S, chi^2(1), over a window of one period; while it alarms,
// rows that would be kOk are kModelMismatch. Two more conditions of kOk, each at half the alarm rate (at most
// half the default rate: their excursions on clean records last a memory and the NIS is chi^2(1) only nearly,
// w0 and xi estimated, so at higher rates they flagged more than the rate, docs/consistency.md) on data the model
// explains: the model-error evidence, the running mean NIS over N without the runs of signalled
// changes (a change is not model error), within its upper quantile under the model (chi^2(2N - 1) / (2N - 1),
// F(2N - 1, dof) with an estimated noise scale; not under the AR(1) noise model, whose own tests cover it),
// because memory_covariance() leaves the model-error walks out and the std is the model's; and both CUSUM sums
// below ln(4 / alarm_rate) / (2 change_drift) (P(sum > c) ~ e^{-2 k c}): a sum on its way to an alarm means a
// level that has likely moved. The rows before a change can be seen at all stay kOk (docs/tracking.md).
// Parameter hold (parameter_hold.hpp): below hold_amplitude
// sigma_DK of swing the gains of w0, xi, d are 0 (consider filter) and d decays with hold_drift_periods.
//
// Timed steps: step(alpha, dt) propagates over the actual step (RK4 sub-steps no longer than the nominal
// ones, Q for dt, the per-sample walks scaled by dt / nominal dt); the batch fits stay on the nominal grid.
// dt NaN, Inf or <= 0: the sample is not used, the row is kGap (kWarmup before the start). dt >
// max_bridged_step() (kMaxBridgedSubsteps nominal sub-steps): the start-up begins again at this sample.
//
// Output: alpha_p = R; alpha_C, alpha_S at the current time (types.hpp) with the identified w0 and xi; the
// stds from memory_covariance(); nis = y^2 / S; the extra column params_held.
//
// Real-time. step() and filter() are noexcept and allocate nothing (the start-up buffer and the fit's
// workspace are allocated by the constructor; tests/no_allocation_test.cpp). A running step costs one RK4
// propagation with sensitivities and ~700 flops of covariance algebra (twice with the finite memory, and
// FiniteMemory::kCandidates times more with a noise model other than white: the coloured candidates).
//
// Bounded step (the default: Options::step_budget = kStepBudget; 0 or AdaptiveEkf(first_guess, options,
// kUnlimitedBudget) does every job in the step that starts it). The start-up's deferred work (the window's fit,
// the start-up check and its tail fit, a
// re-acquisition's refit: startup_controller.hpp) runs kStepBudget work units per step, a unit being one
// sample of a model propagation or fit march (adaptive_fit.hpp); the filter's replay of the buffered samples
// (the window and the samples that arrived meanwhile) runs in the same budget at kFilterWork units per
// sample until it has caught up. Meanwhile the rows are kWarmup (start-up) or the running filter's flagged
// rows (re-acquisition), as without deferral. Worst case per step, in samples' worth of work:
//     step_work() <= kFilterWork + kStepBudget + startup_samples()  (step_work_bound())
// (the last term: the fit's indivisible pieces, the full-window sinusoid fit and the median of its
// residuals, each a few flops per sample). A timed step of dt costs ceil(dt / nominal dt) propagations, in
// the running filter and in the replay alike; a start-up window with gaps computes its own consistency
// thresholds, a one-off of about a millisecond.. BM_WorstStep/<method> measures the time; the work counter
// step_work() is checked against the bound in tests/adaptive_bounded_step_test.cpp. A started filter's rows
// equal those of an estimator without the budget (kUnlimitedBudget) bit for bit; the deferral costs extra
// warmup rows: the fit's work / kStepBudget samples, then the replay (kStepBudget / kFilterWork samples per
// step). A re-acquisition's new start begins at the same sample unless the refit took longer than the
// window minus the mismatch run. A window without a swing (a fit kRankDeficient) drops, besides its older
// half, the samples that arrived while its fit was deferred: the next fit is of the newest window, so failed
// starts do not queue up (the start may then be at a later window than without the budget, and its rows
// differ from the unbudgeted ones by the different start: tests/adaptive_bounded_step_test.cpp).
//
// Observability: w0 and xi need a visible swing (amplitude >> sigma); R separates from a after about half a
// period (docs/theory.md 3.3). Near the unstable equilibrium (s = -1) the filter is valid while |a| << pi.
//
// References: the paper, "Algorithmic methods of high-precision determination of linear accelerations",
// equations (1), (9)-(13) and (18) (docs/theory.md 1, 2.4, 2.5); A. H. Jazwinski, "Stochastic Processes and
// Filtering Theory", Academic Press 1970, ch. 8 (extended Kalman filter); Y. Bar-Shalom, X. R. Li,
// T. Kirubarajan, "Estimation with Applications to Tracking and Navigation", Wiley 2001, ch. 5 (Joseph form,
// NIS and NEES consistency tests), ch. 6 (integrated white noise) and ch. 10 (EKF); D. Simon, "Optimal State
// Estimation", Wiley 2006, ch. 13 (parameter estimation by state augmentation); E. S. Page, "Continuous
// inspection schemes", Biometrika 41, 1954, 100-115 (CUSUM); F. Gustafsson, "Adaptive Filtering and Change
// Detection", Wiley 2000, ch. 3 and 9 (CUSUM on innovations, memory reset after a change); D. Siegmund,
// "Sequential Analysis", Springer 1985, ch. 2 (CUSUM run lengths).
#pragma once

#include <cassert>
#include <cmath>
#include <algorithm>
#include <cstddef>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

#include "accelid/estimate/adaptive/change_detector.hpp"
#include "accelid/estimate/adaptive/finite_memory.hpp"
#include "accelid/estimate/adaptive/startup_controller.hpp"
#include "accelid/estimate/adaptive/adaptive_fit.hpp"
#include "accelid/estimate/adaptive/adaptive_model.hpp"
#include "accelid/estimate/adaptive/parameter_hold.hpp"
#include "accelid/estimate/consistency_monitor.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

class AdaptiveEkf {
 public:
  struct Options {
    double noise_std =
        0.0;  ///< white sensor noise sigma_DK, signal units; >= 0 (0: robust std of the start-up fit's residuals)
    double startup_periods = 2.0;  ///< start-up fit window, periods of the first-guess w0; >= 0.5
    double alpha_p_walk =
        0.0;  ///< extra random walk of alpha_P, signal units / sqrt(s); >= 0 (added to the memory's)
    double memory_periods =
        2.0;  ///< alpha_P memory, damped periods of the first guess; > 0 (used unless memory_s > 0)
    double memory_s = 0.0;  ///< alpha_P memory, s; >= 0 (0: memory_periods)
    bool memory_whole =
        false;  ///< growing memory for alpha_P (constant but for alpha_p_walk): no finite memory, no detector
    double amplitude_walk_sigma =
        1.0;  ///< finite memory: torque walk as amplitude_walk, in units of sigma_DK per period; >= 0
    /// Finite memory: walk of xi, w0 per period, times the excess of the mean NIS over 1 (dry friction); >= 0
    double damping_walk_sigma = 3e-4;
    double change_threshold =
        50.0;  ///< CUSUM alarm threshold h on the normalised innovations; > 0 (inf: no detector)
    double change_drift = 0.5;  ///< CUSUM drift k, normalised innovations per sample; > 0
    double change_memory = 0.1;  ///< memory right after a detected change, fraction of the memory; in (0, 1]
    double omega0_walk = 1e-5;  ///< random walk of w0: relative std of its change over one period; >= 0
    double xi_walk = 1e-5;  ///< random walk of xi: std of its change over one period, units of w0; >= 0
    double drift_walk =
        1e-5;  ///< random walk of d: std of the change of d T / w0 (relative drift per period) over one period; >= 0
    bool estimate_drift = true;  ///< d in the state (else held at 0: w0 follows its random walk only)
    double amplitude_walk =
        0.0;  ///< white torque on a'': std of the amplitude change it causes per period, signal units; >= 0
    double omega0_initial_std =
        0.1;  ///< relative std of the first-guess w0 (only if the start-up fit fails); > 0
    double xi_initial_std =
        0.05;  ///< std of the first-guess xi, units of w0 (only if the start-up fit fails); > 0
    double drift_initial_std = 0.01;  ///< std of d T / w0 at the start (only if the start-up fit fails); > 0
    double startup_inflation =
        100.0;  ///< factor on the start-up fit's covariance before the buffer is re-read; >= 1
    double outlier_gate = 5.0;  ///< innovations beyond this many sqrt(S) are outliers; > 0 (inf: no gate)
    int max_consecutive_outliers =
        20;  ///< after this many rejections in a row the sample is used anyway; >= 1
    double max_substep_phase =
        0.02;  ///< RK4 sub-step bound w0 h, rad; in (0, 0.1] (adaptive_model.hpp: its bias)
    AdaptiveFitOptions fit;  ///< the start-up fit (frequency search, LM, its own outlier refit)
    /// Start-up check: a leading stretch whose fit residual is this times the window's typical one is not
    /// the model's, and the start moves past it; > 1 (inf: no check)
    double startup_check = 3.0;
    /// Re-run the start-up after this many periods (of the first guess) of model_mismatch or outlier rows
    /// in a row, if a fit of the recent window explains them clearly better; >= 0 (0: never)
    double reacquire_periods = 1.0;
    double alarm_rate = 1e-4;  ///< consistency test: share of clean rows flagged; 0 = off, else (0, 0.5)
    int consistency_window = 0;  ///< consistency test window W, samples; 0 = one period (<= 100), else >= 1
    /// Noise model of the consistency test and the std (noise_model.hpp): white, ar1 or auto (AR(1) while the
    /// innovations' correlation is significant); the AR(1) model scales alpha_p_std by sqrt(s^2 f).
    NoiseModelKind noise_model = NoiseModelKind::kWhite;
    /// Parameter hold (parameter_hold.hpp): w0, xi, d are held while the estimated swing is below this many
    /// sigma_DK (resumed above twice that); >= 0 (0: never held)
    double hold_amplitude = 3.0;
    /// While held, d decays with this time constant (Gauss-Markov), periods of the first guess; > 0
    double hold_drift_periods = 1.0;
    /// Deferred start-up work per step, work units ("Bounded step" above); 0: unlimited (every job completes
    /// in the step that starts it), else >= kFilterWork. The default, kStepBudget, bounds the worst step.
    int step_budget = 64;

    /// Throws std::invalid_argument naming the field and its valid range.
    void validate() const;
  };

  /// `first_guess`: w0 and xi only as starting points; dt, equilibrium and units are taken as they are.
  /// Throws std::invalid_argument for invalid parameters or options.
  explicit AdaptiveEkf(const OscillatorParameters& first_guess);
  /// With options.step_budget work units per step for the deferred work (0: kUnlimitedBudget; default kStepBudget).
  AdaptiveEkf(const OscillatorParameters& first_guess, const Options& options);
  /// With `step_budget` work units per step for the deferred start-up work, whatever options.step_budget
  /// says (kUnlimitedBudget: every job completes in the step that starts it). Throws
  /// std::invalid_argument for step_budget < kFilterWork.
  AdaptiveEkf(const OscillatorParameters& first_guess, const Options& options, long step_budget);

  /// Work units per step for the deferred work (header comment, "Bounded step"): a unit is one sample of a
  /// model propagation or fit march.
  static constexpr long kStepBudget = 64;
  static constexpr long kUnlimitedBudget = std::numeric_limits<long>::max();
  /// The work of one filter step (a propagation with sensitivities and the covariance kernels), units.
  static constexpr long kFilterWork = 4;
  /// The change detector applies the innovations' identified correlation (change_detector.hpp) only while the
  /// running mean NIS over the memory N (innovation_scale()) is below this: above, the correlation is model
  /// error the filter absorbs, not sensor noise. Under the model that mean is an exponential average of
  /// chi^2(1) values, 2 N - 1 of them in effect (sd 0.028 at the default N = 1256, upper 1e-4 quantile 1.10);
  /// correlated innovations divide that count by f_2 = 1 + 2 sum_k r_k^2 (squares of Gaussians correlate by
  /// r_k^2), which AR(1) sensor noise of 5-40 s makes 10-100, so the mean's spread is several times wider and
  /// f_2 would have to be identified too. Measured instead (change_detector_test,
  /// ChangeDetector.AdaptiveEkfCorrelationGateSeparatesNoiseFromModelError): after the start-up its largest value on
  /// default records with 1" AR(1) noise of 5, 20, 40 s is 1.35 (white: 1.24), on hard records 1.55-1.61.
  static constexpr double kCorrelationGate = 1.5;
  /// The coloured memory's own test (finite_memory.hpp, coloured_significance()) that puts its std in use
  /// before the noise model is: the lag sum's excess in std of its mean.
  static constexpr double kColouredSignificance = 5.0;

  /// One sample (signal units; NaN/Inf = gap), dt after the previous one: the estimate at that sample.
  Estimate step(double alpha) noexcept;
  /// One sample taken `dt` seconds after the previous one (a jittered time stamp): the prediction runs over
  /// that step, with its process noise. The start-up fit and a re-acquisition's fit use the nominal grid. A
  /// step within 1e-9 of the nominal dt is step(alpha), bit for bit. Any dt is accepted ("Timed steps" in
  /// the header comment): NaN, Inf or <= 0 is a gap row (the sample not used, nothing predicted; a warmup
  /// row before the start); a step longer than max_bridged_step() starts the start-up again at this sample.
  Estimate step(double alpha, double dt) noexcept;
  /// Sub-steps one timed step may take; a longer step is a restart (bounded cost per call).
  static constexpr int kMaxBridgedSubsteps = 10000;
  /// The longest timed step that is propagated, s: kMaxBridgedSubsteps nominal sub-steps.
  double max_bridged_step() const noexcept;
  /// Back to the state right after construction (start-up buffer empty).
  void reset() noexcept;
  /// Block form: out[i] = step(alpha[i]). Requires out.size() == alpha.size() (asserted).
  void run(std::span<const double> alpha, std::span<Estimate> out) noexcept {
    assert(alpha.size() == out.size() && "AdaptiveEkf::run: output span must match the input span");
    for (std::size_t i = 0; i < alpha.size(); ++i) out[i] = step(alpha[i]);
  }
  /// Skips the start-up: the prior (x0, P0) (internal units, adaptive_model.hpp) holds at the time of the
  /// next sample; `noise_std` is sigma_DK in signal units (> 0). Misuse (noise_std <= 0) is asserted.
  void reset(const adaptive::State& x0, const adaptive::Covariance& p0, double noise_std) noexcept;
  /// Fits `window` (signal units, the first samples of a record; only its first startup_samples() are used)
  /// as the start-up does and resets the filter to the fit, at the time of window[0]; the samples themselves
  /// are not filtered. Allocation-free. Returns the fit's status (on failure a broad prior from the window's
  /// spread and the first guesses is used instead).
  Status initialise_from(std::span<const double> window) noexcept;
  /// Predict (unless the prior is already at this sample's time) and update with `alpha`. step() is this
  /// plus the start-up and the Estimate; the smoother calls it directly.
  Status filter(double alpha) noexcept;
  /// The Estimate of the current state, in signal units, with `status`.
  Estimate estimate(Status status) const noexcept;

  /// The filter runs (its start-up fit done and its window re-read): rows are its estimates.
  bool started() const noexcept { return started_ && !replaying_; }
  /// The sample (counted from the last reset, 0-based) the running filter started at: the first of its
  /// start-up window.
  std::size_t start_sample() const noexcept { return start_sample_; }
  /// Work units of the last step() (the filter's own step, the deferred work, the replay), and the largest
  /// since the last reset; step_work_bound(): the documented bound of both (kUnlimitedBudget if unlimited).
  long step_work() const noexcept { return step_work_; }
  long max_step_work() const noexcept { return max_step_work_; }
  long step_work_bound() const noexcept;
  /// Samples buffered before the filter starts (startup_periods periods of the first guess).
  std::size_t startup_samples() const noexcept { return startup_.window_samples(); }
  const adaptive::State& state() const noexcept { return x_; }
  const adaptive::Covariance& covariance() const noexcept { return p_; }
  /// Of the last filter() call: the predicted state and covariance, and F of that prediction (the prior
  /// and the identity if that call did not predict).
  const adaptive::State& predicted_state() const noexcept { return x_predicted_; }
  const adaptive::Covariance& predicted_covariance() const noexcept { return p_predicted_; }
  const adaptive::Jacobian& transition() const noexcept { return transition_; }
  /// Q per sample, internal units.
  const adaptive::Covariance& process_noise() const noexcept { return q_; }
  /// sigma_DK in use, signal units (NaN before the start).
  double noise_std() const noexcept { return std::sqrt(r_) / radians_per_signal_unit_; }
  /// NIS y^2 / S of the last update (NaN after a gap).
  double nis() const noexcept { return nis_; }
  /// The start-up fit (status kWarmup before it ran).
  const AdaptiveFit& startup_fit() const noexcept { return startup_.fit(); }
  const OscillatorParameters& first_guess() const noexcept { return first_guess_; }
  const Options& options() const noexcept { return options_; }
  /// The consistency test.
  const ConsistencyMonitor& monitor() const noexcept { return monitor_; }

  /// The alpha_P memory N, samples (infinite with memory_whole).
  double memory_samples() const noexcept { return memory_.memory_samples(); }
  /// The memory in use now, samples: N in steady state, shorter after a detected change (infinite with
  /// memory_whole).
  double effective_memory_samples() const noexcept;
  /// The finite memory (finite_memory.hpp): its covariance and the coloured candidates' identification.
  const adaptive::FiniteMemory& finite_memory() const noexcept { return memory_; }
  /// The running mean NIS over the memory, floored at 1 (finite_memory.hpp): the change detector's gate.
  double innovation_scale() const noexcept { return memory_.innovation_scale(); }
  /// Changes of alpha_P the detector has signalled since the last reset.
  long changes_detected() const noexcept { return changes_detected_; }
  /// Samples the start-up has passed over as not explained by the model (start-up check), since the last
  /// reset; they were warmup rows.
  long startup_skipped() const noexcept { return startup_.skipped(); }
  /// Times the start-up was re-run on the recent window after a sustained mismatch, and taken.
  long reacquisitions() const noexcept { return startup_.reacquisitions(); }
  /// Timed steps longer than max_bridged_step() (each restarted the start-up), since the last reset.
  long long_gaps() const noexcept { return long_gaps_; }
  /// The parameter hold (parameter_hold.hpp): held() while the swing is below hold_amplitude sigma_DK.
  const adaptive::ParameterHold& parameter_hold() const noexcept { return hold_; }

  /// The method-specific output column: params_held (1 while w0, xi, d are held, else 0).
  static constexpr std::string_view kExtraOutputs[1] = {"params_held"};
  /// Writes kExtraOutputs for the current state (`t` and `estimate` unused); out.size() == 1 (asserted).
  void extra_outputs(double /*t*/, const Estimate& /*estimate*/, std::span<double> out) const noexcept {
    assert(out.size() == 1 && "AdaptiveEkf::extra_outputs: one output");
    out[0] = hold_.held() ? 1.0 : 0.0;
  }
  /// The covariance of the estimate's error if alpha_P is constant over the memory (the finite-memory
  /// covariance the Estimate reports; equal to covariance() with memory_whole).
  const adaptive::Covariance& memory_covariance() const noexcept {
    return options_.memory_whole ? p_ : memory_.covariance();
  }

 private:
  // The consistency test of step()'s output (consistency_monitor.hpp).
  Estimate checked(Estimate e) noexcept {
    if (e.status != Status::kOk) return e;
    const bool coloured = coloured_in_use();
    monitor_.push(nis_, last_innovation_);
    if (coloured) {
      e.alpha_p_std = std::max(coloured_std(), e.alpha_p_std * monitor_.std_factor());
    } else {
      e.alpha_p_std *= monitor_.std_factor();  // the noise model's sqrt(s^2 f) (1 when white)
    }
    e.status = monitor_.apply(e.status);
    return e;
  }
  // The coloured std applies: the noise model is in use, or the memory's own correlation test is significant.
  bool coloured_in_use() const noexcept {
    return memory_.coloured() &&
        (monitor_.noise().active() || memory_.coloured_significance() > kColouredSignificance);
  }
  // alpha_p_std from the memory's coloured covariance (header "Coloured noise"), signal units.
  double coloured_std() const noexcept;
  static Estimate warmup() noexcept {
    Estimate e;
    e.status = Status::kWarmup;
    return e;
  }
  void note_work(long units) noexcept {
    step_work_ = units;
    max_step_work_ = std::max(max_step_work_, units);
  }
  // One sample `dt` after the previous one (the nominal dt but for a timed step).
  Estimate step_over(double alpha, double dt) noexcept;
  Status filter(double alpha, double dt) noexcept;
  void detect_change(double innovation, double innovation_variance) noexcept;
  // The model-error condition of kOk (header "Robustness"): a checked row stays kOk only while the running
  // mean NIS is within its quantile under the model.
  Estimate gated(Estimate e) const noexcept;
  // That quantile for a noise scale estimated with `scale_dof` degrees of freedom (0: told).
  void set_model_error_gate(double scale_dof) noexcept;
  // The rate of the extra conditions of kOk (header "Robustness"): the alarm rate (1 when off), at most the
  // default one.
  double ok_condition_rate() const noexcept {
    return std::min(options_.alarm_rate > 0.0 ? options_.alarm_rate : 1.0, Options{}.alarm_rate);
  }
  // What a detected change's run moved into the state is tracked only where it can be moved into alpha_P
  // (noise_std told; header "Finite memory").
  bool tracks_change_runs() const noexcept { return !options_.memory_whole && options_.noise_std > 0.0; }
  void predict(double dt) noexcept;
  Status update(double z_radians) noexcept;
  // The filter at the time of window[0], from `fit` (a broad prior unless fit.ok()).
  void start_from_fit(std::span<const double> window, const AdaptiveFit& fit) noexcept;
  void reset_to_broad_prior(std::span<const double> window) noexcept;
  // Robust sigma_DK (signal units) from the third differences of the window; NaN if none are finite.
  double difference_noise(std::span<const double> window) noexcept;
  // options.noise_std, or the estimate from the window, floored.
  double noise_for(std::span<const double> window) noexcept;

  OscillatorParameters first_guess_;
  Options options_;
  double radians_per_signal_unit_;
  adaptive::OscillatorPropagator propagator_;
  adaptive::Covariance q_;
  adaptive::StartupController startup_;
  std::vector<double> scratch_;

  bool started_ = false;
  bool at_sample_time_ = false;  // the prior already refers to the next sample (right after a reset)
  int consecutive_outliers_ = 0;
  double r_ = kNaN;  // sigma_DK^2, rad^2
  double nis_ = kNaN;
  adaptive::State x_ = adaptive::State::Constant(kNaN);
  adaptive::Covariance p_ = adaptive::Covariance::Constant(kNaN);
  adaptive::State x_predicted_ = adaptive::State::Constant(kNaN);
  adaptive::Covariance p_predicted_ = adaptive::Covariance::Constant(kNaN);
  adaptive::Jacobian transition_ = adaptive::Jacobian::Identity();
  ConsistencyMonitor monitor_;

  adaptive::FiniteMemory memory_;
  double model_walk_unit_ = 0.0;  // rad^2 per sample
  double damping_walk_unit_ = 0.0;  // (1/s)^2 per sample
  // The CUSUM (change_detector.hpp), clipped at the outlier gate.
  adaptive::ChangeDetector change_detector_{
      options_.change_threshold, options_.change_drift,
      std::isfinite(options_.outlier_gate) ? options_.outlier_gate : 10.0};
  long changes_detected_ = 0;
  double model_error_gate_ = std::numeric_limits<double>::infinity();  // innovation_scale() bound of kOk
  // Since each CUSUM sum last left 0 (upward, downward run): the filter's updates K y, propagated with F
  // (what the run's innovations moved into the state), and the running mean NIS before the run.
  adaptive::State absorbed_up_ = adaptive::State::Zero(), absorbed_down_ = adaptive::State::Zero();
  double scale_before_up_ = 1.0, scale_before_down_ = 1.0;
  bool fitted_before_up_ = true, fitted_before_down_ = true;  // no NIS-test alarm at the run's start
  // innovation_scale() without the runs of detected changes: the model-error evidence of gated().
  double model_evidence_ = 1.0;
  double model_error_gate_dof_ = -1.0;  // the scale dof it was computed for
  double cusum_gate_ = std::numeric_limits<double>::infinity();  // CUSUM sum bound of kOk
  double move_gate_ =
      std::numeric_limits<double>::infinity();  // the same for a known scale: the move's bound
  double last_innovation_ = kNaN;  // rad
  double last_innovation_variance_ = kNaN;  // S of the last update, rad^2
  long long_gaps_ = 0;
  adaptive::ParameterHold hold_;
  double hold_decay_rate_ = 0.0;  // 1 / tau of d while held, 1/s
  long step_budget_;
  bool replaying_ = false;  // the filter re-reads the start-up's samples (rows warmup)
  std::size_t replayed_ = 0;
  std::size_t samples_seen_ = 0, start_sample_ = 0;
  long step_work_ = 0, max_step_work_ = 0;
};

}  // namespace accelid
