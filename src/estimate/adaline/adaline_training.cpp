#include "accelid/estimate/adaline/adaline_training.hpp"
#include "accelid/estimate/adaline/adaline_options_table.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "accelid/model/parameters.hpp"

namespace accelid {
namespace {

// The validation rule stops when MSE <= bound (1 + kBoundSigmas sqrt(2 / N)). Derivation: for an unbiased
// estimator the N validation errors e_q are (for independent windows) Gaussian with variance v = bound, so
// the sample MSE = (1/N) sum e_q^2 is v chi^2_N / N, with mean v and standard deviation v sqrt(2 / N). An
// unbiased estimator therefore stays above v (1 + 3 sqrt(2/N)) with probability ~0.1 % only, and the
// remaining bias^2 at the stop is at most ~3 sqrt(2/N) v: the resolution the validation set allows. For a
// sum over neurons the standard deviation of the sum is at most the sum of the standard deviations, so
// the same relative margin holds. Overlapping windows are correlated, which widens the spread; then the
// patience rule ends training instead.
constexpr double kBoundSigmas = 3.0;

/// Uniform integer in [0, n), n >= 1, by rejection (no modulo bias; portable, unlike
/// std::uniform_int_distribution whose algorithm is implementation-defined).
std::size_t uniform_below(std::mt19937_64& rng, std::size_t n) {
  const std::uint64_t range = n;
  const std::uint64_t threshold = (0 - range) % range;  // 2^64 mod n
  std::uint64_t r = rng();
  while (r < threshold) r = rng();
  return static_cast<std::size_t>(r % range);
}

void fisher_yates(std::vector<std::size_t>& order, std::mt19937_64& rng) {
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[uniform_below(rng, i)]);
}

bool has(unsigned neurons, int i) noexcept { return (neurons & (1u << i)) != 0u; }

/// The a-priori error e = reference - L x of the trained neurons (entries outside `neurons` are 0).
Vector3 a_priori_error(const AdalineWeights& weights, const Eigen::Ref<const Eigen::VectorXd>& x,
                       const Vector3& reference, unsigned neurons) {
  Vector3 error = Vector3::Zero();
  for (int i = 0; i < 3; ++i) {
    if (has(neurons, i)) error(i) = reference(i) - weights.row(i).dot(x);
  }
  return error;
}

void check_record_column(std::span<const double> column, std::size_t expected, std::string_view name,
                         bool optional) {
  if (optional && column.empty()) return;
  if (column.size() != expected) {
    throw std::invalid_argument("record column " + std::string(name) + " has " +
                                std::to_string(column.size()) + " rows, expected " +
                                std::to_string(expected) + " (the length of alpha)");
  }
}

}  // namespace

// ---- training sets ---------------------------------------------------------------------------------

TrainingSet::TrainingSet(int window) : window_(window) {
  require_parameter(window >= 3, "window", window, "must be >= 3 samples (three unknowns)");
}

bool TrainingSet::add_window(std::span<const double> samples, const Vector3& reference) {
  if (samples.size() != static_cast<std::size_t>(window_)) {
    throw std::invalid_argument("training window has " + std::to_string(samples.size()) +
                                " samples, expected window = " + std::to_string(window_));
  }
  const bool finite = std::all_of(samples.begin(), samples.end(), [](double v) { return std::isfinite(v); });
  if (!finite || !std::isfinite(reference(0))) {
    ++skipped_;
    return false;
  }
  unsigned mask = kNeuronP;
  if (std::isfinite(reference(1))) mask |= kNeuronC;
  if (std::isfinite(reference(2))) mask |= kNeuronS;
  neurons_ &= mask;
  starts_.push_back(samples_.size());
  samples_.insert(samples_.end(), samples.begin(), samples.end());
  references_.push_back(reference);
  return true;
}

std::size_t TrainingSet::add_record(const RecordColumns& record, std::size_t stride) {
  if (stride < 1) throw std::invalid_argument("stride = 0 is out of range: must be >= 1 sample");
  const std::size_t n = record.alpha.size();
  check_record_column(record.alpha_p_true, n, "alpha_p_true", false);
  check_record_column(record.alpha_c_true, n, "alpha_c_true", true);
  check_record_column(record.alpha_s_true, n, "alpha_s_true", true);
  const bool with_c = !record.alpha_c_true.empty();
  const bool with_s = !record.alpha_s_true.empty();
  neurons_ &= kNeuronP | (with_c ? kNeuronC : 0u) | (with_s ? kNeuronS : 0u);

  const std::size_t base = samples_.size();
  samples_.insert(samples_.end(), record.alpha.begin(), record.alpha.end());
  const auto k = static_cast<std::size_t>(window_);
  std::size_t added = 0;
  // Index + 1 of the latest non-finite sample seen (0: none), so a window [e-K+1, e] is clean iff
  // bad_end <= e + 1 - K.
  std::size_t bad_end = 0;
  for (std::size_t e = 0; e < n; ++e) {
    if (!std::isfinite(record.alpha[e])) bad_end = e + 1;
    if (e + 1 < k || (e + 1 - k) % stride != 0) continue;
    const Vector3 reference(record.alpha_p_true[e], with_c ? record.alpha_c_true[e] : kNaN,
                            with_s ? record.alpha_s_true[e] : kNaN);
    const bool references_ok = std::isfinite(reference(0)) && (!with_c || std::isfinite(reference(1))) &&
        (!with_s || std::isfinite(reference(2)));
    if (bad_end > e + 1 - k || !references_ok) {
      ++skipped_;
      continue;
    }
    starts_.push_back(base + e + 1 - k);
    references_.push_back(reference);
    ++added;
  }
  return added;
}

void TrainingSet::append(const TrainingSet& other) {
  if (other.window_ != window_) {
    throw std::invalid_argument("cannot append windows of " + std::to_string(other.window_) +
                                " samples to a training set of window = " + std::to_string(window_));
  }
  const std::size_t base = samples_.size();
  samples_.insert(samples_.end(), other.samples_.begin(), other.samples_.end());
  for (const std::size_t start : other.starts_) starts_.push_back(base + start);
  references_.insert(references_.end(), other.references_.begin(), other.references_.end());
  neurons_ &= other.neurons_;
  skipped_ += other.skipped_;
}

std::pair<TrainingSet, TrainingSet> TrainingSet::split_tail(double fraction) const {
  require_parameter(std::isfinite(fraction) && fraction > 0.0 && fraction < 1.0, "validation fraction",
                    fraction, "must be in (0, 1)");
  if (size() < 2) throw std::invalid_argument("a training set of fewer than 2 windows cannot be split");
  auto tail = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(size())));
  tail = std::clamp<std::size_t>(tail, 1, size() - 1);
  std::pair<TrainingSet, TrainingSet> parts{TrainingSet(window_), TrainingSet(window_)};
  for (TrainingSet* part : {&parts.first, &parts.second}) {
    part->samples_ = samples_;
    part->neurons_ = neurons_;
  }
  const std::size_t head = size() - tail;
  parts.first.starts_.assign(starts_.begin(), starts_.begin() + static_cast<std::ptrdiff_t>(head));
  parts.first.references_.assign(references_.begin(),
                                 references_.begin() + static_cast<std::ptrdiff_t>(head));
  parts.second.starts_.assign(starts_.begin() + static_cast<std::ptrdiff_t>(head), starts_.end());
  parts.second.references_.assign(references_.begin() + static_cast<std::ptrdiff_t>(head), references_.end());
  parts.first.skipped_ = skipped_;
  return parts;
}

// ---- names -----------------------------------------------------------------------------------------

std::string_view to_string(StoppingRule rule) noexcept {
  return rule == StoppingRule::kValidation ? "validation" : "paper";
}

std::string_view to_string(StopReason reason) noexcept {
  switch (reason) {
    case StopReason::kReachedBound: return "reached_bound";
    case StopReason::kNoImprovement: return "no_improvement";
    case StopReason::kPaperTolerance: return "paper_tolerance";
    case StopReason::kMaxEpochs: return "max_epochs";
    case StopReason::kNumericalFailure: return "numerical_failure";
  }
  return "unknown";
}

StoppingRule parse_stopping_rule(std::string_view text, std::string_view what) {
  if (text == "validation") return StoppingRule::kValidation;
  if (text == "paper") return StoppingRule::kPaper;
  throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                              "' is not a stopping rule: use validation or paper");
}

StopReason parse_stop_reason(std::string_view text, std::string_view what) {
  for (const StopReason reason :
       {StopReason::kReachedBound, StopReason::kNoImprovement, StopReason::kPaperTolerance,
        StopReason::kMaxEpochs, StopReason::kNumericalFailure}) {
    if (text == to_string(reason)) return reason;
  }
  throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                              "' is not a stop reason: use reached_bound, no_improvement, paper_tolerance, "
                              "max_epochs or numerical_failure");
}

// ---- diagnostics -----------------------------------------------------------------------------------

double mean_squared_error(const AdalineWeights& weights, const TrainingSet& set, unsigned neurons) {
  if (set.empty()) return kNaN;
  double sum = 0.0;
  for (std::size_t q = 0; q < set.size(); ++q) {
    sum += a_priori_error(weights, set.input(q), set.reference(q), neurons).squaredNorm();
  }
  return sum / static_cast<double>(set.size());
}

double noise_floor(const AdalineWeights& weights, unsigned neurons, double sigma, double reference_variance) {
  double floor = 0.0;
  for (int i = 0; i < 3; ++i) {
    // Var(l_i^T v) = sigma^2 ||l_i||^2 for white noise v, plus the reference's own variance.
    if (has(neurons, i)) floor += sigma * sigma * weights.row(i).squaredNorm() + reference_variance;
  }
  return floor;
}

double oscillation_leakage(const Eigen::Ref<const Eigen::RowVectorXd>& row, const OscillationBasis& basis,
                           double dt) {
  const Eigen::Index k = row.size();
  double response_c = 0.0;
  double response_s = 0.0;
  for (Eigen::Index j = 0; j < k; ++j) {
    const Vector2 b = basis.at(static_cast<double>(j - k + 1) * dt);
    response_c += row(j) * b(0);
    response_s += row(j) * b(1);
  }
  // max over phase phi of |cos(phi) response_c + sin(phi) response_s|
  return std::hypot(response_c, response_s);
}

// ---- training --------------------------------------------------------------------------------------

void TrainingOptions::validate() const {
  validate_rows<TrainingOptions>(*this, kTrainingOptionRows);
  require_parameter(neurons != 0u && (neurons & ~kAllNeurons) == 0u, "neurons", neurons,
                    "must be a non-empty combination of kNeuronP (1), kNeuronC (2), kNeuronS (4)");
  if (stopping != StoppingRule::kValidation && stopping != StoppingRule::kPaper) {
    throw std::invalid_argument("stopping is not a stopping rule: use validation or paper");
  }
}

AdalineTrainer::AdalineTrainer(const TrainingOptions& options) : options_(options) { options_.validate(); }

TrainingResult AdalineTrainer::train(AdalineWeights& weights, const TrainingSet& training,
                                     const TrainingSet& validation, const ProgressCallback& progress) const {
  const TrainingOptions& o = options_;
  const bool sound = o.stopping == StoppingRule::kValidation;
  if (weights.rows() != 3 || weights.cols() != training.window()) {
    throw std::invalid_argument("weights are " + std::to_string(weights.rows()) + " x " +
                                std::to_string(weights.cols()) + ", training windows have " +
                                std::to_string(training.window()) + " samples");
  }
  if (training.empty()) throw std::invalid_argument("the training set is empty");
  if (!validation.empty() && validation.window() != training.window()) {
    throw std::invalid_argument("validation windows have " + std::to_string(validation.window()) +
                                " samples, training windows " + std::to_string(training.window()));
  }
  if (sound && validation.empty()) {
    throw std::invalid_argument("stopping = validation needs a non-empty validation set");
  }
  unsigned neurons = o.neurons & training.neurons();
  if (!validation.empty()) neurons &= validation.neurons();
  if (neurons == 0u) {
    throw std::invalid_argument(
        "none of the requested neurons has references in the training and validation sets");
  }

  TrainingResult result;
  result.neurons = neurons;
  const auto report = [&](int epoch, double train_mse, double validation_mse, double bound) {
    if (progress) progress({epoch, result.updates, train_mse, validation_mse, bound});
  };
  const auto finish = [&](StopReason reason, const AdalineWeights* restore) {
    if (restore != nullptr) weights = *restore;
    result.reason = reason;
    result.status = reason == StopReason::kNumericalFailure ? Status::kNumericalFailure : Status::kOk;
    result.validation_mse = mean_squared_error(weights, validation, neurons);
    result.bound = noise_floor(weights, neurons, o.sigma_dk, o.reference_variance);
    return result;
  };

  const double margin =
      validation.empty() ? 0.0 : kBoundSigmas * std::sqrt(2.0 / static_cast<double>(validation.size()));
  const double paper_tolerance = o.sigma_dk / std::sqrt(3.0);  // eq. (22)
  AdalineWeights best = weights;
  double best_mse = mean_squared_error(weights, validation, neurons);
  const double start_bound = noise_floor(weights, neurons, o.sigma_dk, o.reference_variance);
  double improving_mse = best_mse;
  report(0, kNaN, best_mse, start_bound);
  if (sound && best_mse <= start_bound * (1.0 + margin)) return finish(StopReason::kReachedBound, nullptr);

  std::vector<std::size_t> order(training.size());
  for (std::size_t q = 0; q < order.size(); ++q) order[q] = q;
  std::mt19937_64 rng(o.seed);
  int stale_epochs = 0;
  for (int epoch = 1; epoch <= o.max_epochs; ++epoch) {
    if (o.shuffle) fisher_yates(order, rng);
    result.epochs = epoch;
    double squared_errors = 0.0;
    std::size_t seen = 0;
    bool paper_passed = false;
    for (const std::size_t q : order) {
      const auto x = training.input(q);
      const Vector3 error = a_priori_error(weights, x, training.reference(q), neurons);
      // Eq. (22): stop as soon as every trained output is within sigma_DK / sqrt(3) of its reference.
      if (!sound && error.cwiseAbs().maxCoeff() <= paper_tolerance) {
        paper_passed = true;
        break;
      }
      squared_errors += error.squaredNorm();
      ++seen;
      widrow_hoff_update(weights, x, x.squaredNorm(), error, neurons, o.gamma, o.eps);
      ++result.updates;
    }
    result.train_mse = seen > 0 ? squared_errors / static_cast<double>(seen) : kNaN;
    if (!weights.allFinite() || (seen > 0 && !std::isfinite(result.train_mse))) {
      return finish(StopReason::kNumericalFailure, &best);
    }
    const double mse = mean_squared_error(weights, validation, neurons);
    const double bound = noise_floor(weights, neurons, o.sigma_dk, o.reference_variance);
    report(epoch, result.train_mse, mse, bound);
    if (!sound) {
      if (paper_passed) return finish(StopReason::kPaperTolerance, nullptr);
      best = weights;  // the last finite weights, restored on a later failure
      continue;
    }
    if (!std::isfinite(mse)) return finish(StopReason::kNumericalFailure, &best);
    if (mse < best_mse) {
      best_mse = mse;
      best = weights;
    }
    // Patience counts epochs without a significant improvement over the last significant one.
    if (mse < improving_mse * (1.0 - o.min_relative_improvement)) {
      improving_mse = mse;
      stale_epochs = 0;
    } else {
      ++stale_epochs;
    }
    if (mse <= bound * (1.0 + margin)) return finish(StopReason::kReachedBound, nullptr);
    if (stale_epochs >= o.patience) return finish(StopReason::kNoImprovement, &best);
  }
  return finish(StopReason::kMaxEpochs, sound ? &best : nullptr);
}

}  // namespace accelid
