// accelid/estimate/adaline/adaline_training.hpp: Widrow-Hoff training of the ADALINE (adaline.hpp), training sets
// and stopping rules.
//
// Purpose. Offline training of the three neurons on windows x_q (K samples, oldest first) with reference
// values Z_q = (alpha_P, alpha_C, alpha_S) at each window's newest sample (the convention of types.hpp),
// from a calibration record or from the simulator. One update per training window, the rule of eq. (21):
//     e_q  = Z_q - L(q-1) x_q                                        (a-priori error)
//     l_i(q) = l_i(q-1) + 2 gamma e_{q,i} x_q / (eps + x_q^T x_q),   i in the trained neurons        (21)
// An epoch is one pass over the training set in a seeded random order. Neurons without a reference (e.g. a
// calibration record with only alpha_p_true) keep their start weights.
//
// Why it works (docs/theory.md 3.5). Noise-free windows lie in span(H) of lsq_coefficients.hpp, and normalised
// LMS converges to the solution of H^T l = e_1 nearest to its start, so from zero weights it reaches the
// minimum-norm solution H (H^T H)^{-1} e_1 = l_P exactly; from LS weights for the wrong w0 it removes the
// mismatch bias while ||l_P|| (the noise gain) moves by well under 1 %.
//
// Stopping rules.
//  * kPaper, eq. (22): stop at the first window whose a-priori errors satisfy |e_i| <= sigma_DK / sqrt(3)
//    on every trained output. A one-shot test: an estimator whose bias is well below the threshold
//    (0.577 sigma_DK) passes at once, bias and all (docs/theory.md 3.5.4).
//  * kValidation (default): after each epoch the mean squared error over a held-out validation set,
//        MSE = sum_i mean_q (Z_{q,i} - l_i^T x_q)^2 over the trained neurons i,
//    is compared with the variance an unbiased estimator with the current weights must have,
//        bound = sum_i (sigma_DK^2 ||l_i||^2 + reference_variance)
//    (for l_i = the LS row this is the Cramer-Rao bound of the window, docs/theory.md 3.3). Because MSE = bound +
//    bias^2 for white noise, reaching the bound means the bias is gone. Stop when MSE <= bound (1 + m) with
//    m = 3 sqrt(2 / N_validation) (the statistical resolution of the validation set, see the .cpp), or
//    when the MSE has not improved by `min_relative_improvement` for `patience` epochs (then the best
//    weights are restored), or after `max_epochs`.
//
// Real-time. Training is offline and allocates (shuffled order, best weights); it never prints: progress is
// reported through a callback. Numerical failure (non-finite weights) is returned as a Status.
//
// References. The paper, eqs. (21)-(22) (docs/theory.md 1, 3.5). B. Widrow, S. D. Stearns, "Adaptive Signal
// Processing", 1985, ch. 6; S. Haykin, "Adaptive Filter Theory", 4th ed., 2002, sec. 6.1-6.3 (NLMS);
// C. M. Bishop, "Neural Networks for Pattern Recognition", 1995, sec. 9.2.4 (early stopping on a
// validation set).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/model/oscillation.hpp"
#include "accelid/types.hpp"

namespace accelid {

/// A record given as columns, for cutting training windows. All non-empty columns have the same length.
struct RecordColumns {
  std::span<const double> alpha;  ///< measured angle alpha* (NaN = missing sample)
  std::span<const double> alpha_p_true;  ///< reference alpha_P at each sample (required)
  std::span<const double> alpha_c_true;  ///< reference alpha_C at each sample (empty: not available)
  std::span<const double> alpha_s_true;  ///< reference alpha_S at each sample (empty: not available)
};

/// Training windows (K contiguous samples each, oldest first) with their references. Windows cut from one
/// record share its storage, so overlapping windows (stride < K) cost no extra memory.
class TrainingSet {
 public:
  /// An empty set of windows of `window` >= 3 samples (throws std::invalid_argument otherwise).
  explicit TrainingSet(int window);

  int window() const noexcept { return window_; }
  std::size_t size() const noexcept { return starts_.size(); }
  bool empty() const noexcept { return starts_.empty(); }
  /// Neurons that have a reference in every window (kAllNeurons while empty).
  unsigned neurons() const noexcept { return neurons_; }
  /// Windows rejected so far because a sample or a provided reference was NaN/Inf.
  std::size_t skipped_windows() const noexcept { return skipped_; }

  /// Window n, oldest sample first.
  Eigen::Map<const Eigen::VectorXd> input(std::size_t n) const noexcept {
    return Eigen::Map<const Eigen::VectorXd>(samples_.data() + starts_[n], window_);
  }
  /// References (alpha_P, alpha_C, alpha_S) at window n's newest sample; NaN where not available.
  const Vector3& reference(std::size_t n) const noexcept { return references_[n]; }

  /// Appends one window of exactly K samples (std::invalid_argument otherwise) with its references; a
  /// non-finite alpha_C/alpha_S entry means "no reference". Returns false (and counts the window as
  /// skipped) if a sample or alpha_P is not finite.
  bool add_window(std::span<const double> samples, const Vector3& reference);
  /// Cuts every window whose newest sample is K-1, K-1+stride, ... from the record (stride >= 1), with the
  /// references at that newest sample; skips (and counts) windows holding a NaN/Inf sample or reference.
  /// Throws std::invalid_argument naming the column if the lengths differ. Returns the windows added.
  std::size_t add_record(const RecordColumns& record, std::size_t stride);
  /// Appends all windows of `other` (same K, else std::invalid_argument).
  void append(const TrainingSet& other);
  /// Splits off the last `fraction` of the windows (0 < fraction < 1) as a validation set: windows are
  /// stored in time order per record, so the tail is the part least correlated with the rest.
  /// Returns {training, validation}.
  std::pair<TrainingSet, TrainingSet> split_tail(double fraction) const;

 private:
  int window_;
  std::vector<double> samples_;
  std::vector<std::size_t> starts_;
  std::vector<Vector3> references_;
  unsigned neurons_ = kAllNeurons;
  std::size_t skipped_ = 0;
};

enum class StoppingRule {
  kValidation,  ///< validation MSE reaches the bound or stops improving (default; sound)
  kPaper  ///< eq. (22): one window with |e_i| <= sigma_DK / sqrt(3) on all trained outputs
};
enum class StopReason {
  kReachedBound,  ///< validation MSE <= bound (1 + 3 sqrt(2 / N_validation))
  kNoImprovement,  ///< no validation improvement for `patience` epochs; best weights restored
  kPaperTolerance,  ///< eq. (22) was satisfied
  kMaxEpochs,  ///< `max_epochs` passes done (kValidation: best weights restored)
  kNumericalFailure  ///< weights or errors became non-finite; best weights restored
};

std::string_view to_string(StoppingRule rule) noexcept;
std::string_view to_string(StopReason reason) noexcept;
/// Parses "validation" or "paper"; throws std::invalid_argument naming `what`.
StoppingRule parse_stopping_rule(std::string_view text, std::string_view what = "stopping");
/// Parses the words of to_string(StopReason); throws std::invalid_argument naming `what`.
StopReason parse_stop_reason(std::string_view text, std::string_view what = "stop_reason");

struct TrainingOptions {
  double gamma = 0.5;  ///< gain gamma of eq. (21), step mu = 2 gamma; 0 < 2 gamma < 2
  double eps = 1e-9;  ///< regularisation of x^T x, signal units^2; > 0
  int max_epochs = 100;  ///< passes over the training set; >= 1
  StoppingRule stopping = StoppingRule::kValidation;  ///< see the header comment
  double sigma_dk = 1.0;  ///< white-noise std of the training inputs, signal units; > 0 (eq. (22), bound)
  double reference_variance = 0.0;  ///< variance of the reference values themselves, signal units^2; >= 0
  int patience = 5;  ///< kValidation: epochs without improvement before stopping; >= 1
  double min_relative_improvement = 1e-3;  ///< an epoch improves if MSE < best (1 - this); in [0, 1)
  unsigned neurons = kAllNeurons;  ///< neurons to train (those with references in the set); non-zero
  bool shuffle = true;  ///< visit the windows in a new seeded random order each epoch
  std::uint64_t seed = 1;  ///< seed of the shuffle (std::mt19937_64, own Fisher-Yates: portable)

  /// Throws std::invalid_argument naming the field and its valid range.
  void validate() const;
};

/// What the progress callback receives after each epoch (epoch 0: the start weights, before training).
struct TrainingProgress {
  int epoch = 0;
  std::size_t updates = 0;  ///< weight updates so far
  double train_mse = kNaN;  ///< mean a-priori squared error of the epoch, summed over trained neurons
  double validation_mse = kNaN;  ///< validation MSE (NaN without a validation set)
  double bound = kNaN;  ///< sum_i sigma_DK^2 ||l_i||^2 + reference_variance
};
using ProgressCallback = std::function<void(const TrainingProgress&)>;

struct TrainingResult {
  int epochs = 0;  ///< epochs run (a partial epoch counts)
  std::size_t updates = 0;  ///< weight updates applied
  unsigned neurons = 0;  ///< neurons trained
  double train_mse = kNaN;  ///< of the last epoch
  double validation_mse = kNaN;  ///< of the returned weights (NaN without a validation set)
  double bound = kNaN;  ///< of the returned weights
  StopReason reason = StopReason::kMaxEpochs;
  Status status = Status::kOk;  ///< kNumericalFailure with reason kNumericalFailure
};

/// The Widrow-Hoff trainer.
class AdalineTrainer {
 public:
  /// Throws std::invalid_argument on a bad option (e.g. gamma outside 0 < 2 gamma < 2).
  explicit AdalineTrainer(const TrainingOptions& options);

  /// Trains `weights` (3 x K) in place. `validation` may be empty only with the kPaper rule. Throws
  /// std::invalid_argument if the sizes disagree, the training set is empty, or no requested neuron has
  /// references in both sets.
  TrainingResult train(AdalineWeights& weights, const TrainingSet& training, const TrainingSet& validation,
                       const ProgressCallback& progress = {}) const;

  const TrainingOptions& options() const noexcept { return options_; }

 private:
  TrainingOptions options_;
};

/// sum over `neurons` of the mean squared error (Z_i - l_i^T x) over the set (NaN for an empty set).
double mean_squared_error(const AdalineWeights& weights, const TrainingSet& set, unsigned neurons);
/// sum over `neurons` of sigma^2 ||l_i||^2 + reference_variance: the MSE of an unbiased estimator.
double noise_floor(const AdalineWeights& weights, unsigned neurons, double sigma, double reference_variance);
/// Worst case over phase of the response of a weight row to an oscillation of unit amplitude at the newest
/// sample, sqrt((l . b_C)^2 + (l . b_S)^2) with b over the window's local times tau_j = (j - K + 1) dt
/// (lsq_coefficients.hpp). For the alpha_P row this is the bias per unit amplitude that the oscillation
/// `basis` leaves in alpha_P_hat (|H_P| at the oscillation's frequency and damping); 0 for the exact LS row.
double oscillation_leakage(const Eigen::Ref<const Eigen::RowVectorXd>& row, const OscillationBasis& basis,
                           double dt);

}  // namespace accelid
