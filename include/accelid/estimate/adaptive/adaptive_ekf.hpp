// accelid/estimate/adaptive/adaptive_ekf.hpp: the self-calibrating estimator: alpha_P, alpha_C, alpha_S
// together with w0 and xi, sample by sample, on the exact nonlinear equation (1).
//
// Purpose. The paper's estimators (LSQ, Kalman filter, ADALINE) need w0 and xi; an error eps in w0 biases
// alpha_P by about |eps| A (docs/theory.md 3.4), and the sin(alpha) of (1) acts as an amplitude-dependent frequency
// error. This filter identifies w0 and xi from the signal itself, as it goes, and uses sin, not its
// linearisation, so amplitudes of tens of degrees are handled. Only first guesses of w0 and xi are needed.
//
// Method (chosen on evidence, measured with the tests and the benchmark of this estimator):
//  * An extended Kalman filter on the augmented state x = [a, a', R, w0, xi, d] (adaptive_model.hpp; d is the
//    drift dw0/dt, so a w0 drift of several percent per record is followed without lag), with the RK4
//    discretisation of (1) and its exact Jacobian F, and the linear measurement z = R + a + v,
//    H = [1 0 1 0 0 0]. The measurement is linear, so the EKF's only approximation is the propagation of P
//    through F about the estimate, which the start-up fit puts within ~1e-5 (relative, in w0) of the truth:
//    a second-order effect. A UKF would cost 2n + 1 = 13 propagations per sample for no measurable gain
//    (the filter already attains the Cramer-Rao bound, see below). Equations, Q from the random walks below:
//        predict:  x- = f(x),  P- = F P F^T + Q
//        update:   y = z - H x-,  S = H P- H^T + sigma^2,  K = P- H^T / S,  x = x- + K y,
//                  P = (I - K H) P- (I - K H)^T + K sigma^2 K^T              (Joseph form, symmetrised)
//  * Start-up. An EKF started from the first guesses with a broad prior is fragile: the phase error grows by
//    2 pi eps per period while R and a are still confounded. Measured on 12 seeded default records with w0
//    10 % off and xi 50 % off: in 4 of them it went through hundreds of gated samples and ended 7-12 of its
//    own stds off in alpha_P. So the first `startup_periods` periods are buffered and fitted by batch
//    nonlinear least squares (adaptive_fit.hpp: a variable-projection frequency search, then
//    Levenberg-Marquardt on the exact model); the filter starts at the first buffered sample from that fit,
//    its covariance inflated by `startup_inflation` (the window's information then counts 1 + 1/inflation
//    times, not twice), and re-reads the buffer. During the start-up the estimates are Status::kWarmup with
//    NaN values. With it, the filter's normalised errors of w0, xi and alpha_P are chi-square consistent and
//    its alpha_P RMSE equals the Cramer-Rao bound with w0, xi unknown (tests).
//  * Start-up check: the start is where the model explains the record (a release from a hand or a clamp, a
//    settling transient, a sensor that starts before the element swings: what comes before is not equation
//    (1)). The fit's residual is split into 8 segments; with m the median segment rms, a segment in the
//    front half with rms > startup_check m is not the model's, and the window up to its end is dropped
//    (warmup rows); a front that pulls the whole fit off shows instead as a fit of the last three quarters
//    whose robust residual std is startup_check times smaller than the whole window's, and the first quarter
//    is dropped; a window without an oscillation to identify (the fit is kRankDeficient: a sensor that
//    runs before the element swings) drops its older half. The buffer keeps the rest and fills up again;
//    the check repeats on each full window. It
//    needs no noise level (the median segment is the reference); the cost is one more fit per start
//    (tests/adaptive_startup_test.cpp: a hand that pulls the element over 20-40 s; the real records).
//  * Re-acquisition: after reacquire_periods periods of the first guess of rows in a row that are
//    kModelMismatch or kOutlier, the recent startup_periods window (a ring of the last inputs) is fitted. If
//    that fit's robust residual rms is below half the rms of the filter's innovations over the run, the
//    start-up runs again on the samples since the run began (warmup rows until its window is full, then the
//    check above) instead of drifting on; otherwise the mismatch is one the model itself has (the fit shares
//    it), a new start would not cure it, and the rows go on saying kModelMismatch. Tested on a w0 jump of
//    8 % (tests/adaptive_startup_test.cpp).
//  * Damping walk (finite memory): dry (Coulomb) friction of deceleration c has the equivalent viscous
//    damping xi_eq = 2 c / (pi w0 A), which grows as the amplitude A falls; the model's constant xi then
//    misses, and the innovations exceed their variance. xi gets a random walk of damping_walk_sigma w0 per
//    period of the first guess times max(0, mean NIS - 1) (the same excess as the phase-plane walk below),
//    so it is set by the data and vanishes where the model fits (docs/real-data.md).
//  * sigma_DK: noise_std, or the robust std (1.4826 MAD) of the start-up fit's residuals: everything the model
//    does not explain sample by sample, sensor noise and model error alike.
//  * Process noise (random walks; continuous densities times dt per sample): on R (alpha_p_walk), on w0, d
//    and xi (omega0_walk, drift_walk, xi_walk, expressed per period of the first guess so one value means the
//    same for a 0.1 rad/s gravimeter and a 10 rad/s pendulum), and an optional white torque on a''
//    (amplitude_walk). (w0, d) is an integrated random walk: Q_ww += q dt^3/3, Q_wd = q dt^2/2, Q_dd = q dt.
//    With memory_whole, the defaults are for a stationary element (docs/theory.md 5.3: RMSE / CRB = 0.93-1.07 over
//    40 records), and a non-stationary record needs wider walks: for docs/theory.md 5.4, alpha_p_walk 0.4"/sqrt(s),
//    omega0_walk 5e-4, xi_walk 1e-3, amplitude_walk 5" (tests/adaptive_scenarios_test.cpp). The finite
//    memory below needs none of them on docs/theory.md 5.4 (tests/adaptive_tracking_test.cpp), nor on the
//    real pendulum with dry friction (tests/adaptive_real_data_test.cpp: the damping walk).
//  * Robustness: innovation gate |y| > outlier_gate sqrt(S) => Status::kOutlier (predict only). After
//    max_consecutive_outliers rejections in a row the model, not the data, is off and the oscillation is
//    re-acquired: the sample is used with P_aa raised by y^2 - S (and P_a'a' by w0^2 times that), which makes
//    this innovation a 1-sigma one (covariance matching). Inflating all of P instead (a fading factor) was
//    tried: one burst of model error on the real pendulum then threw w0 and xi anywhere. NaN/Inf input =>
//    Status::kGap (predict only). P is symmetrised after every step; a non-positive S or a negative diagonal
//    => Status::kNumericalFailure with the state and covariance of before the update kept.
// Consistency test (consistency_monitor.hpp, docs/consistency.md): each accepted update's NIS = y^2 / S,
// chi^2(1) under the model, enters the windowed chi-square test (window: one period of the first guess);
// while it alarms, rows that would be kOk are kModelMismatch.
//  * Finite memory for alpha_P (the default; memory_whole = true restores the growing memory above, result
//    for result). alpha_P changes (the acceleration is what the instrument follows), w0, xi and d do not:
//    they keep the long memory of their small walks while R gets a random walk sized from the memory N
//    (memory_periods damped periods of the first guess, or memory_s): q_R = 4 sigma_DK^2 / N^2 per sample.
//    For a level in white noise this walk gives the steady gain K = 2 / N, an exponential memory with the
//    error variance and mean delay of an N-sample box window. Chosen over a sliding-window nonlinear fit
//    (the alternative considered): one EKF keeps the two time scales in one state at the cost of a step,
//    gaps and the gate work as before, the smoother runs over the same filter, and no window has to be
//    refitted or relinearised per sample.
//    - Change detector: a two-sided CUSUM (Page 1954) on the innovations normalised by sqrt(S) and by the
//      running mean NIS over N (so model error the filter absorbs raises no alarm), clipped at the outlier
//      gate: g = max(0, g + v - k), alarm at g > h (change_drift k = 0.5, change_threshold h = 50). An alarm
//      adds the missed level (the mean innovation since g left 0) squared to the variance of R, so the
//      filter moves to the new level within a few samples instead of gating the jump as outliers and
//      letting the oscillation absorb it; the memory restarts at change_memory N and grows by one sample per
//      sample back to N (a level that began at the change is estimated from the samples since). For white
//      innovations the mean time between false alarms is ~e^{2k(h + 1.166)} / (2 k^2) = 1e22 samples
//      (Siegmund's approximation); a change of delta innovation stds per sample is signalled after
//      ~h / (delta - k) samples, one below k only by the memory.
//    - Model error near w0 (an unmodelled harmonic, forcing): a walk of the oscillation's phase plane, a and
//      a' / w0 alike, of amplitude_walk_sigma sigma_DK per period times max(0, mean NIS - 1). None on data
//      the model explains. A white torque was tried first: it also explains a slow level change (its
//      response reaches zero frequency), took steps of alpha_P away from R and slowed a step's 50 % delay
//      from 0.37 to 1.4 memories; the phase-plane walk rings at w0.
//    - alpha_p_std is the finite-memory std: the covariance of this estimator's error when alpha_P is
//      constant and the model holds, from the same gains applied (Joseph form, valid for any gain) to a
//      second covariance without the memory's walk and the model-error walk (memory_covariance()). The
//      filter's own P (which describes a walking truth) drives the gains and the smoother.
//    - Response to a step (default scenario, N = 2 periods, mean of 4 records, docs/tracking.md): a 10"
//      step (10 sigma) is signalled after ~5 samples and 90 % followed after 11; one memory later the error
//      is within 1.5 of its std. A step below the detector (0.5 sigma) is followed by the memory alone: 50 %
//      after 0.58 N, 90 % after 1.62 N (0.37 N and 1.08 N with amplitude_walk_sigma = 0: the step's own
//      innovations raise the model-error walk).
// Output: Estimate in signal units: alpha_p = R; alpha_C, alpha_S at the current time (types.hpp) with the
// identified w0 and xi; alpha_p_std, omega0_std, xi_std from memory_covariance(); nis = y^2 / S.
//
// Timed steps (jittered time stamps): step(alpha, dt) propagates over the actual step (RK4 sub-steps no
// longer than the nominal ones, Q recomputed for dt, the per-sample walks scaled by dt / nominal dt); the
// prediction is the same function of time, so only the grid of the batch fits (start-up, re-acquisition)
// stays nominal. Every dt is handled, none aborts or costs more than kMaxBridgedSubsteps sub-steps:
//  * dt NaN, Inf or <= 0 (a time stamp that does not follow the previous one): the sample cannot be placed in
//    time; it is not used, nothing is predicted, the row is kGap (kWarmup before the start). A denormal dt is
//    a step of ~0 s: the state is predicted over it (F ~ I) and updated, as for two samples at one time.
//  * dt > max_bridged_step() (kMaxBridgedSubsteps nominal sub-steps; 1000 s at the defaults): a pause of the
//    recording, or a wrong time stamp. The phase cannot be bridged at a bounded cost, so the start-up begins
//    again at this sample (kWarmup rows until its window is full; long_gaps() counts them).
//
// Real-time guarantees. step() and filter() are noexcept and allocate nothing (the start-up buffer and the
// fit's workspace are allocated by the constructor; a test proves it with Eigen's malloc guard and a
// counting operator new). A step costs one RK4 propagation with sensitivities (4 x substeps sin/cos pairs)
// and ~700 flops of covariance algebra (the structure of F and H is used; twice with the finite memory).
// The step that ends the start-up also runs the batch fit and re-reads the buffer: a one-off cost of a few
// milliseconds (benchmark; BM_AdaptiveTrackingStep amortises it over a record).
//
// Stability and observability conditions: the oscillation must be visible (amplitude >> sigma) for w0 and
// xi to be observable; when it has decayed into the noise their variances simply stop shrinking. R is
// separated from a after about half a period (docs/theory.md 3.3: the CRB of alpha_P with w0, xi unknown is
// 3.2" for 0.48 period, 0.086" for 1 period, 0.031" for 2 at sigma = 1", A = 1800"). The RK4 sub-step keeps
// w0 h <= max_substep_phase (adaptive_model.hpp). Near the unstable equilibrium (s = -1) the filter is valid
// while |a| stays well below pi.
//
// References: the paper, "Algorithmic methods of high-precision determination of linear accelerations",
// equations (1), (9)-(13) and (18) (docs/theory.md 1, 2.4, 2.5); A. H. Jazwinski, "Stochastic Processes and
// Filtering Theory", Academic Press 1970, ch. 8 (extended Kalman filter); Y. Bar-Shalom, X. R. Li,
// T. Kirubarajan, "Estimation with Applications to Tracking and Navigation", Wiley 2001, ch. 5 (Joseph form,
// NIS and NEES consistency tests) and ch. 10 (EKF); D. Simon, "Optimal State Estimation", Wiley 2006,
// ch. 13 (EKF, parameter estimation by state augmentation); E. S. Page, "Continuous inspection schemes",
// Biometrika 41, 1954, 100-115 (CUSUM); F. Gustafsson, "Adaptive Filtering and Change Detection", Wiley 2000,
// ch. 3 and 9 (CUSUM on innovations, memory reset after a change); D. Siegmund, "Sequential Analysis",
// Springer 1985, ch. 2 (CUSUM run lengths).
#pragma once

#include <cassert>
#include <cmath>
#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "accelid/estimate/adaptive/change_detector.hpp"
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
    NoiseModelKind noise_model = NoiseModelKind::kAuto;
    /// Parameter hold (parameter_hold.hpp): w0, xi, d are held while the estimated swing is below this many
    /// sigma_DK (resumed above twice that); >= 0 (0: never held)
    double hold_amplitude = 3.0;
    /// While held, d decays with this time constant (Gauss-Markov), periods of the first guess; > 0
    double hold_drift_periods = 1.0;

    /// Throws std::invalid_argument naming the field and its valid range.
    void validate() const;
  };

  /// `first_guess`: w0 and xi only as starting points; dt, equilibrium and units are taken as they are.
  /// Throws std::invalid_argument for invalid parameters or options.
  explicit AdaptiveEkf(const OscillatorParameters& first_guess);
  AdaptiveEkf(const OscillatorParameters& first_guess, const Options& options);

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

  bool started() const noexcept { return started_; }
  /// Samples buffered before the filter starts (startup_periods periods of the first guess).
  std::size_t startup_samples() const noexcept { return startup_buffer_.size(); }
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
  const AdaptiveFit& startup_fit() const noexcept { return startup_fit_; }
  const OscillatorParameters& first_guess() const noexcept { return first_guess_; }
  const Options& options() const noexcept { return options_; }
  /// The consistency test.
  const ConsistencyMonitor& monitor() const noexcept { return monitor_; }

  /// The alpha_P memory N, samples (infinite with memory_whole).
  double memory_samples() const noexcept { return memory_samples_; }
  /// The memory in use now, samples: N in steady state, shorter after a detected change (infinite with
  /// memory_whole).
  double effective_memory_samples() const noexcept;
  /// Changes of alpha_P the detector has signalled since the last reset.
  long changes_detected() const noexcept { return changes_detected_; }
  /// Samples the start-up has passed over as not explained by the model (start-up check), since the last
  /// reset; they were warmup rows.
  long startup_skipped() const noexcept { return startup_skipped_; }
  /// Times the start-up was re-run on the recent window after a sustained mismatch, and taken.
  long reacquisitions() const noexcept { return reacquisitions_; }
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
    return options_.memory_whole ? p_ : p_memory_;
  }

 private:
  // The consistency test of step()'s output (consistency_monitor.hpp).
  Estimate checked(Estimate e) noexcept {
    if (e.status != Status::kOk) return e;
    monitor_.push(nis_, last_innovation_);
    e.alpha_p_std *= monitor_.std_factor();  // the noise model's sqrt(f) (1 when white)
    e.status = monitor_.apply(e.status);
    return e;
  }
  // Variance of the memory's walk added to R at the next prediction, rad^2.
  double offset_variance() const noexcept;
  void detect_change(double innovation, double innovation_variance) noexcept;
  void predict() noexcept;
  Status update(double z_radians) noexcept;
  void reset_to_broad_prior(std::span<const double> window) noexcept;
  // Samples at the front of `window` that the fit `fit` does not explain (start-up check), 0 if none.
  std::size_t unexplained_lead(std::span<const double> window, const AdaptiveFit& fit) noexcept;
  // Start-up on the full buffer: starts the filter (true) or drops the unexplained lead and keeps
  // buffering (false).
  bool start_from_buffer(Status& last) noexcept;
  // After a sustained mismatch: refits the recent window; restarts from it when it explains the recent data
  // better than the filter does.
  bool try_reacquire(Status& last) noexcept;
  // Robust sigma_DK (signal units) from the third differences of the window; NaN if none are finite.
  double difference_noise(std::span<const double> window) noexcept;
  // options.noise_std, or the estimate from the window, floored.
  double noise_for(std::span<const double> window) noexcept;

  OscillatorParameters first_guess_;
  Options options_;
  double radians_per_signal_unit_;
  adaptive::OscillatorPropagator propagator_;
  AdaptiveFitter fitter_;
  adaptive::Covariance q_;
  double step_dt_;  // the time since the previous sample, for predict(): first_guess_.dt unless timed

  std::vector<double> startup_buffer_;
  std::vector<double> scratch_;
  std::size_t buffered_ = 0;
  AdaptiveFit startup_fit_;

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

  // Finite memory (docs in the header comment): N, the error covariance under a constant alpha_P, the
  // CUSUM sums, the normalised-innovation scale, the samples since the last detected change.
  double memory_samples_;
  double model_walk_unit_ = 0.0;  // rad^2 per sample
  double damping_walk_unit_ = 0.0;  // (1/s)^2 per sample
  adaptive::Covariance p_memory_ = adaptive::Covariance::Constant(kNaN);
  // The CUSUM (change_detector.hpp), clipped at the outlier gate.
  adaptive::ChangeDetector change_detector_{
      options_.change_threshold, options_.change_drift,
      std::isfinite(options_.outlier_gate) ? options_.outlier_gate : 10.0};
  double innovation_scale_ = 1.0;
  double since_change_ = 0.0;
  double pending_inflation_ = 0.0;  // added to the variance of R at the next prediction, rad^2
  long changes_detected_ = 0;

  // Start-up check and re-acquisition: the last startup_samples() inputs (a ring), the current run of
  // mismatch/outlier rows and its innovation energy, the counters.
  std::vector<double> recent_;
  std::size_t recent_next_ = 0, recent_count_ = 0;
  std::size_t reacquire_samples_ = 0;  // 0: never
  std::size_t mismatch_run_ = 0;
  double mismatch_energy_ = 0.0;  // sum of squared innovations over the run, rad^2
  double last_innovation_ = kNaN;  // rad
  long startup_skipped_ = 0;
  long reacquisitions_ = 0;
  long long_gaps_ = 0;
  adaptive::ParameterHold hold_;
  double hold_decay_rate_ = 0.0;  // 1 / tau of d while held, 1/s
};

}  // namespace accelid
