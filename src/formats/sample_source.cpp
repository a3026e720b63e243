#include "accelid/formats/sample_source.hpp"

#include <stdexcept>
#include <string_view>

namespace accelid {

SampleSource::SampleSource(std::istream& in, const std::string& name, TableFormat format,
                           const SignalColumns& columns, std::optional<double> dt, std::function<bool()> stop)
    : stop_(std::move(stop)) {
  if (format == TableFormat::kCsv) {
    try {
      csv_ = std::make_unique<SignalReader>(in, name, columns, dt);
    } catch (const std::invalid_argument& e) {
      if (dt || !columns.layout.no_header) throw;
      if (std::string_view(e.what()).find("--signal-col") != std::string_view::npos)
        throw std::invalid_argument(std::string(e.what()) + " (give --dt)");
      throw std::invalid_argument(
          name + ": a headerless one-column input (--no-header) holds the samples only: give --dt");
    }
    if (stop_) csv_->set_stop_check(stop_);  // a line cut by the stop is not a row
    return;
  }
  if (format == TableFormat::kF64 && !dt) {
    throw std::invalid_argument(name + ": a raw float64 input holds the samples only: give --dt");
  }
  try {
    binary_ = std::make_unique<BinarySignalReader>(in, name, binary_layout(format), dt);
  } catch (const std::invalid_argument&) {
    if (dt) throw;
    throw std::invalid_argument(name +
                                ": a one-column .npy input holds the samples only: give --dt "
                                "(or save an (N, 2) array of t, alpha)");
  }
}

bool SampleSource::next_binary(SignalSample& sample) {
  try {
    return binary_->next(sample);
  } catch (const BinaryFormatError&) {
    if (stopped()) return false;  // the stop cut the stream inside a row: that fragment is not a row
    throw;
  }
}

std::string SampleSource::layout_description() const {
  if (!csv_) return {};
  return std::string("fields separated by ") + delimiter_name(csv_->delimiter()) +
      (csv_->decimal_comma() ? ", decimal commas" : "");
}

std::size_t SampleSource::line() const noexcept {
  return csv_ ? csv_->line() : static_cast<std::size_t>(binary_->rows_read());
}

}  // namespace accelid
