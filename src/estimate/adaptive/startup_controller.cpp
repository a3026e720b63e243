#include "accelid/estimate/adaptive/startup_controller.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace accelid::adaptive {

StartupController::StartupController(const OscillatorParameters& first_guess, const Config& config)
    : config_(config),
      radians_per_signal_unit_(radians_per_unit(first_guess.units)),
      // Sub-steps sized for the fastest w0 the start-up search may find.
      propagator_(first_guess.equilibrium, first_guess.dt,
                  substeps_for(first_guess.omega0 * std::max(1.0, config.fit.search_max_ratio),
                               first_guess.dt, config.max_substep_phase)),
      fitter_(first_guess, config.fit, config.window),
      buffer_(config.window, kNaN),
      recent_(config.window, kNaN) {
  reset();
}

void StartupController::reset() noexcept {
  buffered_ = 0;
  fit_ = AdaptiveFit{};
  fit_.status = Status::kWarmup;
  recent_next_ = recent_count_ = 0;
  clear_run();
  skipped_ = 0;
  reacquisitions_ = 0;
}

void StartupController::remember(double alpha) noexcept {
  recent_[recent_next_] = alpha;
  recent_next_ = (recent_next_ + 1) % recent_.size();
  recent_count_ = std::min(recent_count_ + 1, recent_.size());
}

bool StartupController::collect(double alpha) noexcept {
  buffer_[buffered_++] = alpha;
  return buffered_ == buffer_.size();
}

const AdaptiveFit& StartupController::fit_window(std::span<const double> samples) noexcept {
  fit_ = fitter_.fit(samples.first(std::min(samples.size(), buffer_.size())));
  return fit_;
}

StartupController::Outcome StartupController::check_window() noexcept {
  const std::span<const double> window(buffer_);
  if (fit_window(window).status == Status::kWarmup) {
    buffered_ = 0;
    return Outcome::kRefill;
  }
  std::size_t lead = unexplained_lead(window, fit_);
  if (fit_.status == Status::kRankDeficient && std::isfinite(config_.startup_check)) {
    // No oscillation to identify w0 and xi from (a sensor that runs before the element swings, an element
    // at rest): not a start; the older half of the window is dropped and the start-up waits for a swing.
    lead = buffer_.size() / 2;
  }
  if (lead == 0) return Outcome::kStart;
  std::copy(buffer_.begin() + static_cast<std::ptrdiff_t>(lead), buffer_.end(), buffer_.begin());
  buffered_ = buffer_.size() - lead;
  skipped_ += static_cast<long>(lead);
  return Outcome::kDropped;
}

std::size_t StartupController::unexplained_lead(std::span<const double> window,
                                                const AdaptiveFit& fit) noexcept {
  // The fit's residual, segment by segment: where the model explains the data its rms is about the same in
  // every segment; a leading stretch the fit of the whole window cannot follow stands out against the
  // median segment.
  constexpr std::size_t kSegments = 8;
  if (!std::isfinite(config_.startup_check) || !fit.ok()) return 0;
  const std::size_t length = window.size() / kSegments;
  if (length < 2) return 0;
  std::array<double, kSegments> rms{};
  State x = fit.x0;
  for (std::size_t j = 0; j < kSegments; ++j) {
    double sum = 0.0;
    long count = 0;
    for (std::size_t k = j * length; k < (j + 1) * length; ++k) {
      const double z = window[k] * radians_per_signal_unit_;
      if (std::isfinite(z)) {
        const double r = z - (x(kAngle) + x(kOffset));
        sum += r * r;
        ++count;
      }
      x = propagator_.propagate(x);
    }
    rms[j] = count > 0 && std::isfinite(sum) ? std::sqrt(sum / static_cast<double>(count))
                                             : std::numeric_limits<double>::infinity();
  }
  std::array<double, kSegments> sorted = rms;
  std::nth_element(sorted.begin(), sorted.begin() + kSegments / 2, sorted.end());
  const double median = sorted[kSegments / 2];
  // Only the front half: a bad stretch later in the window is a later start-up's (or the filter's) business.
  std::size_t lead = 0;
  for (std::size_t j = 0; j < kSegments / 2; ++j) {
    if (rms[j] > config_.startup_check * median) lead = (j + 1) * length;
  }
  if (lead > 0) return lead;
  // A front so far from the model that it pulls the whole fit off (every segment is then bad alike) shows
  // in a fit without it: the last three quarters alone fitted much better than the whole window.
  const std::size_t quarter = 2 * length;
  const AdaptiveFit tail = fitter_.fit(window.subspan(quarter));
  if (tail.ok() && config_.startup_check * tail.robust_std < fit.robust_std) return quarter;
  return 0;
}

bool StartupController::observe(Status status, double innovation) noexcept {
  if (config_.reacquire_samples == 0) return false;
  if (status == Status::kModelMismatch || status == Status::kOutlier) {
    ++mismatch_run_;
    if (std::isfinite(innovation)) mismatch_energy_ += innovation * innovation;
  } else if (status != Status::kGap) {
    clear_run();
  }
  return mismatch_run_ >= config_.reacquire_samples && recent_count_ == recent_.size();
}

bool StartupController::reacquire() noexcept {
  // The recent window, oldest first, in the start-up buffer (free while the filter runs).
  const std::size_t n = recent_.size();
  for (std::size_t i = 0; i < n; ++i) buffer_[i] = recent_[(recent_next_ + i) % n];
  const AdaptiveFit fit = fitter_.fit(std::span<const double>(buffer_));
  const std::size_t run = mismatch_run_;
  const double filter_mean_square = run > 0 ? mismatch_energy_ / static_cast<double>(run) : 0.0;
  clear_run();
  if (!fit.ok() || run == 0) return false;
  // Only a fit that explains the recent data clearly better than the filter did (half the rms) is a new
  // start: a mismatch the fit shares (model error of the element itself) is not cured by starting again.
  if (!(4.0 * fit.robust_std * fit.robust_std < filter_mean_square)) return false;
  // The start-up runs again on the data since the mismatch began (what came before it is the old model's).
  ++reacquisitions_;
  const std::size_t keep = std::min(run, n);
  std::copy(buffer_.end() - static_cast<std::ptrdiff_t>(keep), buffer_.end(), buffer_.begin());
  buffered_ = keep;
  return true;
}

}  // namespace accelid::adaptive
