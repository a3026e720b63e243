#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/adaline/adaline_options_table.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>

#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "accelid/estimate/kernels/window_dots.hpp"

namespace accelid {

std::string_view to_string(WeightInit init) noexcept {
  return init == WeightInit::kLeastSquares ? "lsq" : "zero";
}

WeightInit parse_weight_init(std::string_view text, std::string_view what) {
  if (text == "lsq") return WeightInit::kLeastSquares;
  if (text == "zero") return WeightInit::kZero;
  throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                              "' is not a weight initialisation: use lsq or zero");
}

AdalineWeights initial_weights(const OscillatorParameters& nominal, int window, WeightInit init) {
  nominal.validate();
  require_parameter(window >= 3, "window", window, "must be >= 3 samples (three unknowns)");
  if (init == WeightInit::kZero) return AdalineWeights::Zero(3, window);
  const LsqCoefficients lsq = lsq_coefficients(nominal, window);
  require_parameter(lsq.full_rank(), "window", window,
                    "the nominal least-squares problem is rank-deficient (alpha_P not separable)");
  return lsq.rows;
}

void require_widrow_hoff_gain(double gamma, std::string_view name) {
  require_parameter(std::isfinite(gamma) && gamma > 0.0 && gamma < 1.0, name, gamma,
                    "must satisfy 0 < 2 gamma < 2 (normalised LMS stability), i.e. 0 < gamma < 1");
}

unsigned neurons_with_reference(const Vector3& reference) noexcept {
  unsigned neurons = 0u;
  for (int i = 0; i < 3; ++i) {
    if (std::isfinite(reference(i))) neurons |= neuron_bit(i);
  }
  return neurons;
}

void widrow_hoff_update(AdalineWeights& weights, const Eigen::Ref<const Eigen::VectorXd>& x, double x_norm2,
                        const Vector3& error, unsigned neurons, double gamma, double eps) noexcept {
  assert(weights.cols() == x.size());
  // Normalised step of eq. (21): mu / (eps + x^T x) with mu = 2 gamma.
  const double step = 2.0 * gamma / (eps + x_norm2);
  for (int i = 0; i < 3; ++i) {
    if (!has_neuron(neurons, i)) continue;
    // l_i <- l_i + mu e_i x / (eps + x^T x)
    weights.row(i) += (step * error(i)) * x.transpose();
  }
}

void Adaline::Options::validate() const {
  nominal.validate();
  validate_rows<Adaline::Options>(*this, kAdalineOptionRows);
}

Adaline::Adaline(const Options& options)
    : Adaline(options, initial_weights(options.nominal, options.window, options.init)) {}

Adaline::Adaline(const Options& options, const AdalineWeights& weights) : options_(options) {
  options_.validate();
  if (weights.rows() != 3 || weights.cols() != options_.window) {
    throw std::invalid_argument("weights are " + std::to_string(weights.rows()) + " x " +
                                std::to_string(weights.cols()) + ", expected 3 x window = 3 x " +
                                std::to_string(options_.window));
  }
  if (!weights.allFinite()) throw std::invalid_argument("weights must all be finite");
  initial_weights_ = weights;
  weights_ = weights;
  line_ = Eigen::VectorXd::Zero(2 * options_.window);
  moment_ = WindowMoment(options_.window);
  next_basis_ = oscillation_basis(options_.nominal).at(options_.nominal.dt);
  if (!std::isnan(options_.sigma)) {
    const int w = options_.consistency_window > 0 ? options_.consistency_window
                                                  : default_consistency_window(options_.nominal);
    monitor_ = ConsistencyMonitor({.alarm_rate = options_.alarm_rate,
                                   .window = options_.consistency_window,
                                   .noise_model = options_.noise_model},
                                  w, whiteness_period(options_.nominal));
  }
  reset();
  if (monitor_.enabled() && monitor_.noise().kind() != NoiseModelKind::kWhite) {
    // The exact alpha_P variance of the weights at construction (window_noise_variance.hpp).
    const Vector3 h(1.0, next_basis_(0), next_basis_(1));
    window_noise_ = WindowNoiseVariance(
        weights_.row(0).transpose(), prediction_weights(weights_, h, ramp_),
        lsq_design_matrix(oscillation_basis(options_.nominal), options_.nominal.dt, options_.window),
        monitor_.noise().engine().lags());
  }
}

void Adaline::update_prediction_factor() noexcept {
  // 1 + ||L^T h + kappa rho||^2, h = (1, b_C(dt), b_S(dt)), with the ramp term of the current weights
  // (consistency_monitor.hpp, "Ramps"): two passes over the weights' columns.
  const Vector3 h(1.0, next_basis_(0), next_basis_(1));
  ramp_ = ramp_prediction(weights_, h, ramp_projection(weights_));
  prediction_factor_ = ramp_.variance_factor;
}

Estimate Adaline::checked(Estimate out, double alpha, double predicted) noexcept {
  if (out.status != Status::kOk) {
    predicted_next_ = kNaN;
    return out;
  }
  if (!monitor_.enabled()) return out;
  // The first measured window (no prediction yet) seeds the noise model from its residuals
  // (window_noise_variance.hpp, "The first window").
  if (std::isnan(predicted) && measured_run_ >= options_.window && window_noise_.enabled() &&
      !monitor_.noise().active() && window_noise_.seed(delay_line().data(), last_, options_.sigma))
    monitor_.prime_noise(window_noise_.seed_model());
  const double error = alpha - predicted;  // NaN without a prediction: not a test
  out.nis = error * error / (options_.sigma * options_.sigma * prediction_factor_);
  monitor_.push(out.nis, error);
  window_noise_.observe(out.nis, error);
  out.alpha_p_std *= noise_std_factor(out);
  // Only a window of measured samples has the white noise the variance assumes.
  predicted_next_ = measured_run_ >= options_.window
      ? ramp_.predict(Vector3(1.0, next_basis_(0), next_basis_(1)), last_, moment_.moment())
      : kNaN;
  out.status = monitor_.apply(out.status);
  return out;
}

Estimate Adaline::step(double alpha) noexcept {
  const double predicted = predicted_next_;
  return checked(step_unchecked(alpha), alpha, predicted);
}

double Adaline::noise_std_factor(const Estimate& out) noexcept {
  // As SlidingLsq's: the sandwich variance under the identified AR(1) while the noise model is in use.
  static_cast<void>(out);
  return window_noise_.row_factor(monitor_, options_.window);
}

void Adaline::reset() noexcept {
  weights_ = initial_weights_;  // same size: no reallocation
  line_.setZero();
  head_ = 0;
  known_run_ = 0;
  measured_run_ = 0;
  since_recompute_ = 0;
  norm2_ = 0.0;
  noise_gain_ = weights_.row(0).norm();
  last_.setConstant(kNaN);
  have_last_ = false;
  adaptations_ = 0;
  monitor_.reset();
  moment_.reset();
  predicted_next_ = kNaN;
  window_noise_.reset();
  update_prediction_factor();
}

void Adaline::push(double sample) noexcept {
  const int k = options_.window;
  const double oldest = line_(head_);
  line_(head_) = sample;
  line_(head_ + k) = sample;
  head_ = head_ + 1 == k ? 0 : head_ + 1;
  // O(1) update of x^T x; recomputed from the window every K samples so that the rounding error of the
  // running sum cannot accumulate beyond K additions.
  norm2_ += sample * sample - oldest * oldest;
  if (++since_recompute_ >= k) {
    norm2_ = delay_line().squaredNorm();
    since_recompute_ = 0;
  }
  if (monitor_.enabled()) moment_.slide(sample, oldest, line_.data() + head_);
}

double Adaline::predicted_next_sample() const noexcept {
  // alpha(t_n + dt) = alpha_P + alpha_C b_C(dt) + alpha_S b_S(dt): the amplitudes are "at the current time".
  return last_(0) + next_basis_(0) * last_(1) + next_basis_(1) * last_(2);
}

Estimate Adaline::step_unchecked(double alpha) noexcept {
  const int k = options_.window;
  const bool gap = !std::isfinite(alpha);
  if (!gap) {
    push(alpha);
    known_run_ = std::min(known_run_ + 1, k);
    measured_run_ = std::min(measured_run_ + 1, k);
  } else if (have_last_) {
    push(predicted_next_sample());
    known_run_ = std::min(known_run_ + 1, k);
    measured_run_ = 0;
  } else {
    // Nothing to predict with: a placeholder that the window must flush before any output.
    push(0.0);
    known_run_ = 0;
    measured_run_ = 0;
  }

  Estimate out;
  if (known_run_ < k) {
    out.status = gap ? Status::kGap : Status::kWarmup;
    return out;
  }
  const auto x = delay_line();
  // Eqs. (19)-(20): each neuron is one dot product with the delay line (the three in one pass, kernels/window_dots.hpp).
  last_ =
      three_dots(weights_.row(0).data(), weights_.row(1).data(), weights_.row(2).data(), x.data(), x.size());
  have_last_ = true;
  out.alpha_p = last_(0);
  out.alpha_c = last_(1);
  out.alpha_s = last_(2);
  if (!std::isnan(options_.sigma)) out.alpha_p_std = options_.sigma * noise_gain_;
  out.status = gap ? Status::kGap : Status::kOk;
  return out;
}

Estimate Adaline::step(double alpha, const Vector3& reference, unsigned neurons) noexcept {
  assert((neurons & ~kAllNeurons) == 0u);
  const double predicted = predicted_next_;
  const Estimate out = step_unchecked(alpha);
  if (out.status != Status::kOk || measured_run_ < options_.window) return checked(out, alpha, predicted);
  unsigned usable = 0u;
  for (int i = 0; i < 3; ++i) {
    if (has_neuron(neurons, i) && std::isfinite(reference(i))) usable |= neuron_bit(i);
  }
  if (usable == 0u) return checked(out, alpha, predicted);
  const Vector3 error = reference - last_;
  widrow_hoff_update(weights_, delay_line(), norm2_, error, usable, options_.gamma, options_.eps);
  if ((usable & kNeuronP) != 0u) noise_gain_ = weights_.row(0).norm();
  ++adaptations_;
  update_prediction_factor();
  // The a-priori output, tested (its prediction of the next sample uses the updated weights' last_ of before).
  return checked(out, alpha, predicted);
}

}  // namespace accelid
