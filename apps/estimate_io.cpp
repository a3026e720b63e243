#include "estimate_io.hpp"

#include <stdexcept>

#include "input_stream.hpp"

namespace accelid::cli {
namespace {

bool ends_with(const std::string& text, std::string_view suffix) {
  return text.size() >= suffix.size() &&
      text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

BinaryLayout layout_of(TableFormat format) {
  return format == TableFormat::kNpy ? BinaryLayout::kNpy : BinaryLayout::kRawF64;
}

}  // namespace

TableFormat parse_table_format(std::string_view text, const std::string& path, std::string_view flag) {
  if (text == "csv") return TableFormat::kCsv;
  if (text == "f64") return TableFormat::kF64;
  if (text == "npy") return TableFormat::kNpy;
  if (text == "auto") {
    if (ends_with(path, ".npy")) return TableFormat::kNpy;
    if (ends_with(path, ".f64")) return TableFormat::kF64;
    return TableFormat::kCsv;
  }
  throw CliError(kExitUsage, std::string(flag) + " '" + std::string(text) + "': use auto, csv, f64 or npy");
}

SampleSource::SampleSource(InputFile& file, TableFormat format, const SignalColumns& columns,
                           std::optional<double> dt) {
  if (format == TableFormat::kCsv) {
    try {
      csv_ = std::make_unique<SignalReader>(file.stream(), file.name(), columns, dt);
    } catch (const std::invalid_argument& e) {
      if (dt || !columns.layout.no_header) throw;
      if (std::string_view(e.what()).find("--signal-col") != std::string_view::npos)
        throw CliError(kExitUsage, std::string(e.what()) + " (give --dt)");
      throw CliError(
          kExitUsage,
          file.name() + ": a headerless one-column input (--no-header) holds the samples only: give --dt");
    }
    csv_->set_stop_check([] { return interrupted(); });  // a line cut by SIGINT is not a row
    return;
  }
  if (format == TableFormat::kF64 && !dt) {
    throw CliError(kExitUsage, file.name() + ": a raw float64 input holds the samples only: give --dt");
  }
  try {
    binary_ = std::make_unique<BinarySignalReader>(file.stream(), file.name(), layout_of(format), dt);
  } catch (const std::invalid_argument&) {
    if (dt) throw;
    throw CliError(kExitUsage,
                   file.name() +
                       ": a one-column .npy input holds the samples only: give --dt "
                       "(or save an (N, 2) array of t, alpha)");
  }
}

bool SampleSource::next_binary(SignalSample& sample) {
  try {
    return binary_->next(sample);
  } catch (const BinaryFormatError&) {
    if (interrupted()) return false;  // SIGINT cut the stream inside a row: that fragment is not a row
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

EstimateSink::EstimateSink(const std::string& path, TableFormat format, bool follow,
                           const std::vector<std::string>& columns)
    : file_(open_output(path, /*in_place=*/follow)) {
  if (format == TableFormat::kCsv) {
    csv_ = std::make_unique<CsvWriter>(file_.get(), follow);
    csv_->write_header(columns);
    return;
  }
  if (format == TableFormat::kNpy && follow) {
    throw CliError(kExitUsage,
                   "--follow with .npy output: an .npy file cannot be read before its end (its header "
                   "holds the row count); use --output-format f64 or csv for live streams");
  }
  binary_ = std::make_unique<BinaryTableWriter>(file_.get(), layout_of(format), columns.size(), follow);
}

EstimateSink& EstimateSink::add(Status status) {
  if (csv_) {
    csv_->add(to_string(status));
  } else {
    binary_->add(static_cast<double>(static_cast<int>(status)));
  }
  return *this;
}

void EstimateSink::flush() {
  if (csv_) {
    csv_->flush();
  } else {
    binary_->finish();
  }
  file_.commit();
}

}  // namespace accelid::cli
