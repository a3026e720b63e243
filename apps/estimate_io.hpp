// apps/estimate_io.hpp: the input and output formats of `accelid estimate` (CSV, raw float64, .npy).
//
// Input (--input-format): csv (SignalReader: named columns, comments, CRLF); f64 (raw little-endian float64,
// one sample per value, t = i dt, --dt required); npy (shape (N,): samples as f64; shape (N, 2): rows (t,
// alpha) with the CSV time rules). Output (--output-format): csv, or f64 / npy holding the CSV header's columns
// in the same order as a row-major (N, columns) float64 table, status as its numeric code (types.hpp: 0 ok,
// 1 warmup, 2 gap, 3 outlier, 4 rank_deficient, 5 numerical_failure, 6 model_mismatch). "auto" picks by the file name: .npy is
// npy, .f64 is f64, anything else (and '-') is csv.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/io/binary_signal.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/io/signal_reader.hpp"
#include "accelid/types.hpp"
#include "cli_common.hpp"

namespace accelid::cli {

class InputFile;

enum class TableFormat { kCsv, kF64, kNpy };

/// csv | f64 | npy, or auto: by `path`'s extension. CliError (kExitUsage, naming `flag`) otherwise.
TableFormat parse_table_format(std::string_view text, const std::string& path, std::string_view flag);

/// The samples of the input, whatever its format; the same calls as SignalReader.
class SampleSource {
 public:
  SampleSource(InputFile& file, TableFormat format, const SignalColumns& columns, std::optional<double> dt);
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

 private:
  bool next_binary(SignalSample& sample);

  std::unique_ptr<SignalReader> csv_;
  std::unique_ptr<BinarySignalReader> binary_;
};

/// The rows of the output, whatever its format; the same calls as CsvWriter plus add(Status).
class EstimateSink {
 public:
  /// Opens `path` ('-' = stdout) and writes the header (CSV) or prepares the table of `columns.size()` values.
  EstimateSink(const std::string& path, TableFormat format, bool follow,
               const std::vector<std::string>& columns);

  EstimateSink& add(double value) {
    if (csv_) {
      csv_->add(value);
    } else {
      binary_->add(value);
    }
    return *this;
  }
  /// The status word (CSV) or its numeric code (binary).
  EstimateSink& add(Status status);
  void end_row() {
    if (csv_) {
      csv_->end_row();
    } else {
      binary_->end_row();
    }
  }
  /// Writes everything out (the .npy header gets its row count) and puts the file in place (output_file.hpp).
  /// Call once at the end; without it the output is discarded.
  void flush();

 private:
  OutputFile file_;
  std::unique_ptr<CsvWriter> csv_;
  std::unique_ptr<BinaryTableWriter> binary_;
};

}  // namespace accelid::cli
