#include "accelid/estimate/adaptive/adaptive_smoother.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace accelid {
namespace {

// What the backward pass needs of each forward step.
struct ForwardStep {
  adaptive::State filtered_state;
  adaptive::Covariance filtered_covariance;
  adaptive::State predicted_state;  // x_k|k-1
  adaptive::Covariance predicted_covariance;
  adaptive::Jacobian transition;  // F from k-1 to k
  Status status = Status::kOk;
  double nis = kNaN;
};

// G = P_f F^T P_pred^{-1}, from G^T = P_pred^{-1} (F P_f). P_pred is scaled to unit diagonal first, so that
// LDLT sees entries of order 1 whatever the spread of the internal units (1e-15 rad^2 next to 1e-6 (rad/s)^2).
adaptive::Jacobian smoother_gain(const adaptive::Covariance& filtered, const adaptive::Jacobian& transition,
                                 const adaptive::Covariance& predicted) {
  adaptive::State scale;
  for (int i = 0; i < adaptive::kStateSize; ++i) {
    const double d = predicted(i, i);
    scale(i) = d > 0.0 ? 1.0 / std::sqrt(d) : 0.0;
  }
  const adaptive::Covariance scaled = scale.asDiagonal() * predicted * scale.asDiagonal();
  const Eigen::LDLT<adaptive::Covariance> ldlt(scaled);
  const adaptive::Jacobian rhs = scale.asDiagonal() * (transition * filtered);
  // P_pred^{-1} = S (S P_pred S)^{-1} S with S = diag(scale).
  const adaptive::Jacobian gain_transpose = scale.asDiagonal() * ldlt.solve(rhs);
  return gain_transpose.transpose();
}

}  // namespace

AdaptiveSmoother::AdaptiveSmoother(const OscillatorParameters& first_guess)
    : AdaptiveSmoother(first_guess, Options{}) {}

AdaptiveSmoother::AdaptiveSmoother(const OscillatorParameters& first_guess, const Options& options)
    : first_guess_(first_guess), options_(options) {
  first_guess_.validate();
  options_.validate();
}

AdaptiveSmootherResult AdaptiveSmoother::run(std::span<const double> record) const {
  AdaptiveSmootherResult result;
  if (record.empty()) return result;
  // Where the causal filter last started (its start-up check, and its re-acquisitions after a sustained
  // mismatch): the rows before are warmup here too, and both passes run on the rest, so a hand-lift, a
  // clamp or a start the filter itself had to give up is not smoothed into the swing.
  std::size_t start = 0;
  {
    AdaptiveEkf probe(first_guess_, options_);
    bool was_started = false;
    for (std::size_t k = 0; k < record.size(); ++k) {
      probe.step(record[k]);
      if (probe.started() && !was_started) start = probe.start_sample();
      was_started = probe.started();
    }
  }
  if (start > 0) {
    AdaptiveSmootherResult rest = run_from_start(record.subspan(start));
    result.filtered.assign(start, Estimate{.status = Status::kWarmup});
    result.smoothed = result.filtered;
    result.filtered.insert(result.filtered.end(), rest.filtered.begin(), rest.filtered.end());
    result.smoothed.insert(result.smoothed.end(), rest.smoothed.begin(), rest.smoothed.end());
    return result;
  }
  return run_from_start(record);
}

AdaptiveSmootherResult AdaptiveSmoother::run_from_start(std::span<const double> alpha) const {
  AdaptiveSmootherResult result;
  const std::size_t n = alpha.size();
  if (n == 0) return result;
  AdaptiveEkf ekf(first_guess_, options_);
  const std::size_t window = std::min(n, ekf.startup_samples());
  if (ekf.initialise_from(alpha.first(window)) == Status::kWarmup && n < ekf.startup_samples()) {
    // A record shorter than the start-up window, on which the fit cannot start (too few finite samples, or no
    // oscillation found): the filter would never start on it, and a prior from the spread of so few samples
    // would claim a precision the data do not have.
    result.filtered.assign(n, Estimate{.status = Status::kWarmup});
    result.smoothed = result.filtered;
    return result;
  }

  // Forward pass.
  std::vector<ForwardStep> forward(n);
  result.filtered.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    ForwardStep& f = forward[k];
    f.status = ekf.filter(alpha[k]);
    f.filtered_state = ekf.state();
    f.filtered_covariance = ekf.covariance();
    f.predicted_state = ekf.predicted_state();
    f.predicted_covariance = ekf.predicted_covariance();
    f.transition = ekf.transition();
    f.nis = ekf.nis();
    result.filtered[k] = ekf.estimate(f.status);
  }

  // Backward pass: x_k|N, P_k|N from x_{k+1|N}, P_{k+1|N}.
  const double radians_per_signal_unit = radians_per_unit(first_guess_.units);
  result.smoothed.resize(n);
  adaptive::State next_state = forward[n - 1].filtered_state;
  adaptive::Covariance next_covariance = forward[n - 1].filtered_covariance;
  const auto emit = [&](std::size_t k) {
    Estimate e = adaptive::to_estimate(next_state, next_covariance, first_guess_.equilibrium,
                                       radians_per_signal_unit, forward[k].status);
    e.nis = forward[k].nis;
    result.smoothed[k] = e;
  };
  emit(n - 1);
  for (std::size_t k = n - 1; k-- > 0;) {
    const ForwardStep& now = forward[k];
    const ForwardStep& later = forward[k + 1];
    const adaptive::Jacobian gain =
        smoother_gain(now.filtered_covariance, later.transition, later.predicted_covariance);
    next_state = now.filtered_state + gain * (next_state - later.predicted_state);
    next_covariance =
        now.filtered_covariance + gain * (next_covariance - later.predicted_covariance) * gain.transpose();
    next_covariance = 0.5 * (next_covariance + next_covariance.transpose());
    emit(k);
  }
  return result;
}

}  // namespace accelid
