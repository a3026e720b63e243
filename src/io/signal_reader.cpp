#include "accelid/io/signal_reader.hpp"

#include <cmath>
#include <limits>
#include <sstream>

namespace accelid {
namespace {

constexpr double kJitterTolerance = 1e-3;  // relative to dt: clock jitter we accept as regular sampling
// The longest run of missing samples predicted through (1e7 samples: 11.6 days at 10 Hz). A longer jump is
// almost surely a wrong time stamp, and predicting through it would take unbounded time.
constexpr double kMaxMissingSamples = 1e7;

std::string format_time(double t) {
  std::ostringstream out;
  out.precision(17);
  out << t;
  return out.str();
}

}  // namespace

SignalReader::SignalReader(std::istream& in, std::string source, const SignalColumns& columns,
                           std::optional<double> dt)
    : csv_(in, std::move(source)), dt_(dt) {
  if (dt_ && !(*dt_ > 0.0 && std::isfinite(*dt_))) {
    throw std::invalid_argument("dt = " + format_time(*dt_) + " is out of range: must be > 0 s");
  }
  std::vector<int> selected{csv_.require_column(columns.time), csv_.require_column(columns.signal)};
  for (std::size_t i = 0; i < 3; ++i) {
    if (columns.reference[i].empty()) continue;
    const int index = columns.references_required ? csv_.require_column(columns.reference[i])
                                                  : csv_.find_column(columns.reference[i]);
    if (index < 0) continue;
    reference_slot_[i] = static_cast<int>(selected.size());
    selected.push_back(index);
  }
  csv_.select(selected);
}

bool SignalReader::next(SignalSample& sample) {
  if (!csv_.read_row()) return false;
  sample.line = csv_.line();
  sample.t = csv_.value(0);
  sample.alpha = csv_.value(1);
  for (std::size_t i = 0; i < 3; ++i) {
    sample.reference[i] = reference_slot_[i] >= 0 ? csv_.value(static_cast<std::size_t>(reference_slot_[i]))
                                                 : std::numeric_limits<double>::quiet_NaN();
  }
  if (!std::isfinite(sample.alpha)) sample.alpha = std::numeric_limits<double>::quiet_NaN();
  if (!std::isfinite(sample.t)) throw CsvError(csv_.source(), sample.line, "time is missing or not finite");
  sample.missing_before = 0;
  if (previous_t_) {
    const double step = sample.t - *previous_t_;
    if (!(step > 0.0)) {
      throw CsvError(csv_.source(), sample.line,
                     "time " + format_time(sample.t) + (step == 0.0 ? " repeats" : " goes backwards") +
                         " (previous row: " + format_time(*previous_t_) + "); time must increase");
    }
    if (!dt_) dt_ = step;
    const double ratio = step / *dt_;
    const double whole = std::round(ratio);
    if (whole < 1.0 || std::abs(ratio - whole) > kJitterTolerance * std::max(1.0, whole)) {
      throw CsvError(csv_.source(), sample.line,
                     "irregular sampling: time step " + format_time(step) + " s is not a whole multiple of dt = " +
                         format_time(*dt_) + " s (resample the record, or give --dt)");
    }
    if (whole - 1.0 > kMaxMissingSamples) {
      throw CsvError(csv_.source(), sample.line,
                     "time jumps by " + format_time(step) + " s, " + format_time(whole - 1.0) +
                         " missing samples (more than 1e7): check the time column");
    }
    sample.missing_before = static_cast<std::size_t>(whole) - 1;
  }
  previous_t_ = sample.t;
  return true;
}

}  // namespace accelid
