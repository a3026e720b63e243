#include "accelid/evaluate/methods.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/evaluate/method_options_table.hpp"
#include "accelid/evaluate/simulated_training.hpp"

namespace accelid {
namespace {}  // namespace

void MethodOptions::validate() const {
  validate_rows<MethodOptions>(*this, kMethodOptionRows);
  kalman.validate();
  lsq.validate();
  adaline.validate();
  adaptive.validate();
  window_fit.validate();
}

MethodFactory::MethodFactory(const Scenario& scenario, std::vector<Method> methods,
                             const MethodOptions& options)
    : scenario_(scenario), methods_(std::move(methods)), options_(options) {
  scenario_.validate();
  options_.validate();
  if (methods_.empty()) throw std::invalid_argument("methods: the list is empty; give at least one method");
  const double sigma_arcsec = scenario_.sigma > 0.0 ? scenario_.sigma : kNoiseFreeSigmaArcsec;
  sigma_ = arcsec_to_units(sigma_arcsec, scenario_.units);
  window_ = window_from_periods(scenario_.assumed_parameters(), options_.window_periods);
  if (std::find(methods_.begin(), methods_.end(), Method::kAdaline) != methods_.end()) train_adaline();
}

void MethodFactory::train_adaline() {
  const OscillatorParameters assumed = scenario_.assumed_parameters();
  AdalineWeights weights = initial_weights(assumed, window_, WeightInit::kLeastSquares);
  SimulatedTrainingOptions simulated;
  simulated.records = options_.adaline_records;
  simulated.stride = options_.adaline_stride;
  const TrainingSet all = simulated_training_set(scenario_, window_, options_.adaline_seed, simulated);
  if (all.size() < 2) {
    throw std::invalid_argument("adaline: the training records hold " + std::to_string(all.size()) +
                                " complete window(s) of " + std::to_string(window_) +
                                " samples; make the scenario duration longer than the window");
  }
  auto [training, validation] = all.split_tail(options_.adaline_validation);
  TrainingOptions train;
  train.gamma = options_.adaline_gamma;
  train.max_epochs = options_.adaline_epochs;
  train.sigma_dk = sigma_;
  train.neurons = all.neurons();
  train.seed = options_.adaline_seed;
  AdalineTrainingSummary summary;
  summary.training_windows = training.size();
  summary.validation_windows = validation.size();
  summary.first_seed = options_.adaline_seed;
  summary.records = options_.adaline_records;
  summary.result = AdalineTrainer(train).train(weights, training, validation);
  adaline_weights_ = std::move(weights);
  training_ = summary;
}

std::unique_ptr<Estimator> MethodFactory::make(Method method) const {
  if (std::find(methods_.begin(), methods_.end(), method) == methods_.end()) {
    throw std::invalid_argument("method '" + std::string(to_string(method)) +
                                "' is not in this factory's list");
  }
  EstimatorSettings settings;
  settings.kalman = options_.kalman;
  settings.lsq = options_.lsq;
  settings.adaline = options_.adaline;
  settings.adaptive = options_.adaptive;
  settings.window_fit = options_.window_fit;
  settings.kalman.sigma = sigma_;
  settings.kalman.q_r = options_.kalman_q_r;
  const double amplitude = arcsec_to_units(std::abs(scenario_.amplitude_deg) * 3600.0, scenario_.units);
  if (amplitude > 0.0) settings.kalman.a_max = amplitude;  // else the (17) default, 0.5 deg
  settings.lsq.window = window_;
  settings.lsq.sigma = sigma_;
  settings.adaline.window = window_;
  settings.adaline.sigma = sigma_;
  if (method == Method::kAdaline) settings.adaline_weights = adaline_weights_;
  // The assumed w0 and xi are only its first guesses; everything else is the estimator's own default.
  settings.adaptive.noise_std = sigma_;
  settings.adaptive.alpha_p_walk = options_.adaptive_alpha_p_walk;
  // The window fit: the LSQ window (window_periods of the assumed parameters), the assumed w0, xi as its first
  // guesses, its own robust noise scale.
  settings.window_fit.window = window_;
  return make_estimator(method, scenario_.assumed_parameters(), settings);
}

}  // namespace accelid
