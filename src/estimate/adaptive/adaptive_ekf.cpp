#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/adaptive/adaptive_options_table.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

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

constexpr int kN = adaptive::kStateSize;

// Column-major element (i, j) of a kN x kN matrix's storage. The two covariance kernels below work on the
// raw storage: they are most of the filter's per-sample work, and Eigen's element access is a chain of
// function calls in unoptimised (Debug, sanitizer) builds, where the tests run.
constexpr int at(int i, int j) { return i + kN * j; }

// P- = F P F^T + Q (symmetrised) through the structure of F (adaptive_model.hpp): only the rows of a and a'
// (the RK4 sensitivities) and of w0 (w0 + d dt) differ from the identity's. M = F P, then M F^T: 150
// instead of 432 multiplications.
void predict_covariance(const adaptive::Jacobian& transition, const adaptive::Covariance& covariance,
                        const adaptive::Covariance& process_noise, adaptive::Covariance& predicted) noexcept {
  const double* f = transition.data();
  const double* p = covariance.data();
  const double f_drift = f[at(kOmega0, kDrift)];
  double m[kN * kN];
  for (int j = 0; j < kN; ++j) {
    for (int i = 0; i < kN; ++i) m[at(i, j)] = p[at(i, j)];
    for (int i = 0; i < 2; ++i) {
      double sum = 0.0;
      for (int k = 0; k < kN; ++k) sum += f[at(i, k)] * p[at(k, j)];
      m[at(i, j)] = sum;
    }
    m[at(kOmega0, j)] += f_drift * p[at(kDrift, j)];
  }
  double* out = predicted.data();
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) out[at(i, j)] = m[at(i, j)];
    for (int j = 0; j < 2; ++j) {
      double sum = 0.0;
      for (int k = 0; k < kN; ++k) sum += m[at(i, k)] * f[at(j, k)];
      out[at(i, j)] = sum;
    }
    out[at(i, kOmega0)] += f_drift * m[at(i, kDrift)];
  }
  const double* q = process_noise.data();
  for (int j = 0; j < kN; ++j) {
    for (int i = 0; i <= j; ++i) {
      const double value = 0.5 * (out[at(i, j)] + out[at(j, i)]) + q[at(i, j)];
      out[at(i, j)] = value;
      out[at(j, i)] = value;
    }
  }
}

// P <- (I - K H) P (I - K H)^T + K r K^T (symmetrised) for H = e_a^T + e_R^T (z = a + R), the two products
// evaluated through the structure of H: A = (I - K H) P = P - K (H P), then A (I - K H)^T = A - (A H^T) K^T.
// This is the Joseph form itself (not its algebraic shortcut P - K S K^T): insensitive to first order to
// errors in K, positive semi-definite in exact arithmetic and exactly symmetric as computed (mirrored); the
// rounding may still leave a smallest eigenvalue a few ulps below 0 once P is nearly singular (harmless:
// S >= sigma^2; a negative diagonal is reported by update()).
void joseph_update(const adaptive::State& gain, double r, adaptive::Covariance& covariance) noexcept {
  double* p = covariance.data();
  const double* k = gain.data();
  double left[kN * kN];
  for (int j = 0; j < kN; ++j) {
    const double hp = p[at(kAngle, j)] + p[at(kOffset, j)];  // (H P)_j
    for (int i = 0; i < kN; ++i) left[at(i, j)] = p[at(i, j)] - k[i] * hp;
  }
  for (int i = 0; i < kN; ++i) {
    const double left_ht = left[at(i, kAngle)] + left[at(i, kOffset)];  // (A H^T)_i
    for (int j = 0; j < kN; ++j) p[at(i, j)] = left[at(i, j)] - left_ht * k[j] + r * k[i] * k[j];
  }
  for (int j = 0; j < kN; ++j) {
    for (int i = 0; i < j; ++i) {
      const double value = 0.5 * (p[at(i, j)] + p[at(j, i)]);
      p[at(i, j)] = value;
      p[at(j, i)] = value;
    }
  }
}

}  // namespace

void AdaptiveEkf::Options::validate() const {
  validate_rows<AdaptiveEkfOptions>(*this, kAdaptiveOptionRows);
  fit.validate();
}

AdaptiveEkf::AdaptiveEkf(const OscillatorParameters& first_guess) : AdaptiveEkf(first_guess, Options{}) {}

AdaptiveEkf::AdaptiveEkf(const OscillatorParameters& first_guess, const Options& options)
    : first_guess_(validated(first_guess)),
      options_(validated(options)),
      radians_per_signal_unit_(radians_per_unit(first_guess.units)),
      // Sub-steps sized for the fastest w0 the start-up search may find.
      propagator_(first_guess.equilibrium, first_guess.dt,
                  adaptive::substeps_for(first_guess.omega0 * std::max(1.0, options.fit.search_max_ratio),
                                         first_guess.dt, options.max_substep_phase)),
      fitter_(first_guess, fit_options_of(options), startup_length(first_guess, options.startup_periods)),
      q_(process_noise_of(first_guess, options, radians_per_signal_unit_)),
      step_dt_(first_guess.dt),
      startup_buffer_(startup_length(first_guess, options.startup_periods), kNaN),
      scratch_(startup_buffer_.size(), 0.0),
      monitor_({.alarm_rate = options.alarm_rate, .window = options.consistency_window},
               options.consistency_window > 0 ? options.consistency_window
                                              : default_consistency_window(first_guess),
               whiteness_period(first_guess)),
      memory_samples_(memory_length(first_guess, options)),
      // xi's variance per sample for damping_walk_sigma w0 per period of the first guess.
      damping_walk_unit_(std::pow(options.damping_walk_sigma * first_guess.omega0, 2) * first_guess.dt *
                         first_guess.omega0 / (2.0 * std::numbers::pi)),
      recent_(startup_buffer_.size(), kNaN),
      reacquire_samples_(
          options.reacquire_periods > 0.0
              ? std::max<std::size_t>(1, startup_length(first_guess, options.reacquire_periods))
              : 0),
      hold_(options.hold_amplitude),
      hold_decay_rate_(first_guess.omega0 / (2.0 * std::numbers::pi * options.hold_drift_periods)) {
  reset();
}

void AdaptiveEkf::reset() noexcept {
  buffered_ = 0;
  started_ = false;
  at_sample_time_ = false;
  consecutive_outliers_ = 0;
  r_ = kNaN;
  nis_ = kNaN;
  startup_fit_ = AdaptiveFit{};
  startup_fit_.status = Status::kWarmup;
  x_.setConstant(kNaN);
  p_.setConstant(kNaN);
  x_predicted_.setConstant(kNaN);
  p_predicted_.setConstant(kNaN);
  transition_.setIdentity();
  monitor_.reset();
  p_memory_.setConstant(kNaN);
  change_detector_.reset();
  innovation_scale_ = 1.0;
  since_change_ = std::numeric_limits<double>::infinity();
  pending_inflation_ = 0.0;
  changes_detected_ = 0;
  recent_next_ = recent_count_ = 0;
  mismatch_run_ = 0;
  mismatch_energy_ = 0.0;
  last_innovation_ = kNaN;
  startup_skipped_ = 0;
  reacquisitions_ = 0;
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
  p_memory_ = p_;
  change_detector_.reset();
  innovation_scale_ = 1.0;
  // The start (a fit of the start-up window, or a prior) is a level over the whole memory.
  since_change_ = std::numeric_limits<double>::infinity();
  pending_inflation_ = 0.0;
}

double AdaptiveEkf::max_bridged_step() const noexcept {
  return first_guess_.dt * static_cast<double>(std::max(1, kMaxBridgedSubsteps / propagator_.substeps()));
}

double AdaptiveEkf::effective_memory_samples() const noexcept {
  if (options_.memory_whole) return memory_samples_;
  return std::min(memory_samples_, options_.change_memory * memory_samples_ + since_change_);
}

double AdaptiveEkf::offset_variance() const noexcept {
  if (options_.memory_whole) return 0.0;
  // A level seen in white noise of variance r with the random walk q per sample is followed by a steady
  // gain K ~ sqrt(q / r), an exponential memory whose error variance K r / (2 - K) and mean delay (1 - K) / K
  // equal those of an N-sample box window for K = 2 / N: q = 4 r / N^2.
  const double n = effective_memory_samples();
  return 4.0 * r_ / (n * n);
}

void AdaptiveEkf::detect_change(double innovation, double s) noexcept {
  // The CUSUM (change_detector.hpp) on the innovation normalised by sqrt(S) and by its own running mean square,
  // so that model error the filter absorbs (NIS above 1) does not raise alarms. White noise model (f = 1): the
  // whiteness test's window estimate of f also rises with the burst of a real change's own innovations, which
  // would hide the change (docs/consistency.md).
  const double scale = std::sqrt(s * innovation_scale_);
  if (change_detector_.push(innovation / scale, 1.0)) {
    // The change's size: the mean innovation since the CUSUM left 0, the level the filter has missed. Its
    // square is added to the variance of alpha_P at the next prediction, so the filter moves to the new level
    // at once, and the memory restarts short (offset_variance()).
    const double shift = change_detector_.shift() * scale;
    pending_inflation_ = shift * shift;
    ++changes_detected_;
    since_change_ = 0.0;
  }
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
  const double sigma = startup_fit_.ok() && startup_fit_.robust_std > 0.0
      ? startup_fit_.robust_std / radians_per_signal_unit_
      : difference_noise(window);
  // The consistency test must allow for this estimate's own scatter (consistency_monitor.hpp, "Estimated
  // noise scale"): a median-based scale of n residuals of a fit of kStateSize parameters has the variance of
  // a chi-square estimate with kMadEfficiency (n - kStateSize) degrees of freedom.
  const auto finite = std::count_if(window.begin(), window.end(), [](double v) { return std::isfinite(v); });
  monitor_.set_scale_dof(kMadEfficiency *
                         std::max<double>(static_cast<double>(finite) - adaptive::kStateSize, 1.0));
  const double floor = kMinimumNoise / radians_per_signal_unit_;
  return std::isfinite(sigma) ? std::max(sigma, floor) : floor;
}

Status AdaptiveEkf::initialise_from(std::span<const double> whole) noexcept {
  // The fitter's workspace holds startup_samples(): a longer window would allocate.
  const std::span<const double> window = whole.first(std::min(whole.size(), startup_buffer_.size()));
  startup_fit_ = fitter_.fit(window);
  if (startup_fit_.ok()) {
    reset(startup_fit_.x0, options_.startup_inflation * startup_fit_.covariance, noise_for(window));
  } else {
    reset_to_broad_prior(window);
  }
  return startup_fit_.status;
}

void AdaptiveEkf::predict() noexcept {
  // A timed step (step(alpha, dt)): the same propagation over the actual step, Q for it, and the walks per
  // sample below scaled to it.
  const bool timed = step_dt_ != first_guess_.dt;
  const double ratio = step_dt_ / first_guess_.dt;
  const double step_dt = step_dt_;
  step_dt_ = first_guess_.dt;  // one prediction only: a re-acquisition's replay of the buffer is nominal
  adaptive::Covariance q_timed;
  if (timed) {
    OscillatorParameters actual = first_guess_;
    actual.dt = step_dt;
    q_timed = process_noise_of(actual, options_, radians_per_signal_unit_);
    // Sub-steps no longer than the nominal ones (the RK4 accuracy the nominal grid was sized for).
    // At most kMaxBridgedSubsteps (step(alpha, dt) restarts beyond max_bridged_step()).
    const int substeps = propagator_.substeps() * static_cast<int>(std::max(1.0, std::ceil(ratio)));
    x_predicted_ = adaptive::OscillatorPropagator(first_guess_.equilibrium, step_dt, substeps)
                       .propagate(x_, transition_);
  } else {
    // x- = f(x)
    x_predicted_ = propagator_.propagate(x_, transition_);
  }
  const adaptive::Covariance& q = timed ? q_timed : q_;
  // P- = F P F^T + Q
  predict_covariance(transition_, p_, q, p_predicted_);
  if (!options_.memory_whole) {
    // Model error near w0 (a harmonic, forcing, friction the model lacks) shows as innovations above their
    // variance: the walk of the oscillation's phase plane grows with the excess of the running mean NIS over
    // 1 and vanishes on data the model explains (adaptive_ekf.hpp, "Finite memory").
    const double walk = ratio * model_walk_unit_ * std::max(0.0, innovation_scale_ - 1.0);
    const double w0 = x_predicted_(kOmega0);
    adaptive::Covariance predicted_memory;
    predict_covariance(transition_, p_memory_, q, predicted_memory);
    p_memory_ = predicted_memory;
    // The finite-memory covariance keeps only the model's own process noise (and the detector's inflation,
    // a real uncertainty about the new level): it is the error covariance when alpha_P is constant and the
    // model explains the data.
    p_predicted_(kAngle, kAngle) += walk;
    p_predicted_(kRate, kRate) += w0 * w0 * walk;
    p_predicted_(kOffset, kOffset) += ratio * offset_variance() + pending_inflation_;
    // Dry friction: the damping walks while the model misses (the same excess as above), so an equivalent
    // damping that grows as the amplitude falls is followed instead of being forced into w0 or alpha_P.
    p_predicted_(kXi, kXi) += ratio * damping_walk_unit_ * std::max(0.0, innovation_scale_ - 1.0);
    p_memory_(kOffset, kOffset) += pending_inflation_;
    pending_inflation_ = 0.0;
    since_change_ += 1.0;
  }
  if (hold_.held()) {
    // Held parameters (parameter_hold.hpp): d is a Gauss-Markov process, d <- e^{-dt / tau} d, applied after
    // the propagation (the transition becomes D F with D = diag(1, .., e^{-dt / tau}), F of the smoother too).
    const double decay = std::exp(-step_dt * hold_decay_rate_);
    x_predicted_(kDrift) *= decay;
    transition_.row(kDrift) *= decay;
    for (adaptive::Covariance* p : {&p_predicted_, &p_memory_}) {
      p->row(kDrift) *= decay;
      p->col(kDrift) *= decay;
    }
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
  if (!options_.memory_whole) {
    if (std::isfinite(options_.change_threshold)) detect_change(innovation, s);
    const double gate = std::isfinite(options_.outlier_gate) ? options_.outlier_gate : 10.0;
    innovation_scale_ += (std::min(nis_, gate * gate) - innovation_scale_) / memory_samples_;
    innovation_scale_ = std::max(innovation_scale_, 1.0);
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
    if (!options_.memory_whole) {
      p_memory_(kAngle, kAngle) += excess;
      p_memory_(kRate, kRate) += x_(kOmega0) * x_(kOmega0) * excess;
    }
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
  // P = (I - K H) P- (I - K H)^T + K sigma^2 K^T (Joseph form)
  joseph_update(gain, r_, p_);
  // The same gain applied to the error covariance without the memory's walk: the Joseph form holds for any
  // gain, so this is the covariance of this estimator's error when alpha_P is constant.
  const adaptive::Covariance p_memory_before = p_memory_;
  if (!options_.memory_whole) joseph_update(gain, r_, p_memory_);
  const auto valid = [](const adaptive::Covariance& p) {
    return p.allFinite() && !(p.diagonal().array() < 0.0).any();
  };
  if (!valid(p_) || !x_.allFinite() || (!options_.memory_whole && !valid(p_memory_))) {
    x_ = x_before;
    p_ = p_before;
    p_memory_ = p_memory_before;
    return Status::kNumericalFailure;
  }
  return Status::kOk;
}

Status AdaptiveEkf::filter(double alpha) noexcept {
  assert(started_ &&
         "AdaptiveEkf::filter before the start-up (call step, reset(x0, P0, sigma) or initialise_from)");
  if (at_sample_time_) {
    at_sample_time_ = false;
    x_predicted_ = x_;
    p_predicted_ = p_;
    transition_.setIdentity();
  } else {
    predict();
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

std::size_t AdaptiveEkf::unexplained_lead(std::span<const double> window, const AdaptiveFit& fit) noexcept {
  // The fit's residual, segment by segment: where the model explains the data its rms is about the same in
  // every segment (noise, and model error that is spread over the swing); a hand that still holds or lifts
  // the element, a clamp, a settling transient or a sensor that starts before the swing leave a leading
  // stretch that the fit of the whole window cannot follow. The median segment is the reference, so the
  // test needs no noise level.
  constexpr std::size_t kSegments = 8;
  if (!std::isfinite(options_.startup_check) || !fit.ok()) return 0;
  const std::size_t length = window.size() / kSegments;
  if (length < 2) return 0;
  std::array<double, kSegments> rms{};
  adaptive::State x = fit.x0;
  for (std::size_t j = 0; j < kSegments; ++j) {
    double sum = 0.0;
    long count = 0;
    for (std::size_t k = j * length; k < (j + 1) * length; ++k) {
      const double z = window[k] * radians_per_signal_unit_;
      if (std::isfinite(z)) {
        const double r = z - (x(kAngle) + x(kOffset));
        sum += r * r;
        ++count;
      }
      x = propagator_.propagate(x);
    }
    rms[j] = count > 0 && std::isfinite(sum) ? std::sqrt(sum / static_cast<double>(count))
                                             : std::numeric_limits<double>::infinity();
  }
  std::array<double, kSegments> sorted = rms;
  std::nth_element(sorted.begin(), sorted.begin() + kSegments / 2, sorted.end());
  const double median = sorted[kSegments / 2];
  // Only the front half: a bad stretch later in the window is a later start-up's (or the filter's) business.
  std::size_t lead = 0;
  for (std::size_t j = 0; j < kSegments / 2; ++j) {
    if (rms[j] > options_.startup_check * median) lead = (j + 1) * length;
  }
  if (lead > 0) return lead;
  // A front so far from the model that it pulls the whole fit off (every segment is then bad alike) shows
  // in a fit without it: the last three quarters alone fitted much better than the whole window.
  const std::size_t quarter = 2 * length;
  const AdaptiveFit tail = fitter_.fit(window.subspan(quarter));
  if (tail.ok() && options_.startup_check * tail.robust_std < fit.robust_std) return quarter;
  return 0;
}

bool AdaptiveEkf::start_from_buffer(Status& last) noexcept {
  const std::span<const double> window(startup_buffer_);
  if (initialise_from(window) == Status::kWarmup) {
    // Too few finite samples to fit anything: start the window again.
    started_ = false;
    buffered_ = 0;
    return false;
  }
  std::size_t lead = unexplained_lead(window, startup_fit_);
  if (startup_fit_.status == Status::kRankDeficient && std::isfinite(options_.startup_check)) {
    // No oscillation to identify w0 and xi from (a sensor that runs before the element swings, an element
    // at rest): not a start; the older half of the window is dropped and the start-up waits for a swing.
    lead = startup_buffer_.size() / 2;
  }
  if (lead > 0) {
    // Keep what follows the unexplained lead and wait for the rest of a window.
    started_ = false;
    std::copy(startup_buffer_.begin() + static_cast<std::ptrdiff_t>(lead), startup_buffer_.end(),
              startup_buffer_.begin());
    buffered_ = startup_buffer_.size() - lead;
    startup_skipped_ += static_cast<long>(lead);
    return false;
  }
  for (const double value : window) last = filter(value);
  buffered_ = 0;
  return true;
}

bool AdaptiveEkf::try_reacquire(Status& last) noexcept {
  // The recent window, oldest first, in the start-up buffer (free while the filter runs).
  const std::size_t n = recent_.size();
  for (std::size_t i = 0; i < n; ++i) startup_buffer_[i] = recent_[(recent_next_ + i) % n];
  const std::span<const double> window(startup_buffer_);
  const AdaptiveFit fit = fitter_.fit(window);
  if (!fit.ok() || mismatch_run_ == 0) return false;
  // Only a fit that explains the recent data clearly better than the filter did (half the rms) is a new
  // start: a mismatch the fit shares (model error of the element itself) is not cured by starting again,
  // and the rows keep saying model_mismatch.
  const double filter_mean_square = mismatch_energy_ / static_cast<double>(mismatch_run_);
  if (!(4.0 * fit.robust_std * fit.robust_std < filter_mean_square)) return false;
  // The start-up runs again on the data since the mismatch began (what came before it is the old model's),
  // buffering the rest of its window as warmup rows; its own check then drops any unexplained lead.
  ++reacquisitions_;
  monitor_.reset();
  started_ = false;
  const std::size_t keep = std::min(mismatch_run_, n);
  std::copy(startup_buffer_.end() - static_cast<std::ptrdiff_t>(keep), startup_buffer_.end(),
            startup_buffer_.begin());
  buffered_ = keep;
  last = Status::kWarmup;
  return true;
}

Estimate AdaptiveEkf::step(double alpha, double dt) noexcept {
  if (!(dt > 0.0 && std::isfinite(dt))) [[unlikely]] {
    // A time stamp that does not follow the previous one: the sample cannot be placed; it is not used and
    // nothing is predicted (header, "Timed steps").
    return started_ ? estimate(Status::kGap) : estimate(Status::kWarmup);
  }
  if (std::abs(dt - first_guess_.dt) <= 1e-9 * first_guess_.dt) return step(alpha);
  if (started_ && dt > max_bridged_step()) [[unlikely]] {
    // A gap too long to bridge at a bounded cost: the start-up begins again at this sample.
    started_ = false;
    buffered_ = 0;
    mismatch_run_ = 0;
    mismatch_energy_ = 0.0;
    monitor_.reset();
    ++long_gaps_;
    return step(alpha);
  }
  // Before the start the sample only joins the (nominal-grid) start-up buffer.
  step_dt_ = started_ ? dt : first_guess_.dt;
  const Estimate e = step(alpha);
  step_dt_ = first_guess_.dt;
  return e;
}

Estimate AdaptiveEkf::step(double alpha) noexcept {
  recent_[recent_next_] = alpha;
  recent_next_ = (recent_next_ + 1) % recent_.size();
  recent_count_ = std::min(recent_count_ + 1, recent_.size());
  if (started_) {
    const Status status = filter(alpha);
    const double innovation = last_innovation_;
    Estimate e = checked(estimate(status));
    if (reacquire_samples_ == 0) return e;
    if (e.status == Status::kModelMismatch || e.status == Status::kOutlier) {
      ++mismatch_run_;
      if (std::isfinite(innovation)) mismatch_energy_ += innovation * innovation;
    } else if (e.status != Status::kGap) {
      mismatch_run_ = 0;
      mismatch_energy_ = 0.0;
    }
    if (mismatch_run_ < reacquire_samples_ || recent_count_ < recent_.size()) return e;
    Status last = Status::kOk;
    const bool restarted = try_reacquire(last);
    mismatch_run_ = 0;
    mismatch_energy_ = 0.0;
    if (!restarted) return e;
    return started_ ? checked(estimate(last)) : estimate(Status::kWarmup);
  }
  startup_buffer_[buffered_++] = alpha;
  if (buffered_ < startup_buffer_.size()) return estimate(Status::kWarmup);
  Status last = Status::kOk;
  if (!start_from_buffer(last)) return estimate(Status::kWarmup);
  return checked(estimate(last));
}

}  // namespace accelid
