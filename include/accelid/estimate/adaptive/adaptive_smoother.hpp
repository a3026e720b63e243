// accelid/estimate/adaptive/adaptive_smoother.hpp: the fixed-interval (Rauch-Tung-Striebel) smoother of the adaptive
// EKF, for recorded data (`accelid estimate --method adaptive --smooth`).
//
// Purpose. Given a whole record, every sample gets the estimate from all the data, before and after it:
// alpha_P, alpha_C, alpha_S, w0, xi and their standard deviations. With constant parameters (no random walk)
// this is the batch nonlinear least-squares fit of the whole record (adaptive_fit.hpp); with random walks on
// alpha_P, w0 and xi it is their two-sided (zero-lag) estimate, which a causal filter cannot give.
//
// Method. The start is where the causal filter last started (AdaptiveEkf's start-up with its check, or its
// last re-acquisition): what comes before (a hand-lift, a clamp, a start the filter gave up) is warmup with
// NaN fields here too, so a record whose model changes is smoothed from its last change. Forward: AdaptiveEkf
// with the same options, started from the batch fit of the first startup_periods periods from there
// (AdaptiveEkf::initialise_from) and run over every later sample, storing x_k|k, P_k|k,
// x_k|k-1, P_k|k-1 and the exact RK4 Jacobian F_k (adaptive_model.hpp). Backward (Rauch, Tung, Striebel 1965):
//     G_k     = P_k|k F_{k+1}^T P_{k+1|k}^{-1}          (LDLT solve of the Jacobi-scaled P_{k+1|k}, never an inverse)
//     x_k|N   = x_k|k + G_k (x_{k+1|N} - x_{k+1|k})
//     P_k|N   = P_k|k + G_k (P_{k+1|N} - P_{k+1|k}) G_k^T        (symmetrised)
// Because the linearisation points are the filter's, this is the extended RTS smoother; the start-up fit puts
// the filter within ~1e-5 (relative, in w0) of the truth, so the second-order linearisation error is far
// below the noise (measured: the smoothed record matches the batch fit to 0.01 of its std).
// Properties: P_k|N <= P_k|k (the smoother never reports a larger variance than the filter), and for a
// constant state component (zero walk) the smoothed value is the final filtered one at every sample.
// Zero pivots (a component with zero variance, e.g. fixed w0/xi) are handled by LDLT's pseudo-inverse.
//
// Guarantees. Offline: allocates O(N) storage (about 120 doubles per sample) and returns one Estimate per
// input sample; never throws for bad data (gaps and outliers carry their Status as in the filter). A record
// shorter than the start-up window on which the start-up fit cannot start (AdaptiveFit kWarmup: fewer than 7
// finite samples, or no oscillation found) gets kWarmup and NaN fields at every sample, as from the filter,
// which never starts on it.
//
// References: H. E. Rauch, F. Tung, C. T. Striebel, "Maximum likelihood estimates of linear dynamic
// systems", AIAA Journal 3(8), 1965, 1445-1450; S. Sarkka, "Bayesian Filtering and Smoothing", Cambridge
// 2013, sections 8.2 (RTS) and 9.1 (extended RTS smoother); the paper's filter, docs/theory.md 2.5.
#pragma once

#include <span>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

/// Both passes, one Estimate per input sample each.
struct AdaptiveSmootherResult {
  std::vector<Estimate> filtered;  ///< the forward EKF (including the re-read start-up window)
  std::vector<Estimate> smoothed;  ///< the fixed-interval estimates from all samples
};

class AdaptiveSmoother {
 public:
  using Options = AdaptiveEkf::Options;

  /// The same arguments as AdaptiveEkf; throws std::invalid_argument for invalid ones.
  explicit AdaptiveSmoother(const OscillatorParameters& first_guess);
  AdaptiveSmoother(const OscillatorParameters& first_guess, const Options& options);

  /// Smooths a whole record (signal units, NaN = gap). An empty record gives empty results.
  AdaptiveSmootherResult run(std::span<const double> alpha) const;
  /// Only the smoothed estimates.
  std::vector<Estimate> smooth(std::span<const double> alpha) const { return run(alpha).smoothed; }

  const OscillatorParameters& first_guess() const noexcept { return first_guess_; }
  const Options& options() const noexcept { return options_; }

 private:
  // Both passes from the first sample of `alpha` (the start found by run()).
  AdaptiveSmootherResult run_from_start(std::span<const double> alpha) const;

  OscillatorParameters first_guess_;
  Options options_;
};

}  // namespace accelid
