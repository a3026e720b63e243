#include "accelid/io/signal_reader.hpp"

#include <cmath>
#include <limits>

namespace accelid {

SignalReader::SignalReader(std::istream& in, std::string source, const SignalColumns& columns,
                           std::optional<double> dt)
    : csv_(in, std::move(source), columns.layout), clock_(dt) {
  std::vector<int> selected;
  const SignalColumns defaults;
  const bool time_chosen = columns.time != defaults.time, signal_chosen = columns.signal != defaults.signal;
  const std::size_t fields = csv_.header().size();
  if (!columns.layout.no_header) {
    try {
      selected = {csv_.require_column(columns.time), csv_.require_column(columns.signal)};
    } catch (const CsvError& e) {
      throw CsvError(
          csv_.source(), e.line(),
          e.problem() + "; choose the columns with --time-col and --signal-col (names, or 1-based numbers)");
    }
  } else if (signal_chosen) {
    // Columns by number (or "1", "2", ... by name): the signal, and t or the dt grid.
    selected = {csv_.require_column(columns.signal)};
    if (time_chosen) {
      selected.insert(selected.begin(), csv_.require_column(columns.time));
      if (selected[0] == selected[1])
        throw CsvError(csv_.source(), csv_.line(), "--time-col and --signal-col name the same column");
    } else {
      signal_slot_ = 0;
      if (!dt) {
        throw std::invalid_argument(csv_.source() +
                                    ": a signal column without a time column (--signal-col without "
                                    "--time-col) is on the dt grid: dt must be given");
      }
    }
  } else if (time_chosen) {
    throw CsvError(csv_.source(), csv_.line(),
                   "--time-col without --signal-col: give the signal's column number too (--signal-col M)");
  } else {
    // Columns by position: the signal alone (its time is the grid's), or t, signal.
    if (fields > 2) {
      throw CsvError(csv_.source(), csv_.line(),
                     "a headerless input has one column (the signal) or two (t, signal); this line has " +
                         std::to_string(fields) + " fields (separated by " +
                         delimiter_name(csv_.delimiter()) +
                         "): choose the columns with --time-col N --signal-col M (1-based numbers; "
                         "--signal-col alone puts the signal on the --dt grid)");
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
