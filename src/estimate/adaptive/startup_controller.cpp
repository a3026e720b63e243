#include "accelid/estimate/adaptive/startup_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace accelid::adaptive {
namespace {

// Samples to keep beyond the window for a deferred job of `work` units at `budget` per sample, and for the
// replay that follows it (the replay gains at least one sample per sample on the new ones).
std::size_t pending_for(long work, long budget, std::size_t window) {
  if (budget == std::numeric_limits<long>::max()) return 1;
  const auto deferred = static_cast<std::size_t>(work / std::max<long>(1, budget) + 2);
  return 2 * (deferred + window) + 2;
}

}  // namespace

StartupController::StartupController(const OscillatorParameters& first_guess, const Config& config)
    : config_(config),
      radians_per_signal_unit_(radians_per_unit(first_guess.units)),
      // Sub-steps sized for the fastest w0 the start-up search may find.
      propagator_(first_guess.equilibrium, first_guess.dt,
                  substeps_for(first_guess.omega0 * std::max(1.0, config.fit.search_max_ratio),
                               first_guess.dt, config.max_substep_phase)),
      fitter_(first_guess, config.fit, config.window),
      window_(config.window),
      recent_(config.window, kNaN) {
  buffer_.assign(window_ + pending_for(longest_job(), config.budget, window_), kNaN);
  steps_.assign(buffer_.size(), kNaN);
  reset();
}

long StartupController::longest_job() const noexcept {
  // The fit, the check's propagation, the tail fit; a re-acquisition's refit is one fit.
  return fitter_.max_work(window_) + static_cast<long>(window_) + 2 +
      fitter_.max_work(window_ - 2 * (window_ / kSegments));
}

void StartupController::reset() noexcept {
  fit_ = AdaptiveFit{};
  fit_.status = Status::kWarmup;
  recent_next_ = recent_count_ = 0;
  skipped_ = 0;
  reacquisitions_ = 0;
  restart();
}

void StartupController::restart() noexcept {
  buffered_ = 0;
  phase_ = Phase::kCollect;
  clear_run();
}

void StartupController::push(double alpha, double dt) noexcept {
  recent_[recent_next_] = alpha;
  recent_next_ = (recent_next_ + 1) % recent_.size();
  recent_count_ = std::min(recent_count_ + 1, recent_.size());
  if (phase_ == Phase::kRun || phase_ == Phase::kRefit) {
    if (phase_ == Phase::kRefit) ++refit_elapsed_;
    return;
  }
  if (buffered_ == buffer_.size()) {
    // A deferral longer than the buffer (start-up checks that drop less than arrives meanwhile): the oldest
    // samples go (warmup rows, counted as skipped) and the start-up begins again on the newest window.
    const std::size_t count = buffered_ - (window_ - 1);
    skipped_ += static_cast<long>(count);
    drop(count);
  }
  steps_[buffered_] = buffered_ < window_ ? kNaN : dt;
  buffer_[buffered_++] = alpha;
}

void StartupController::begin_fit() noexcept {
  fitter_.begin(window());
  phase_ = Phase::kFit;
}

const AdaptiveFit& StartupController::fit_window(std::span<const double> samples) noexcept {
  fit_ = fitter_.fit(samples.first(std::min(samples.size(), window_)));
  return fit_;
}

void StartupController::drop(std::size_t count) noexcept {
  std::copy(buffer_.begin() + static_cast<std::ptrdiff_t>(count),
            buffer_.begin() + static_cast<std::ptrdiff_t>(buffered_), buffer_.begin());
  std::copy(steps_.begin() + static_cast<std::ptrdiff_t>(count),
            steps_.begin() + static_cast<std::ptrdiff_t>(buffered_), steps_.begin());
  buffered_ -= count;
  // What now lies within the window is on the nominal grid.
  std::fill(steps_.begin(), steps_.begin() + static_cast<std::ptrdiff_t>(std::min(buffered_, window_)), kNaN);
  phase_ = Phase::kCollect;
}

StartupController::Outcome StartupController::advance(long& budget) noexcept {
  while (true) {
    switch (phase_) {
      case Phase::kCollect:
        if (buffered_ < window_) return Outcome::kBusy;
        begin_fit();
        break;
      case Phase::kFit:
        if (!fitter_.advance(budget)) return Outcome::kBusy;
        fit_ = fitter_.result();
        if (fit_.status == Status::kWarmup) {
          // Too few finite samples to fit anything: the window starts again (what came after it is kept).
          drop(window_);
          return Outcome::kDropped;
        }
        if (const Outcome outcome = begin_check(); outcome != Outcome::kBusy) return outcome;
        break;
      case Phase::kCheck: {
        // The fit's residual, segment by segment: where the model explains the data its rms is about the
        // same in every segment; a leading stretch the fit of the whole window cannot follow stands out
        // against the median segment.
        const std::size_t length = window_ / kSegments;
        while (budget > 0 && check_k_ < kSegments * length) {
          const double z = buffer_[check_k_] * radians_per_signal_unit_;
          const std::size_t j = check_k_ / length;
          if (std::isfinite(z)) {
            const double r = z - (check_x_(kAngle) + check_x_(kOffset));
            check_sum_[j] += r * r;
            ++check_count_[j];
          }
          check_x_ = propagator_.propagate(check_x_);
          ++check_k_;
          --budget;
        }
        if (check_k_ < kSegments * length) return Outcome::kBusy;
        std::array<double, kSegments> rms{};
        for (std::size_t j = 0; j < kSegments; ++j) {
          rms[j] = check_count_[j] > 0 && std::isfinite(check_sum_[j])
              ? std::sqrt(check_sum_[j] / static_cast<double>(check_count_[j]))
              : std::numeric_limits<double>::infinity();
        }
        std::array<double, kSegments> sorted = rms;
        std::nth_element(sorted.begin(), sorted.begin() + kSegments / 2, sorted.end());
        const double median = sorted[kSegments / 2];
        // Only the front half: a bad stretch later in the window is a later start-up's (or the filter's).
        std::size_t lead = 0;
        for (std::size_t j = 0; j < kSegments / 2; ++j) {
          if (rms[j] > config_.startup_check * median) lead = (j + 1) * length;
        }
        if (lead > 0) return decide(lead);
        // A front so far from the model that it pulls the whole fit off (every segment is then bad alike)
        // shows in a fit without it: the last three quarters alone fitted much better than the whole window.
        fitter_.begin(window().subspan(2 * length));
        phase_ = Phase::kTailFit;
        break;
      }
      case Phase::kTailFit: {
        if (!fitter_.advance(budget)) return Outcome::kBusy;
        const AdaptiveFit& tail = fitter_.result();
        const std::size_t quarter = 2 * (window_ / kSegments);
        return decide(tail.ok() && config_.startup_check * tail.robust_std < fit_.robust_std ? quarter : 0);
      }
      case Phase::kReplay:
      case Phase::kRun: return Outcome::kBusy;
      case Phase::kRefit:
        if (!fitter_.advance(budget)) return Outcome::kBusy;
        return finish_refit();
    }
  }
}

StartupController::Outcome StartupController::begin_check() noexcept {
  if (fit_.status == Status::kRankDeficient && std::isfinite(config_.startup_check)) {
    // No oscillation to identify w0 and xi from (a sensor that runs before the element swings, an element
    // at rest): not a start; the older half of the window is dropped and the start-up waits for a swing.
    // Samples that arrived while the fit was deferred beyond half a window are dropped too: the next fit is
    // of the newest window, so a run of failed starts does not queue one deferral after another.
    return decide(std::max(window_ / 2, buffered_ - window_));
  }
  if (!std::isfinite(config_.startup_check) || !fit_.ok() || window_ / kSegments < 2) return decide(0);
  check_x_ = fit_.x0;
  check_k_ = 0;
  check_sum_.fill(0.0);
  check_count_.fill(0);
  phase_ = Phase::kCheck;
  return Outcome::kBusy;
}

StartupController::Outcome StartupController::decide(std::size_t lead) noexcept {
  if (lead == 0) {
    phase_ = Phase::kReplay;
    clear_run();
    return Outcome::kStart;
  }
  skipped_ += static_cast<long>(lead);
  drop(lead);
  return Outcome::kDropped;
}

void StartupController::started() noexcept {
  buffered_ = 0;
  phase_ = Phase::kRun;
}

void StartupController::observe(Status status, double innovation) noexcept {
  // The run is counted during a refit too (as if the refit had been done at once), but a refit begins only
  // after the last one has finished.
  if (config_.reacquire_samples == 0 ||
      (phase_ != Phase::kRun && phase_ != Phase::kRefit && phase_ != Phase::kReplay))
    return;
  if (status == Status::kModelMismatch || status == Status::kOutlier) {
    ++mismatch_run_;
    if (std::isfinite(innovation)) mismatch_energy_ += innovation * innovation;
  } else if (status != Status::kGap) {
    clear_run();
  }
  if (phase_ != Phase::kRun || mismatch_run_ < config_.reacquire_samples || recent_count_ < recent_.size())
    return;
  // The recent window, oldest first, in the start-up buffer (free while the filter runs), and its refit.
  const std::size_t n = recent_.size();
  for (std::size_t i = 0; i < n; ++i) buffer_[i] = recent_[(recent_next_ + i) % n];
  refit_run_ = mismatch_run_;
  refit_energy_ = mismatch_energy_;
  refit_elapsed_ = 0;
  clear_run();
  fitter_.begin(window());
  phase_ = Phase::kRefit;
}

StartupController::Outcome StartupController::finish_refit() noexcept {
  phase_ = Phase::kRun;
  const AdaptiveFit& fit = fitter_.result();
  if (!fit.ok() || refit_run_ == 0) return Outcome::kBusy;
  // Only a fit that explains the recent data clearly better than the filter did (half the rms) is a new
  // start: a mismatch the fit shares (model error of the element itself) is not cured by starting again.
  const double filter_mean_square = refit_energy_ / static_cast<double>(refit_run_);
  if (!(4.0 * fit.robust_std * fit.robust_std < filter_mean_square)) return Outcome::kBusy;
  // The start-up runs again on the data since the mismatch began (what came before it is the old model's).
  ++reacquisitions_;
  const std::size_t n = recent_.size();
  const std::size_t keep = std::min(refit_run_ + refit_elapsed_, n);
  for (std::size_t i = 0; i < keep; ++i) buffer_[i] = recent_[(recent_next_ + n - keep + i) % n];
  std::fill(steps_.begin(), steps_.begin() + static_cast<std::ptrdiff_t>(keep), kNaN);
  buffered_ = keep;
  phase_ = Phase::kCollect;
  return Outcome::kRestart;
}

}  // namespace accelid::adaptive
