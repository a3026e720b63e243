// accelid/evaluate/methods.hpp: the estimators under evaluation, each built for a scenario with only what it
// is told.
//
// An evaluation must give every method the same information a real instrument would: the ASSUMED parameters
// of the scenario (Scenario::assumed_parameters(): assumed_omega0, assumed_xi, the true dt, equilibrium and
// units) and the white sensor noise sigma = scenario.sigma converted to the scenario's units. Nothing else
// about the truth reaches an estimator. The ADALINE is the one method that learns: it is trained on the fly
// (adaline_training.hpp) on simulated records of the same scenario, whose seeds start at
// MethodOptions::adaline_seed, far from the evaluation seeds (the Monte Carlo driver checks that the two
// ranges are disjoint, so no evaluation record was ever seen in training).
//
// Configuration of each method (docs/theory.md 4.2 defaults):
//   kalman   KalmanFilter (approach 2, closed-form Phi, the paper's Q = 0 unless kalman_q_r > 0), sigma as
//            above, a_max = the scenario's release amplitude (the prior (17) of docs/theory.md 2.4).
//   lsq      SlidingLsq, direct form, window = window_periods damped periods of the assumed parameters
//            (2 periods = 1257 samples for the default element at 10 Hz), gaps recomputed.
//   adaline  Adaline with the LSQ window, started from the LS weights of the assumed parameters and trained
//            by Widrow-Hoff (eq. (21)) with the validation stopping rule; no online adaptation while evaluated.
//   adaptive AdaptiveEkf (estimate/adaptive/adaptive_ekf.hpp): the assumed w0 and xi are only its first guesses; it
//            identifies w0 and xi itself (start-up batch fit, then an EKF on equation (1)); its own defaults
//            except noise_std = sigma and alpha_p_walk = adaptive_alpha_p_walk (0, like the Kalman filter's Q).
//   window-fit WindowFit (estimate/window_fit/window_fit.hpp) with the LSQ window; the assumed w0 and xi are
//            only its first guesses; no sigma (it estimates its own robust scale). The reference the adaptive
//            estimator is measured against: no long memory of w0 and xi.
//
// Construction (which trains the ADALINE) is the expensive part and happens once per scenario; make() is
// const and thread-safe, so the Monte Carlo workers build their own estimator per run from one factory.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/adaline/adaline_training.hpp"
#include "accelid/estimate/estimator.hpp"
#include "accelid/estimate/registry.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid {

/// First seed of the ADALINE training records by default: 2^62, far above any evaluation seed a user types.
inline constexpr std::uint64_t kDefaultTrainingSeed = std::uint64_t{1} << 62;

/// Noise std given to the estimators when the scenario is noise-free (sigma = 0), arcsec. The Kalman filter
/// needs L = sigma^2 > 0; 1e-3" is far below every effect evaluated and keeps S well conditioned.
inline constexpr double kNoiseFreeSigmaArcsec = 1e-3;

struct MethodOptions {
  /// LSQ and ADALINE window, damped periods of the ASSUMED parameters (near the unstable equilibrium:
  /// periods of 2 pi / w0); > 0, and the window must hold >= 3 samples.
  double window_periods = 2.0;
  /// Kalman random-walk variance of alpha_P per step, signal units^2; >= 0 (0: the paper's Q = 0).
  double kalman_q_r = 0.0;
  /// Adaptive estimator's random walk of alpha_P, signal units / sqrt(s); >= 0 (0: constant alpha_P, its
  /// default). A change D over T seconds needs about D / sqrt(T) to be followed (10" in 60 s: ~1.3).
  double adaptive_alpha_p_walk = 0.0;
  /// Simulated records the ADALINE is trained on; >= 1.
  std::size_t adaline_records = 4;
  /// Samples between the newest samples of consecutive training windows; >= 1.
  std::size_t adaline_stride = 10;
  /// Training epochs at most (the validation rule usually stops much earlier); >= 1.
  int adaline_epochs = 20;
  /// Widrow-Hoff gain gamma of eq. (21), step mu = 2 gamma; 0 < gamma < 1.
  double adaline_gamma = 0.5;
  /// Fraction of the training windows held out for the validation stopping rule; in (0, 1).
  double adaline_validation = 0.25;
  /// Seed of the first training record (records use adaline_seed, adaline_seed + 1, ...).
  std::uint64_t adaline_seed = kDefaultTrainingSeed;
  /// Every option of each method (evaluate keys METHOD.NAME, sweep.hpp): the base of the Options the factory
  /// builds, over which it sets what the evaluation decides (sigma, the window, a_max, and q_r and
  /// alpha_p_walk from kalman_q_r and adaptive_alpha_p_walk above).
  KalmanFilterOptions kalman{};
  SlidingLsqOptions lsq{};
  Adaline::Options adaline{};
  AdaptiveEkf::Options adaptive{};
  WindowFitOptions window_fit{};

  /// Throws std::invalid_argument naming the field and its valid range.
  void validate() const;
};

/// What the ADALINE training did, for the report.
struct AdalineTrainingSummary {
  std::size_t training_windows = 0;
  std::size_t validation_windows = 0;
  std::uint64_t first_seed = 0;
  std::size_t records = 0;
  TrainingResult result;
};

/// Builds the estimators of `methods` for one scenario (see the header comment) through the registry
/// (estimate/registry.hpp).
class MethodFactory {
 public:
  /// Validates the scenario and the options, computes the window and trains the ADALINE if it is listed.
  /// Throws std::invalid_argument naming the field (or the method) on bad configuration.
  MethodFactory(const Scenario& scenario, std::vector<Method> methods, const MethodOptions& options = {});

  /// A fresh estimator for `method` (one of methods(); std::invalid_argument otherwise). Thread-safe.
  std::unique_ptr<Estimator> make(Method method) const;

  const std::vector<Method>& methods() const noexcept { return methods_; }
  const Scenario& scenario() const noexcept { return scenario_; }
  const MethodOptions& options() const noexcept { return options_; }
  /// K of the LSQ and ADALINE window, samples.
  int window() const noexcept { return window_; }
  /// The noise std the estimators are given, signal units (scenario.sigma, or kNoiseFreeSigmaArcsec).
  double sigma() const noexcept { return sigma_; }
  /// Training summary when the ADALINE is among the methods.
  const std::optional<AdalineTrainingSummary>& adaline_training() const noexcept { return training_; }
  /// The trained ADALINE weights (empty unless the ADALINE is among the methods).
  const AdalineWeights& adaline_weights() const noexcept { return adaline_weights_; }

 private:
  void train_adaline();

  Scenario scenario_;
  std::vector<Method> methods_;
  MethodOptions options_;
  int window_ = 0;
  double sigma_ = 0.0;
  AdalineWeights adaline_weights_;
  std::optional<AdalineTrainingSummary> training_;
};

}  // namespace accelid
