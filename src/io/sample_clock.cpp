#include "accelid/io/sample_clock.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace accelid {
namespace {

// One set of rules and messages for every input format (SignalReader for CSV, the binary reader).
constexpr double kJitterTolerance = 1e-3;  // relative to dt: clock jitter we accept as regular sampling
// The longest run of missing samples predicted through (1e7 samples: 11.6 days at 10 Hz). A longer jump is
// almost surely a wrong time stamp, and predicting through it would take unbounded time.
constexpr double kMaxMissingSamples = 1e7;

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

}  // namespace

SampleClock::SampleClock(std::optional<double> dt) : dt_(dt), dt_given_(dt.has_value()) {
  if (dt_ && !(*dt_ > 0.0 && std::isfinite(*dt_))) {
    throw std::invalid_argument("dt = " + format_short(*dt_) + " is out of range: must be > 0 s");
  }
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
    const double dt = dt_.value_or(step);
    const double ratio = step / dt;
    const double whole = std::round(ratio);
    if (whole < 1.0 || std::abs(ratio - whole) > kJitterTolerance * std::max(1.0, whole)) {
      return reject("irregular sampling: time step " + format_short(step) +
                    " s is not a whole multiple of dt = " + format_short(dt) +
                    (dt_given_ ? " s, the dt given (resample the record, or check dt)"
                               : " s, the first time step (resample the record, or give --dt)"));
    }
    if (whole - 1.0 > kMaxMissingSamples) {
      return reject("time jumps by " + format_short(step) + " s, " + format_short(whole - 1.0) +
                    " missing samples (more than 1e7): check the time column");
    }
    dt_ = dt;
    missing_before = static_cast<std::size_t>(whole) - 1;
  }
  previous_t_ = t;
  return missing_before;
}

}  // namespace accelid
