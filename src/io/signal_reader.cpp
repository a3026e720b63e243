#include "accelid/io/signal_reader.hpp"

#include <cmath>
#include <limits>

namespace accelid {

SignalReader::SignalReader(std::istream& in, std::string source, const SignalColumns& columns,
                           std::optional<double> dt)
    : csv_(in, std::move(source)), clock_(dt) {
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
  const std::optional<std::size_t> missing = clock_.advance(sample.t);
  if (!missing) throw CsvError(csv_.source(), sample.line, clock_.problem());
  sample.missing_before = *missing;
  sample.step = clock_.step();
  return true;
}

}  // namespace accelid
