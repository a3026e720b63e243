// accelid/formats/sample_source.hpp: the samples of a record, whatever its format (estimate_table.hpp's
// TableFormat): a CSV through SignalReader, raw float64 or .npy through BinarySignalReader, with one interface.
#pragma once

#include <functional>
#include <istream>
#include <memory>
#include <optional>
#include <string>

#include "accelid/formats/estimate_table.hpp"
#include "accelid/io/binary_signal.hpp"
#include "accelid/io/signal_reader.hpp"

namespace accelid {

class SampleSource {
 public:
  /// Reads `in` (named `name` in messages). `stop` (may be empty) is asked before each read: true ends the
  /// input, and a line or binary row cut by the stop is not a row. std::invalid_argument for input that needs
  /// a dt that is not given (naming --dt).
  SampleSource(std::istream& in, const std::string& name, TableFormat format, const SignalColumns& columns,
               std::optional<double> dt, std::function<bool()> stop = {});
  bool next(SignalSample& sample) { return csv_ ? csv_->next(sample) : next_binary(sample); }
  std::optional<double> dt() const noexcept { return csv_ ? csv_->dt() : binary_->dt(); }
  /// The time-grid rules (sample_clock.hpp): the --time-jitter tolerance, settled(), the jitter statistics.
  SampleClock& clock() noexcept { return csv_ ? csv_->clock() : binary_->clock(); }
  const SampleClock& clock() const noexcept { return csv_ ? csv_->clock() : binary_->clock(); }
  const std::string& source() const noexcept { return csv_ ? csv_->source() : binary_->source(); }
  /// Line (CSV) or row (binary) of the last sample.
  std::size_t line() const noexcept;
  /// CSV only: how the fields were read ("fields separated by tab, decimal commas"); "" for binary input.
  std::string layout_description() const;
  /// CSV only: the last line had no line end.
  bool last_line_unterminated() const noexcept { return csv_ && csv_->last_line_unterminated(); }
  /// The stop check said stop.
  bool stopped() const { return stop_ && stop_(); }

 private:
  bool next_binary(SignalSample& sample);

  std::function<bool()> stop_;
  std::unique_ptr<SignalReader> csv_;
  std::unique_ptr<BinarySignalReader> binary_;
};

}  // namespace accelid
