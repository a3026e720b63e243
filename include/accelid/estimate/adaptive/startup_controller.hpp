// accelid/estimate/adaptive/startup_controller.hpp: the adaptive filter's start-up and re-acquisition: which
// samples the filter starts from, and from what fit.
//
// Start-up. The first window() samples (startup_periods periods of the first guess) are collected and fitted
// by batch nonlinear least squares (adaptive_fit.hpp); the filter starts at the window's first sample from
// that fit and re-reads the window. The start-up check comes first: the start is where the model explains
// the record (a release from a hand or a clamp, a settling transient, a sensor that starts before the
// element swings are not equation (1)). The fit's residual is split into 8 segments; with m the median
// segment rms, a segment in the front half with rms > startup_check m is not the model's, and the window up
// to its end is dropped; a front that pulls the whole fit off shows instead as a fit of the last three
// quarters whose robust std is startup_check times smaller than the whole window's, and the first quarter
// is dropped; a window without an oscillation to identify (the fit is kRankDeficient) drops its older half.
// The kept samples stay and the window fills up again. The check needs no noise level (the median segment is
// the reference).
//
// Re-acquisition. The controller keeps a ring of the last window() inputs and counts the filter's rows that
// are kModelMismatch or kOutlier in a row (and their innovation energy). After reacquire_samples of them the
// recent window is fitted; if that fit's robust residual rms is below half the rms of the filter's
// innovations over the run, the start-up runs again on the samples since the run began; otherwise the
// mismatch is one the model itself has (the fit shares it) and nothing changes.
//
// Cost: a window's fit (adaptive_fit.hpp: search plus LM, ~300 flops per sample and iteration), the check's
// propagation over the window and at most one more fit of three quarters of it. Everything is allocated by
// the constructor; every member is noexcept.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_fit.hpp"
#include "accelid/estimate/adaptive/adaptive_model.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid::adaptive {

class StartupController {
 public:
  struct Config {
    std::size_t window = 0;  ///< start-up window, samples (>= kStateSize + 1)
    std::size_t reacquire_samples = 0;  ///< mismatch/outlier rows in a row before a refit; 0: never
    double startup_check = 3.0;  ///< > 1 (inf: no check)
    double max_substep_phase = 0.02;  ///< RK4 sub-step bound of the check's propagation
    AdaptiveFitOptions fit;  ///< the window's fit
  };

  /// What the full window gave.
  enum class Outcome {
    kRefill,  ///< too few finite samples to fit: the window starts again, empty
    kDropped,  ///< an unexplained lead was dropped (the rest kept): keep collecting
    kStart  ///< start the filter from fit() (or a broad prior when !fit().ok()) and re-read window()
  };

  /// Throws std::invalid_argument on bad parameters or options (the fitter's validation).
  StartupController(const OscillatorParameters& first_guess, const Config& config);

  /// Back to the state after construction: empty window and ring, no run, counters 0, fit() kWarmup.
  void reset() noexcept;
  /// The start-up begins again at the next sample (the ring and the counters are kept).
  void restart() noexcept {
    buffered_ = 0;
    clear_run();
  }

  /// Every input, started or not, enters the ring of the recent window.
  void remember(double alpha) noexcept;
  /// Before the start: the sample joins the window; true when the window is full.
  bool collect(double alpha) noexcept;
  /// The full window: fit and start-up check.
  Outcome check_window() noexcept;
  /// The window (valid as the start's samples after check_window() returned kStart).
  std::span<const double> window() const noexcept { return buffer_; }
  /// Fits the first window() samples of `samples` (the start-up's fit, without the check).
  const AdaptiveFit& fit_window(std::span<const double> samples) noexcept;
  /// The last start-up fit (kWarmup before one ran).
  const AdaptiveFit& fit() const noexcept { return fit_; }

  /// While the filter runs: the row's status and innovation (rad; NaN if none). Returns true when a
  /// re-acquisition is due (reacquire() must be called next).
  bool observe(Status status, double innovation) noexcept;
  /// Refits the recent window; true if the start-up runs again (the window then holds the samples since the
  /// mismatch began and fills up as before the first start). The run is cleared either way.
  bool reacquire() noexcept;

  std::size_t window_samples() const noexcept { return buffer_.size(); }
  std::size_t buffered() const noexcept { return buffered_; }
  /// Samples passed over by the start-up check since the last reset.
  long skipped() const noexcept { return skipped_; }
  /// Re-acquisitions taken since the last reset.
  long reacquisitions() const noexcept { return reacquisitions_; }
  const AdaptiveFitter& fitter() const noexcept { return fitter_; }

 private:
  void clear_run() noexcept {
    mismatch_run_ = 0;
    mismatch_energy_ = 0.0;
  }
  // Samples at the front of the window that `fit` does not explain, 0 if none.
  std::size_t unexplained_lead(std::span<const double> window, const AdaptiveFit& fit) noexcept;

  Config config_;
  double radians_per_signal_unit_;
  OscillatorPropagator propagator_;
  AdaptiveFitter fitter_;
  std::vector<double> buffer_;
  std::size_t buffered_ = 0;
  AdaptiveFit fit_;
  std::vector<double> recent_;
  std::size_t recent_next_ = 0, recent_count_ = 0;
  std::size_t mismatch_run_ = 0;
  double mismatch_energy_ = 0.0;  // sum of squared innovations over the run, rad^2
  long skipped_ = 0;
  long reacquisitions_ = 0;
};

}  // namespace accelid::adaptive
