// accelid/estimate/adaptive/startup_controller.hpp: the adaptive filter's start-up and re-acquisition, as a
// state machine whose deferred work (fits, the start-up check) runs a fixed budget of work units per sample.
//
// Start-up. The first window() samples (startup_periods periods of the first guess) are collected (kCollect)
// and fitted by batch nonlinear least squares (kFit, adaptive_fit.hpp). Then the start-up check (kCheck,
// kTailFit): the start is where the model explains the record (a release from a hand or a clamp, a settling
// transient, a sensor that starts before the element swings are not equation (1)). The fit's residual is
// split into 8 segments; with m the median segment rms, a segment in the front half with rms >
// startup_check m is not the model's, and the window up to its end is dropped; a front that pulls the whole
// fit off shows instead as a fit of the last three quarters whose robust std is startup_check times smaller
// than the whole window's, and the first quarter is dropped; a window without an oscillation to identify
// (the fit is kRankDeficient) drops its older half, or all but the newest window when more than half a window
// arrived while its fit was deferred (failed starts do not queue up). The kept samples stay and the window
// fills up again. The check needs no noise level (the median segment is the reference). A window that passes
// is kStart: the owner starts the filter from fit() at the window's first sample and replays samples() (kReplay: the
// window and every sample that arrived while the work was deferred), then calls started() (kRun).
//
// Re-acquisition (kRun, kRefit). The controller keeps a ring of the last window() inputs and counts the
// filter's kModelMismatch or kOutlier rows in a row (and their innovation energy). After reacquire_samples
// of them the recent window is fitted; if that fit's robust residual rms is below half the rms of the
// filter's innovations over the run, the start-up runs again on the samples since the run began (kCollect,
// or kFit at once when they fill a window); otherwise the mismatch is one the model itself has.
//
// Budget. advance(budget) runs at most budget + AdaptiveFitter::max_chunk(window()) - 1 work units (a unit is
// one sample of a model propagation or march; adaptive_fit.hpp), whatever the phase; with an unlimited
// budget every job completes in the sample that starts it (the behaviour of a controller without deferral,
// result for result). Samples that arrive while a job is deferred are kept (pending_capacity(): enough for
// the longest job at the given budget), so nothing is dropped. Everything is allocated by the constructor;
// every member is noexcept.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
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
    /// Work units per advance() the samples that arrive meanwhile must be kept for (>= 1): sizes the buffer.
    long budget = std::numeric_limits<long>::max();
  };

  enum class Phase { kCollect, kFit, kCheck, kTailFit, kReplay, kRun, kRefit };

  /// What advance() gave.
  enum class Outcome {
    kBusy,  ///< nothing to report (collecting, or a job not finished)
    kDropped,  ///< a window could not start (an unexplained lead dropped, or too few finite samples)
    kStart,  ///< start the filter from fit() (or a broad prior when !fit().ok()) and replay samples()
    kRestart  ///< a re-acquisition was taken: the filter stops, the start-up runs again
  };

  /// Throws std::invalid_argument on bad parameters or options (the fitter's validation).
  StartupController(const OscillatorParameters& first_guess, const Config& config);

  /// Back to the state after construction: kCollect, empty window and ring, counters 0, fit() kWarmup.
  void reset() noexcept;
  /// The start-up begins again at the next sample (the ring and the counters are kept; a job is abandoned).
  void restart() noexcept;

  /// Every input enters the ring of the recent window, and, before the filter runs, the start-up's samples;
  /// `dt` (the time since the previous sample) is kept for the samples after the window, which the filter
  /// re-reads on their own time grid (the window itself is on the nominal grid, as its fit).
  void push(double alpha, double dt) noexcept;
  /// The deferred work: at most `budget` units (plus one indivisible piece), the budget decremented.
  Outcome advance(long& budget) noexcept;
  /// While the filter runs: the row's status and innovation (rad; NaN if none); may begin a re-acquisition.
  void observe(Status status, double innovation) noexcept;
  /// kReplay: the filter has re-read samples() and runs (kRun).
  void started() noexcept;

  Phase phase() const noexcept { return phase_; }
  /// The start-up window (the fit's span).
  std::span<const double> window() const noexcept { return {buffer_.data(), window_}; }
  /// The samples collected since the start-up began (the window, then those that arrived meanwhile).
  std::span<const double> samples() const noexcept { return {buffer_.data(), buffered_}; }
  /// The time step before each of samples() (NaN within the window: the nominal grid).
  std::span<const double> sample_steps() const noexcept { return {steps_.data(), buffered_}; }
  /// Fits the first window() samples of `samples` at once (the start-up's fit, without the check).
  const AdaptiveFit& fit_window(std::span<const double> samples) noexcept;
  /// The last start-up fit (kWarmup before one ran).
  const AdaptiveFit& fit() const noexcept { return fit_; }

  std::size_t window_samples() const noexcept { return window_; }
  /// Samples beyond the window the buffer keeps for deferred work.
  std::size_t pending_capacity() const noexcept { return buffer_.size() - window_; }
  /// Work units of the longest job (the start-up: fit, check and the tail fit), for the budget's buffer.
  long longest_job() const noexcept;
  /// Samples passed over by the start-up check since the last reset.
  long skipped() const noexcept { return skipped_; }
  /// Re-acquisitions taken since the last reset.
  long reacquisitions() const noexcept { return reacquisitions_; }
  const AdaptiveFitter& fitter() const noexcept { return fitter_; }

 private:
  static constexpr std::size_t kSegments = 8;
  void clear_run() noexcept {
    mismatch_run_ = 0;
    mismatch_energy_ = 0.0;
  }
  // Drops the first `count` collected samples (the rest moves to the front).
  void drop(std::size_t count) noexcept;
  // The check's decision once the segment rms (and the tail fit, if run) are known.
  Outcome decide(std::size_t lead) noexcept;
  Outcome begin_check() noexcept;
  Outcome finish_refit() noexcept;
  void begin_fit() noexcept;

  Config config_;
  double radians_per_signal_unit_;
  OscillatorPropagator propagator_;
  AdaptiveFitter fitter_;
  std::size_t window_;
  std::vector<double> buffer_;
  std::vector<double> steps_;
  std::size_t buffered_ = 0;
  Phase phase_ = Phase::kCollect;
  AdaptiveFit fit_;
  // The check's propagation over the window: the state, the sample, the segments' sums.
  State check_x_;
  std::size_t check_k_ = 0;
  std::array<double, kSegments> check_sum_{};
  std::array<long, kSegments> check_count_{};
  std::vector<double> recent_;
  std::size_t recent_next_ = 0, recent_count_ = 0;
  std::size_t mismatch_run_ = 0;
  double mismatch_energy_ = 0.0;  // sum of squared innovations over the run, rad^2
  // The run a refit was begun for, and the samples since.
  std::size_t refit_run_ = 0, refit_elapsed_ = 0;
  double refit_energy_ = 0.0;
  long skipped_ = 0;
  long reacquisitions_ = 0;
};

}  // namespace accelid::adaptive
