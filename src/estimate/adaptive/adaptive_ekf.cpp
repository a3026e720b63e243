#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/adaptive/adaptive_options_table.hpp"

#include "accelid/estimate/adaptive/covariance_kernels.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

#include "accelid/estimate/kernels/quantiles.hpp"

namespace accelid {
namespace {

using adaptive::kAngle;
using adaptive::kDrift;
using adaptive::kOffset;
using adaptive::kOmega0;
using adaptive::kRate;
using adaptive::kXi;

using adaptive::kMadToStd;
// Asymptotic efficiency of the median absolute deviation against the sample std for Gaussian data.
constexpr double kMadEfficiency = 0.3675;
// Floor of sigma_DK, rad (2e-7"): keeps S away from 0 on noise-free synthetic data.
constexpr double kMinimumNoise = 1e-12;
// Fewer finite samples than this in the start-up window: keep warming up.
constexpr long kMinimumStartupSamples = adaptive::kStateSize + 1;

const OscillatorParameters& validated(const OscillatorParameters& p) {
  p.validate();
  return p;
}
const AdaptiveEkf::Options& validated(const AdaptiveEkf::Options& o) {
  o.validate();
  return o;
}

AdaptiveFitOptions fit_options_of(const AdaptiveEkf::Options& o) {
  AdaptiveFitOptions fit = o.fit;
  fit.estimate_drift = o.estimate_drift;
  return fit;
}

double memory_length(const OscillatorParameters& p, const AdaptiveEkf::Options& o) {
  if (o.memory_whole) return std::numeric_limits<double>::infinity();
  const double seconds =
      o.memory_s > 0.0 ? o.memory_s : o.memory_periods * 2.0 * std::numbers::pi / p.damped_rate();
  return std::max(1.0, seconds / p.dt);
}

std::size_t startup_length(const OscillatorParameters& p, double periods) {
  const double samples = periods * 2.0 * std::numbers::pi / (p.damped_rate() * p.dt);
  return static_cast<std::size_t>(std::max<long>(kMinimumStartupSamples, std::lround(samples)));
}

// Q per sample from the continuous random-walk densities of the options (adaptive_ekf.hpp).
adaptive::Covariance process_noise_of(const OscillatorParameters& p, const AdaptiveEkf::Options& o,
                                      double radians_per_signal_unit) {
  const double dt = p.dt;
  const double period = 2.0 * std::numbers::pi / p.omega0;
  // "std of the change over one period" -> density (variance per second) = std^2 / period.
  const double omega0_density = std::pow(o.omega0_walk * p.omega0, 2) / period;
  const double xi_density = std::pow(o.xi_walk * p.omega0, 2) / period;
  // d T / w0 changes by drift_walk per period: d by drift_walk w0 / T.
  const double drift_density =
      o.estimate_drift ? std::pow(o.drift_walk * p.omega0 / period, 2) / period : 0.0;
  const double offset_density = std::pow(o.alpha_p_walk * radians_per_signal_unit, 2);
  // A white torque of density q on a'' changes a' by sqrt(q T) over a period, i.e. the amplitude by
  // sqrt(q T) / w0: q = (amplitude change * w0)^2 / T.
  const double torque_density = std::pow(o.amplitude_walk * radians_per_signal_unit * p.omega0, 2) / period;
  adaptive::Covariance q = adaptive::Covariance::Zero();
  // Integrated white noise over dt (the continuous white-noise acceleration model, Bar-Shalom et al. 2001,
  // ch. 6): [[dt^3/3, dt^2/2], [dt^2/2, dt]] q.
  q(kAngle, kAngle) = torque_density * dt * dt * dt / 3.0;
  q(kAngle, kRate) = q(kRate, kAngle) = torque_density * dt * dt / 2.0;
  q(kRate, kRate) = torque_density * dt;
  q(kOffset, kOffset) = offset_density * dt;
  // w0: its own walk plus the integrated walk of d.
  q(kOmega0, kOmega0) = omega0_density * dt + drift_density * dt * dt * dt / 3.0;
  q(kOmega0, kDrift) = q(kDrift, kOmega0) = drift_density * dt * dt / 2.0;
  q(kDrift, kDrift) = drift_density * dt;
  q(kXi, kXi) = xi_density * dt;
  return q;
}

}  // namespace

void AdaptiveEkf::Options::validate() const {
  validate_rows<AdaptiveEkfOptions>(*this, kAdaptiveOptionRows);
  kAdaptiveFitNested.validate(*this);
}

AdaptiveEkf::AdaptiveEkf(const OscillatorParameters& first_guess) : AdaptiveEkf(first_guess, Options{}) {}

AdaptiveEkf::AdaptiveEkf(const OscillatorParameters& first_guess, const Options& options)
    : AdaptiveEkf(first_guess, options, options.step_budget == 0 ? kUnlimitedBudget : options.step_budget) {}

AdaptiveEkf::AdaptiveEkf(const OscillatorParameters& first_guess, const Options& options, long step_budget)
    : first_guess_(validated(first_guess)),
      options_(validated(options)),
      radians_per_signal_unit_(radians_per_unit(first_guess.units)),
      // Sub-steps sized for the fastest w0 the start-up search may find.
      propagator_(first_guess.equilibrium, first_guess.dt,
                  adaptive::substeps_for(first_guess.omega0 * std::max(1.0, options.fit.search_max_ratio),
                                         first_guess.dt, options.max_substep_phase)),
      q_(process_noise_of(first_guess, options, radians_per_signal_unit_)),
      startup_(first_guess,
               {.window = startup_length(first_guess, options.startup_periods),
                .reacquire_samples = options.reacquire_periods > 0.0
                    ? std::max<std::size_t>(1, startup_length(first_guess, options.reacquire_periods))
                    : 0,
                .startup_check = options.startup_check,
                .max_substep_phase = options.max_substep_phase,
                .fit = fit_options_of(options),
                .budget = step_budget}),
      scratch_(startup_.window_samples(), 0.0),
      monitor_({.alarm_rate = options.alarm_rate,
                .window = options.consistency_window,
                .noise_model = options.noise_model},
               options.consistency_window > 0 ? options.consistency_window
                                              : default_consistency_window(first_guess),
               whiteness_period(first_guess)),
      memory_(memory_length(first_guess, options), options.change_memory),
      // xi's variance per sample for damping_walk_sigma w0 per period of the first guess.
      damping_walk_unit_(std::pow(options.damping_walk_sigma * first_guess.omega0, 2) * first_guess.dt *
                         first_guess.omega0 / (2.0 * std::numbers::pi)),
      hold_(options.hold_amplitude),
      hold_decay_rate_(first_guess.omega0 / (2.0 * std::numbers::pi * options.hold_drift_periods)),
      step_budget_(step_budget) {
  require_parameter(step_budget >= kFilterWork, "step_budget", static_cast<double>(step_budget),
                    "must be >= one filter step of work");
  // A CUSUM sum of drift k on white unit innovations exceeds c with probability ~e^{-2 k c}: each side at a
  // quarter of the rate.
  cusum_gate_ = std::log(4.0 / ok_condition_rate()) / (2.0 * options_.change_drift);
  // The coloured candidates are carried whenever the noise model may be in use (finite_memory.hpp).
  memory_.set_coloured(options_.noise_model != NoiseModelKind::kWhite && !options_.memory_whole);
  reset();
  // The consistency thresholds for a start-up window without gaps, computed here rather than in the step that
  // starts the filter: noise_for() finds them in place (a window with gaps computes its own, a one-off).
  if (options_.noise_std == 0.0) {
    const double dof = kMadEfficiency *
        std::max<double>(static_cast<double>(startup_.window_samples()) - adaptive::kStateSize, 1.0);
    monitor_.set_scale_dof(dof);
    set_model_error_gate(dof);
  } else {
    set_model_error_gate(0.0);
  }
}

void AdaptiveEkf::reset() noexcept {
  startup_.reset();
  started_ = false;
  replaying_ = false;
  replayed_ = 0;
  samples_seen_ = 0;
  start_sample_ = 0;
  step_work_ = 0;
  max_step_work_ = 0;
  at_sample_time_ = false;
  consecutive_outliers_ = 0;
  r_ = kNaN;
  nis_ = kNaN;
  x_.setConstant(kNaN);
  p_.setConstant(kNaN);
  x_predicted_.setConstant(kNaN);
  p_predicted_.setConstant(kNaN);
  transition_.setIdentity();
  monitor_.reset();
  memory_.reset();
  change_detector_.reset();
  changes_detected_ = 0;
  absorbed_up_.setZero();
  absorbed_down_.setZero();
  last_innovation_ = kNaN;
  long_gaps_ = 0;
  hold_.reset();
}

void AdaptiveEkf::reset(const adaptive::State& x0, const adaptive::Covariance& p0,
                        double noise_std) noexcept {
  assert(noise_std > 0.0 && "AdaptiveEkf::reset: noise_std must be > 0");
  x_ = x0;
  p_ = 0.5 * (p0 + p0.transpose());
  const double sigma = std::max(noise_std * radians_per_signal_unit_, kMinimumNoise);
  r_ = sigma * sigma;
  // The model-error walk's unit: amplitude_walk_sigma sigma_DK per period of the first guess, as a variance
  // per sample of a (and w0^2 of it for a').
  model_walk_unit_ = options_.memory_whole ? 0.0
                                           : std::pow(options_.amplitude_walk_sigma, 2) * r_ *
          first_guess_.dt * first_guess_.omega0 / (2.0 * std::numbers::pi);
  started_ = true;
  at_sample_time_ = true;
  consecutive_outliers_ = 0;
  nis_ = kNaN;
  x_predicted_ = x_;
  p_predicted_ = p_;
  transition_.setIdentity();
  // The start (a fit of the start-up window, or a prior) is a level over the whole memory.
  memory_.start(p_);
  change_detector_.reset();
  absorbed_up_.setZero();
  absorbed_down_.setZero();
  scale_before_up_ = scale_before_down_ = 1.0;
  fitted_before_up_ = fitted_before_down_ = true;
  model_evidence_ = 1.0;
}

double AdaptiveEkf::max_bridged_step() const noexcept {
  return first_guess_.dt * static_cast<double>(std::max(1, kMaxBridgedSubsteps / propagator_.substeps()));
}

double AdaptiveEkf::effective_memory_samples() const noexcept {
  return options_.memory_whole ? memory_.memory_samples() : memory_.effective_memory();
}

void AdaptiveEkf::detect_change(double innovation, double s) noexcept {
  // The CUSUM (change_detector.hpp) on the innovation normalised by sqrt(S) and by its own running mean square,
  // so that model error the filter absorbs (NIS above 1) does not raise alarms. It identifies the innovations'
  // correlation itself, away from changes (not the noise model's window, which a change's transient raises),
  // and applies it only while the running mean NIS is below 1.5: above, the correlation is model error the
  // filter absorbs (a resonant harmonic, drift), not sensor noise, and scaling by it hid real changes.
  const double scale = std::sqrt(s * memory_.innovation_scale());
  // A run starts at this sample where its sum is 0.
  if (change_detector_.up() == 0.0) {
    absorbed_up_.setZero();
    scale_before_up_ = model_evidence_;
    fitted_before_up_ = !monitor_.variance_alarm();
  }
  if (change_detector_.down() == 0.0) {
    absorbed_down_.setZero();
    scale_before_down_ = model_evidence_;
    fitted_before_down_ = !monitor_.variance_alarm();
  }
  if (change_detector_.push_identified(innovation / scale, memory_.innovation_scale() < kCorrelationGate)) {
    // The change's size: the mean innovation since the CUSUM left 0, the level the filter has missed. Its
    // square is added to the variance of alpha_P at the next prediction, so the filter moves to the new level
    // at once, and the memory restarts short.
    const double shift = change_detector_.shift() * scale;
    const bool up = shift > 0.0;
    // What the run's innovations put into the oscillation (the gate's recovery most: a step looks like a lost
    // phase) belongs to alpha_P: a moves into R (the prediction a + R unchanged), a' is set back. Left in the
    // phase plane it separates from R only over the memory, with a std that does not know of it. Only where the
    // model fitted before the run, by evidence a told noise scale gives and the NIS test passing, and where the
    // part is a step's: of the detected shift's sign and at most its size (header "Finite memory").
    const double scale_before = up ? scale_before_up_ : scale_before_down_;
    const bool fitted_before = up ? fitted_before_up_ : fitted_before_down_;
    const adaptive::State& moved = up ? absorbed_up_ : absorbed_down_;
    if (tracks_change_runs() && fitted_before && scale_before <= move_gate_ && moved(kAngle) * shift > 0.0 &&
        std::abs(moved(kAngle)) <= std::abs(shift)) {
      x_(kOffset) += moved(kAngle);
      x_(kAngle) -= moved(kAngle);
      x_(kRate) -= moved(kRate);
    }
    // The run's innovations are the change's, not model error: the evidence of model error as before the run.
    // (The filter's own running mean, which sizes its model-error walks, keeps them: a change of w0 is
    // signalled too, and its walks are needed.)
    model_evidence_ = scale_before;
    absorbed_up_.setZero();
    absorbed_down_.setZero();
    memory_.restart(shift * shift);
    ++changes_detected_;
  }
}

Estimate AdaptiveEkf::gated(Estimate e) const noexcept {
  if (e.status != Status::kOk || !(options_.alarm_rate > 0.0) || options_.memory_whole) return e;
  // The model-error walks are not in memory_covariance(): while they are sizeable, alpha_p_std is the model's
  // and the model does not hold. A CUSUM sum on its way to an alarm: the level has likely moved already.
  // Under the AR(1) noise model the NIS's excess is the noise's (its own std and tests account for it).
  const bool coloured = coloured_in_use();
  const double cusum = std::max(change_detector_.up(), change_detector_.down());
  if ((!coloured && model_evidence_ > model_error_gate_) || cusum > cusum_gate_) {
    e.status = Status::kModelMismatch;
  }
  return e;
}

void AdaptiveEkf::set_model_error_gate(double scale_dof) noexcept {
  if (options_.memory_whole) return;  // no model-error walk, no detector
  if (scale_dof == model_error_gate_dof_) return;
  model_error_gate_dof_ = scale_dof;
  // innovation_scale() is an exponential mean over N of NIS values, chi^2(1) under the model: chi^2(nu) / nu
  // with nu = 2 N - 1 (the weights' 1 / sum w^2), divided by the scale's chi^2(dof) / dof when it was
  // estimated. At half the rate, as each of the monitor's two tests (Bonferroni).
  const double nu = 2.0 * memory_.memory_samples() - 1.0;
  const double a = 0.5 * ok_condition_rate();
  move_gate_ = chi_squared_upper_quantile(nu, a) / nu;
  model_error_gate_ = scale_dof > 0.0 ? fisher_f_upper_quantile(nu, scale_dof, a) : move_gate_;
}

double AdaptiveEkf::coloured_std() const noexcept {
  // alpha_P's variance under the AR(1) the coloured candidates identify (finite_memory.hpp).
  const double variance = memory_.coloured_fit().offset_variance;
  // f's sampling error (noise_model.hpp, "The std"): the monitor's inflation of s^2 f.
  const NoiseParameters& m = monitor_.noise().parameters();
  const double f = m.mean_square * m.variance_ratio;
  const double factor = monitor_.std_factor();
  const double inflation = f > 0.0 ? std::max(1.0, factor / std::sqrt(f)) : 1.0;
  return std::sqrt(std::max(variance, 0.0)) * inflation / radians_per_signal_unit_;
}

double AdaptiveEkf::difference_noise(std::span<const double> window) noexcept {
  // Used only when the start-up fit failed (there is no residual to take the scale of). The third
  // difference alpha_{k+2} - 3 alpha_{k+1} + 3 alpha_k - alpha_{k-1} holds (w0 dt)^3 A of the oscillation
  // (2e-6 A at 60 samples per period) and sqrt(20) sigma of white noise (1 + 9 + 9 + 1); its median is blind
  // to outliers.
  std::size_t count = 0;
  for (std::size_t k = 1; k + 2 < window.size(); ++k) {
    const double d = window[k + 2] - 3.0 * window[k + 1] + 3.0 * window[k] - window[k - 1];
    if (std::isfinite(d)) scratch_[count++] = std::abs(d);
  }
  if (count == 0) return kNaN;
  const auto middle = scratch_.begin() + static_cast<std::ptrdiff_t>(count / 2);
  std::nth_element(scratch_.begin(), middle, scratch_.begin() + static_cast<std::ptrdiff_t>(count));
  return kMadToStd * *middle / std::sqrt(20.0);
}

void AdaptiveEkf::reset_to_broad_prior(std::span<const double> window) noexcept {
  // Offset: the window mean; amplitude scale: the largest excursion from it. Everything else broad.
  double sum = 0.0;
  long count = 0;
  for (const double v : window) {
    if (std::isfinite(v)) {
      sum += v * radians_per_signal_unit_;
      ++count;
    }
  }
  const double offset = count > 0 ? sum / static_cast<double>(count) : 0.0;
  double amplitude = 0.0;
  for (const double v : window) {
    if (std::isfinite(v)) amplitude = std::max(amplitude, std::abs(v * radians_per_signal_unit_ - offset));
  }
  amplitude = std::max(amplitude, kMinimumNoise);
  const double omega0 = first_guess_.omega0;
  adaptive::State x0;
  x0(kAngle) =
      window.empty() || !std::isfinite(window[0]) ? 0.0 : window[0] * radians_per_signal_unit_ - offset;
  x0(kRate) = 0.0;
  x0(kOffset) = offset;
  x0(kOmega0) = omega0;
  x0(kXi) = first_guess_.xi;
  x0(kDrift) = 0.0;
  const double period = 2.0 * std::numbers::pi / omega0;
  adaptive::State variances;
  variances << amplitude * amplitude, std::pow(omega0 * amplitude, 2), amplitude * amplitude,
      std::pow(options_.omega0_initial_std * omega0, 2), std::pow(options_.xi_initial_std * omega0, 2),
      options_.estimate_drift ? std::pow(options_.drift_initial_std * omega0 / period, 2) : 0.0;
  reset(x0, variances.asDiagonal(), noise_for(window));
}

double AdaptiveEkf::noise_for(std::span<const double> window) noexcept {
  if (options_.noise_std > 0.0) return options_.noise_std;
  // Preferred: the robust scale of the start-up fit's residuals: what the model does not explain at the
  // sample level, sensor noise and model error alike (friction that is not viscous, a harmonic disturbance),
  // which is what the filter must expect of an innovation. Without a fit: the white noise alone.
  const double sigma = startup_.fit().ok() && startup_.fit().robust_std > 0.0
      ? startup_.fit().robust_std / radians_per_signal_unit_
      : difference_noise(window);
  // The consistency test must allow for this estimate's own scatter (consistency_monitor.hpp, "Estimated
  // noise scale"): a median-based scale of n residuals of a fit of kStateSize parameters has the variance of
  // a chi-square estimate with kMadEfficiency (n - kStateSize) degrees of freedom.
  const auto finite = std::count_if(window.begin(), window.end(), [](double v) { return std::isfinite(v); });
  const double dof =
      kMadEfficiency * std::max<double>(static_cast<double>(finite) - adaptive::kStateSize, 1.0);
  monitor_.set_scale_dof(dof);
  set_model_error_gate(dof);
  const double floor = kMinimumNoise / radians_per_signal_unit_;
  return std::isfinite(sigma) ? std::max(sigma, floor) : floor;
}

Status AdaptiveEkf::initialise_from(std::span<const double> whole) noexcept {
  // The fitter's workspace holds startup_samples(): a longer window would allocate.
  const std::span<const double> window = whole.first(std::min(whole.size(), startup_.window_samples()));
  const AdaptiveFit& fit = startup_.fit_window(window);
  start_from_fit(window, fit);
  return fit.status;
}

void AdaptiveEkf::start_from_fit(std::span<const double> window, const AdaptiveFit& fit) noexcept {
  if (fit.ok()) {
    reset(fit.x0, options_.startup_inflation * fit.covariance, noise_for(window));
  } else {
    reset_to_broad_prior(window);
  }
}

void AdaptiveEkf::predict(double dt) noexcept {
  // A timed step (step(alpha, dt)): the same propagation over the actual step, Q for it, and the walks per
  // sample below scaled to it.
  const bool timed = dt != first_guess_.dt;
  const double ratio = dt / first_guess_.dt;
  adaptive::Covariance q_timed;
  if (timed) {
    OscillatorParameters actual = first_guess_;
    actual.dt = dt;
    q_timed = process_noise_of(actual, options_, radians_per_signal_unit_);
    // Sub-steps no longer than the nominal ones (the RK4 accuracy the nominal grid was sized for).
    // At most kMaxBridgedSubsteps (step(alpha, dt) restarts beyond max_bridged_step()).
    const double factor = std::clamp(std::ceil(ratio), 1.0, static_cast<double>(kMaxBridgedSubsteps));
    const int substeps = propagator_.substeps() * static_cast<int>(factor);
    x_predicted_ =
        adaptive::OscillatorPropagator(first_guess_.equilibrium, dt, substeps).propagate(x_, transition_);
  } else {
    // x- = f(x)
    x_predicted_ = propagator_.propagate(x_, transition_);
  }
  const adaptive::Covariance& q = timed ? q_timed : q_;
  // P- = F P F^T + Q
  adaptive::predict_covariance(transition_, p_, q, p_predicted_);
  if (!options_.memory_whole) {
    // Model error near w0 (a harmonic, forcing, friction the model lacks) shows as innovations above their
    // variance: the walk of the oscillation's phase plane grows with the excess of the running mean NIS over
    // 1 and vanishes on data the model explains (adaptive_ekf.hpp, "Finite memory").
    const double walk = ratio * model_walk_unit_ * memory_.excess();
    const double w0 = x_predicted_(kOmega0);
    // The memory's covariance keeps only the model's own process noise and the detector's inflation.
    const double offset_walk = memory_.predict(transition_, q, ratio, r_);
    p_predicted_(kAngle, kAngle) += walk;
    p_predicted_(kRate, kRate) += w0 * w0 * walk;
    p_predicted_(kOffset, kOffset) += offset_walk;
    // Dry friction: the damping walks while the model misses (the same excess as above), so an equivalent
    // damping that grows as the amplitude falls is followed instead of being forced into w0 or alpha_P.
    p_predicted_(kXi, kXi) += ratio * damping_walk_unit_ * memory_.excess();
  }
  if (hold_.held()) {
    // Held parameters (parameter_hold.hpp): d is a Gauss-Markov process, d <- e^{-dt / tau} d, applied after
    // the propagation (the transition becomes D F with D = diag(1, .., e^{-dt / tau}), F of the smoother too).
    const double decay = std::exp(-dt * hold_decay_rate_);
    x_predicted_(kDrift) *= decay;
    transition_.row(kDrift) *= decay;
    p_predicted_.row(kDrift) *= decay;
    p_predicted_.col(kDrift) *= decay;
    memory_.decay_drift(decay);
  }
  if (tracks_change_runs()) {
    absorbed_up_ = transition_ * absorbed_up_;
    absorbed_down_ = transition_ * absorbed_down_;
  }
  x_ = x_predicted_;
  p_ = p_predicted_;
}

Status AdaptiveEkf::update(double z) noexcept {
  last_innovation_ = kNaN;
  if (!std::isfinite(z)) {
    nis_ = kNaN;
    return Status::kGap;
  }
  // y = z - H x-, with H = [1 0 1 0 0]: P- H^T is the sum of the a and R columns.
  const double innovation = z - (x_(kAngle) + x_(kOffset));
  last_innovation_ = innovation;
  adaptive::State p_ht = p_.col(kAngle) + p_.col(kOffset);
  double s = p_ht(kAngle) + p_ht(kOffset) + r_;
  if (!(std::isfinite(s) && s > 0.0) || !std::isfinite(innovation)) return Status::kNumericalFailure;
  nis_ = innovation * innovation / s;
  last_innovation_variance_ = s;
  if (!options_.memory_whole) {
    if (std::isfinite(options_.change_threshold)) detect_change(innovation, s);
    const double gate = std::isfinite(options_.outlier_gate) ? options_.outlier_gate : 10.0;
    memory_.observe(nis_, gate);
    // The same mean for the model-error condition of kOk (gated()), without a detected change's run.
    model_evidence_ += (std::min(nis_, gate * gate) - model_evidence_) / memory_.memory_samples();
    model_evidence_ = std::max(model_evidence_, 1.0);
  }
  if (nis_ > options_.outlier_gate * options_.outlier_gate) {
    if (consecutive_outliers_ < options_.max_consecutive_outliers) {
      ++consecutive_outliers_;
      return Status::kOutlier;
    }
    // A run of rejections means the model, not the data, is off: the oscillation has been lost (phase or
    // amplitude; a level shift of R shows up the same way and is sorted out by the next half period).
    // Re-acquire it: covariance matching on this innovation, E[y^2] = S + delta, adds delta = y^2 - S to the
    // variance of a (and w0^2 delta to that of a', the same amplitude), the states the measurement sees.
    // The parameters are left alone: inflating them too (a fading factor on all of P) lets one burst of
    // model error throw w0 and xi anywhere.
    const double excess = innovation * innovation - s;
    p_(kAngle, kAngle) += excess;
    p_(kRate, kRate) += x_(kOmega0) * x_(kOmega0) * excess;
    if (!options_.memory_whole) memory_.add_phase_plane(excess, x_(kOmega0));
    p_ht = p_.col(kAngle) + p_.col(kOffset);
    s = p_ht(kAngle) + p_ht(kOffset) + r_;
  }
  consecutive_outliers_ = 0;
  const adaptive::State x_before = x_;
  const adaptive::Covariance p_before = p_;
  // K = P- H^T / S,  x = x- + K y
  adaptive::State gain = p_ht / s;
  // Parameter hold: a swing below the noise carries no information about w0, xi, d; their gain rows are 0
  // (a consider filter; the Joseph form below keeps P the error covariance for this gain).
  const double w0 = x_(kOmega0);
  const double amplitude = std::hypot(x_(kAngle), w0 > 0.0 ? x_(kRate) / w0 : 0.0);
  if (hold_.update(amplitude, std::sqrt(r_))) gain(kOmega0) = gain(kXi) = gain(kDrift) = 0.0;
  x_ += gain * innovation;
  if (tracks_change_runs()) {
    absorbed_up_ += gain * innovation;
    absorbed_down_ += gain * innovation;
  }
  // P = (I - K H) P- (I - K H)^T + K sigma^2 K^T (Joseph form)
  adaptive::joseph_update(gain, r_, p_);
  // The same gain applied to the error covariance without the memory's walk (finite_memory.hpp).
  const adaptive::Covariance p_memory_before = memory_.covariance();
  if (!options_.memory_whole) memory_.update(gain, r_, innovation);
  const auto valid = [](const adaptive::Covariance& p) {
    return p.allFinite() && !(p.diagonal().array() < 0.0).any();
  };
  if (!valid(p_) || !x_.allFinite() || (!options_.memory_whole && !valid(memory_.covariance()))) {
    x_ = x_before;
    p_ = p_before;
    memory_.restore(p_memory_before);
    return Status::kNumericalFailure;
  }
  return Status::kOk;
}

Status AdaptiveEkf::filter(double alpha) noexcept { return filter(alpha, first_guess_.dt); }

Status AdaptiveEkf::filter(double alpha, double dt) noexcept {
  assert(started_ &&
         "AdaptiveEkf::filter before the start-up (call step, reset(x0, P0, sigma) or initialise_from)");
  if (at_sample_time_) {
    at_sample_time_ = false;
    x_predicted_ = x_;
    p_predicted_ = p_;
    transition_.setIdentity();
  } else {
    predict(dt);
  }
  return update(alpha * radians_per_signal_unit_);
}

Estimate AdaptiveEkf::estimate(Status status) const noexcept {
  if (!started_) {
    Estimate warmup;
    warmup.status = Status::kWarmup;
    return warmup;
  }
  Estimate e = adaptive::to_estimate(x_, memory_covariance(), first_guess_.equilibrium,
                                     radians_per_signal_unit_, status);
  e.nis = nis_;
  return e;
}

Estimate AdaptiveEkf::step(double alpha, double dt) noexcept {
  if (!(dt > 0.0 && std::isfinite(dt))) [[unlikely]] {
    // A time stamp that does not follow the previous one: the sample cannot be placed; it is not used and
    // nothing is predicted (header, "Timed steps").
    step_work_ = 0;
    return started() ? estimate(Status::kGap) : warmup();
  }
  if (std::abs(dt - first_guess_.dt) <= 1e-9 * first_guess_.dt) return step(alpha);
  if (started() && dt > max_bridged_step()) [[unlikely]] {
    // A gap too long to bridge at a bounded cost: the start-up begins again at this sample.
    started_ = false;
    startup_.restart();
    monitor_.reset();
    ++long_gaps_;
    return step(alpha);
  }
  if (!started() && dt > max_bridged_step()) [[unlikely]] {
    // The same before the start: while the window is collected (a start-up window is one stretch of the
    // grid) and while the start-up's work is deferred (its later samples are re-read on their own steps).
    startup_.restart();
    ++long_gaps_;
    replaying_ = false;
    started_ = false;
    return step(alpha);
  }
  // A sample of the window joins it on the nominal grid; later ones keep their dt for the re-reading.
  return step_over(alpha, dt);
}

Estimate AdaptiveEkf::step(double alpha) noexcept { return step_over(alpha, first_guess_.dt); }

Estimate AdaptiveEkf::step_over(double alpha, double dt) noexcept {
  using Outcome = adaptive::StartupController::Outcome;
  using Phase = adaptive::StartupController::Phase;
  ++samples_seen_;
  startup_.push(alpha, dt);
  long budget = step_budget_;
  if (started()) {
    const Status status = filter(alpha, dt);
    Estimate e = checked(estimate(status));
    startup_.observe(e.status, last_innovation_);
    const bool restart = startup_.phase() == Phase::kRefit && startup_.advance(budget) == Outcome::kRestart;
    note_work(kFilterWork + (step_budget_ - budget));
    if (!restart) return gated(e);
    // The start-up runs again on the samples since the mismatch began; warmup rows until it has started.
    monitor_.reset();
    started_ = false;
    return warmup();
  }
  if (!replaying_ && startup_.advance(budget) == Outcome::kStart) {
    start_from_fit(startup_.window(), startup_.fit());
    replaying_ = true;
    replayed_ = 0;
  }
  Status last = Status::kWarmup;
  if (replaying_) {
    // The filter re-reads the window and the samples that arrived while the start-up's work was deferred,
    // budget permitting; its rows stay warmup until it has caught up with this sample.
    const std::span<const double> samples = startup_.samples();
    const std::span<const double> steps = startup_.sample_steps();
    const std::size_t window = startup_.window_samples();
    while (replayed_ < samples.size() && budget >= kFilterWork) {
      // A sample after the window on its own time step (NaN: the window's nominal grid), at the cost of
      // its sub-steps.
      const double step_dt = std::isnan(steps[replayed_]) ? first_guess_.dt : steps[replayed_];
      const std::size_t r = replayed_++;
      last = filter(samples[r], step_dt);
      budget -= kFilterWork * static_cast<long>(std::max(1.0, std::ceil(step_dt / first_guess_.dt)));
      if (replayed_ == samples.size()) break;
      // The rows from the window's last on were the filter's own rows (warmup rows only because the work was
      // deferred): the consistency test and the mismatch run see them, as they would have at once.
      if (r + 1 >= window) {
        const Estimate row = checked(estimate(last));
        if (r >= window) startup_.observe(row.status, last_innovation_);
      }
    }
    if (replayed_ == samples.size()) {
      start_sample_ = samples_seen_ - samples.size();
      startup_.started();
      replaying_ = false;
      const bool own_row = samples.size() > window;  // a row after the window: also the mismatch run's
      const Estimate e = checked(estimate(last));
      if (own_row) startup_.observe(e.status, last_innovation_);
      note_work(step_budget_ - budget);
      return gated(e);
    }
  }
  note_work(step_budget_ - budget);
  return warmup();
}

long AdaptiveEkf::step_work_bound() const noexcept {
  if (step_budget_ == kUnlimitedBudget) return kUnlimitedBudget;
  return kFilterWork + step_budget_ + AdaptiveFitter::max_chunk(startup_.window_samples()) - 1;
}

}  // namespace accelid
