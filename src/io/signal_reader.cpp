#include "accelid/io/signal_reader.hpp"

#include <cmath>
#include <limits>

namespace accelid {

SignalReader::SignalReader(std::istream& in, std::string source, const SignalColumns& columns,
                           std::optional<double> dt)
    : csv_(in, std::move(source), columns.layout), clock_(dt) {
  std::vector<int> selected;
  if (!columns.layout.no_header) {
    selected = {csv_.require_column(columns.time), csv_.require_column(columns.signal)};
  } else {
    // Columns by position: the signal alone (its time is the grid's), or t, signal.
    const std::size_t fields = csv_.header().size();
    if (fields > 2) {
      throw CsvError(csv_.source(), csv_.line(),
                     "a headerless input has one column (the signal) or two (t, signal); this line has " +
                         std::to_string(fields) + " fields");
    }
    selected = fields == 1 ? std::vector<int>{0} : std::vector<int>{0, 1};
    signal_slot_ = fields == 1 ? 0 : 1;
    if (fields == 1 && !dt) {
      throw std::invalid_argument(csv_.source() +
                                  ": a headerless one-column input holds the samples only: dt must be given");
    }
  }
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
  sample.t = signal_slot_ > 0 ? csv_.value(0) : rows_ * *clock_.dt();
  rows_ += 1.0;
  sample.alpha = csv_.value(static_cast<std::size_t>(signal_slot_));
  for (std::size_t i = 0; i < 3; ++i) {
    sample.reference[i] = reference_slot_[i] >= 0 ? csv_.value(static_cast<std::size_t>(reference_slot_[i]))
                                                  : std::numeric_limits<double>::quiet_NaN();
  }
  if (!std::isfinite(sample.alpha)) sample.alpha = std::numeric_limits<double>::quiet_NaN();
  const std::optional<std::size_t> missing = clock_.advance(sample.t);
  if (!missing) throw CsvError(csv_.source(), sample.line, clock_.problem());
  sample.missing_before = *missing;
  sample.step = clock_.step();
  return true;
}

}  // namespace accelid
