#include "accelid/io/sample_clock.hpp"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace accelid {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The longest run of missing samples predicted through (1e7 samples: 11.6 days at 10 Hz). A longer jump is
// almost surely a wrong time stamp, and predicting through it would take unbounded time.
constexpr double kMaxMissingSamples = 1e7;
// The nominal dt estimated from jittered stamps is the first step itself when the two agree this closely: the
// stamps of a regular grid written in decimals differ from it by rounding only.
constexpr double kRegularGridAgreement = 1e-9;

// A time stamp as it is most likely written in the file (the shortest text that reads back exactly: 0.1,
// not 0.10000000000000001), so the message can be matched against the line.
std::string format_time(double t) {
  char text[32];
  return std::string(text, std::to_chars(text, text + sizeof text, t).ptr);
}

// A derived quantity (a step, a dt, a count): 6 significant digits say what is wrong.
std::string format_short(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

// The nominal dt from the telescoped mean of n intervals whose std is `std`: the value with the fewest significant
// digits (1 to 4: a logger's nominal rate, 10 Hz, 100 Hz, 1 kHz ...) within 3 std of the mean, else the mean.
double simplest_within(double mean, double std) {
  if (!(std > 0.0)) return mean;
  const double magnitude = std::pow(10.0, std::floor(std::log10(mean)));
  for (int digits = 1; digits <= 4; ++digits) {
    const double unit = magnitude / std::pow(10.0, digits - 1);
    const double candidate = std::round(mean / unit) * unit;
    if (std::abs(candidate - mean) <= 3.0 * std) return candidate;
  }
  return mean;
}

}  // namespace

double TimeJitterStats::rms() const noexcept {
  return steps > 0 ? std::sqrt(sum_squares / static_cast<double>(steps)) : 0.0;
}

SampleClock::SampleClock(std::optional<double> dt, double jitter)
    : dt_(dt),
      dt_given_(dt.has_value()),
      settled_(dt.has_value()),
      grid_dt_(dt.value_or(kNaN)),
      step_(kNaN),
      first_step_(kNaN) {
  if (dt_ && !(*dt_ > 0.0 && std::isfinite(*dt_))) {
    throw std::invalid_argument("dt = " + format_short(*dt_) + " is out of range: must be > 0 s");
  }
  set_jitter(jitter);
}

void SampleClock::set_jitter(double jitter) {
  assert(!previous_t_ && "SampleClock::set_jitter: the tolerance is set before the first time stamp");
  if (!(jitter >= 0.0 && jitter < 0.5)) {
    throw std::invalid_argument("time_jitter = " + format_short(jitter) +
                                " is out of range: must be >= 0 and < 0.5 (a fraction of dt; 0 = strict)");
  }
  jitter_ = jitter;
}

std::optional<std::size_t> SampleClock::reject(std::string problem) {
  problem_ = std::move(problem);
  return std::nullopt;
}

std::optional<std::size_t> SampleClock::advance(double t) {
  if (!std::isfinite(t)) return reject("time is missing or not finite");
  std::size_t missing_before = 0;
  if (previous_t_) {
    const double step = t - *previous_t_;
    if (!(step > 0.0)) {
      return reject("time " + format_time(t) + (step == 0.0 ? " repeats" : " goes backwards") +
                    " (previous row: " + format_time(*previous_t_) + "); time must increase");
    }
    const bool first_step = std::isnan(grid_dt_);
    const double h = first_step ? step : grid_dt_;
    const double ratio = step / h;
    const double whole = std::round(ratio);
    const double tolerance = jitter_ > 0.0 ? std::max(jitter_, kStrictTimeTolerance * whole)
                                           : kStrictTimeTolerance * std::max(1.0, whole);
    const double deviation = std::abs(ratio - whole);
    if (whole < 1.0 || deviation > tolerance) {
      // Name where h came from: the dt given (while the stamps agree with it), the first step, or the stamps.
      std::string source;
      if (dt_given_ && h == *dt_) {
        source = "the dt given";
      } else if (dt_given_) {
        source = "the interval followed from the time stamps (the dt given: " + format_short(*dt_) + " s)";
      } else {
        source = stats_.steps > 1 && jitter_ > 0.0 ? "the interval followed from the time stamps"
                                                   : "the first time step";
      }
      std::string what = " s is not a whole multiple of dt = " + format_short(h) + " s, " + source;
      if (jitter_ > 0.0) what += ", to within --time-jitter " + format_short(jitter_) + " of it";
      what += dt_given_ ? " (resample the record, or check dt)" : " (resample the record, or give --dt)";
      return reject("irregular sampling: time step " + format_short(step) + what);
    }
    if (whole - 1.0 > kMaxMissingSamples) {
      return reject("time jumps by " + format_short(step) + " s, " + format_short(whole - 1.0) +
                    " missing samples (more than 1e7): check the time column");
    }
    missing_before = static_cast<std::size_t>(whole) - 1;
    step_ = step;
    ++stats_.steps;
    stats_.max_deviation = std::max(stats_.max_deviation, deviation);
    stats_.sum_squares += deviation * deviation;
    if (deviation > kStrictTimeTolerance * std::max(1.0, whole)) ++stats_.beyond_strict;
    grid_index_ += whole;
    if (first_step) {
      first_step_ = step;
      grid_dt_ = step;
      if (!dt_) dt_ = step;
      if (jitter_ == 0.0) settled_ = true;
    }
  } else {
    first_t_ = t;
  }
  previous_t_ = t;
  follow(t);
  return missing_before;
}

void SampleClock::follow(double t) {
  // The ring holds the stamps before this one; h spans from the oldest to this one.
  if (jitter_ > 0.0 && ring_size_ > 0) {
    const std::size_t oldest = ring_size_ < kClockWindow ? 0 : ring_next_;
    grid_dt_ = (t - ring_t_[oldest]) / (grid_index_ - ring_n_[oldest]);
    if (!settled_) {
      // Without a given dt, the nominal one is the mean interval since the first stamp (errors telescope: its
      // std is the steps' rms deviation / n), as the simplest value it cannot be told from.
      const double mean = (t - first_t_) / grid_index_;
      dt_ = std::abs(mean / first_step_ - 1.0) <= kRegularGridAgreement
          ? first_step_
          : simplest_within(mean, stats_.rms() * mean / grid_index_);
      if (stats_.steps >= kClockWindow) settled_ = true;
    }
  }
  if (settled_ && dt_ && stats_.steps > 0) {
    stats_.max_drift = std::max(stats_.max_drift, std::abs(grid_dt_ / *dt_ - 1.0));
  }
  ring_t_[ring_next_] = t;
  ring_n_[ring_next_] = grid_index_;
  ring_next_ = (ring_next_ + 1) % kClockWindow;
  ring_size_ = std::min(ring_size_ + 1, kClockWindow);
}

}  // namespace accelid
