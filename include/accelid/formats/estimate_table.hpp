// accelid/formats/estimate_table.hpp: the output table of the estimate pipeline (`accelid estimate`, Python's
// run_pipeline): its columns and its formats.
//
// Formats: csv, or f64 / npy holding the CSV header's columns in the same order as a row-major (N, columns)
// float64 table, status as its numeric code (types.hpp: 0 ok, 1 warmup, 2 gap, 3 outlier, 4 rank_deficient,
// 5 numerical_failure, 6 model_mismatch). "auto" picks by the file name: .npy is npy, .f64 is f64, anything
// else (and '-') is csv. Read back by read_estimate_csv / read_estimate_binary. The same formats are read as
// input (sample_source.hpp): csv (SignalReader: named columns, comments, CRLF); f64 (raw little-endian
// float64, one sample per value, t = i dt, dt required); npy (shape (N,): samples as f64; shape (N, 2): rows
// (t, alpha) with the CSV time rules).
#pragma once

#include <cstdio>
#include <istream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/estimate/registry.hpp"
#include "accelid/io/binary_signal.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/types.hpp"

namespace accelid {

enum class TableFormat { kCsv, kF64, kNpy };

/// csv | f64 | npy, or auto: by `path`'s extension. std::invalid_argument naming `flag` otherwise.
TableFormat parse_table_format(std::string_view text, const std::string& path, std::string_view flag);
BinaryLayout binary_layout(TableFormat format) noexcept;

/// The estimate table's header: t, alpha_p, alpha_c, alpha_s, alpha_p_std, nis, [omega0, omega0_std, xi, xi_std
/// when the estimator identifies them], [its extra outputs...], [accel, accel_std when `accel`], status.
std::vector<std::string> estimate_columns(const MethodOutputs& outputs, bool accel);

/// The layout (estimate_columns without accel) of `--method NAME` for the names a binary table's reader takes
/// for its columns (kalman, lsq, adaline, adaptive); empty for any other text.
std::vector<std::string> named_estimate_layout(std::string_view method);
/// The layout of those methods that has `count` columns when exactly one has it, else empty; `known` (may be
/// null) gets the column counts looked at, in that order, up to the second layout of that width
/// ("kalman 7, lsq 9, ...") for the message.
std::vector<std::string> estimate_layout_with(std::size_t count, std::string* known = nullptr);

/// Where the pipeline puts its rows: a file (EstimateTableWriter) or memory (Python).
class EstimateRowSink {
 public:
  virtual ~EstimateRowSink() = default;
  virtual void add(double value) = 0;
  virtual void add(Status status) = 0;
  virtual void end_row() = 0;
  /// The last row is written: everything goes out (the .npy header gets its row count). Called once.
  virtual void finish() = 0;
};

/// Writes the table to `out` (not owned) as csv, f64 or npy; the CSV header at construction.
/// std::invalid_argument for .npy with `follow` (an .npy file cannot be read before its end).
class EstimateTableWriter final : public EstimateRowSink {
 public:
  EstimateTableWriter(std::FILE* out, TableFormat format, bool follow,
                      const std::vector<std::string>& columns);
  void add(double value) override {
    if (csv_) {
      csv_->add(value);
    } else {
      binary_->add(value);
    }
  }
  /// The status word (CSV) or its numeric code (binary).
  void add(Status status) override;
  void end_row() override {
    if (csv_) {
      csv_->end_row();
    } else {
      binary_->end_row();
    }
  }
  void finish() override;

 private:
  std::unique_ptr<CsvWriter> csv_;
  std::unique_ptr<BinaryTableWriter> binary_;
};

/// A table of named float64 columns held in memory, column by column (status as its code).
struct EstimateTable {
  std::string source;
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;

  /// The column called `name`, or nullptr.
  const std::vector<double>* find(std::string_view name) const noexcept;
  std::size_t rows() const noexcept { return columns.empty() ? 0 : columns.front().size(); }
};

/// Reads the CSV output of `accelid estimate`. `t`, `alpha_p` and `status` are required (CsvError naming the
/// missing column and listing those present); every other numeric column is kept; an unknown status word is a
/// CsvError naming the line.
EstimateTable read_estimate_csv(std::istream& in, const std::string& source);
/// Reads a binary output of `estimate` (.npy or raw float64) whose columns are `names` (their count must be the
/// .npy's, and for raw data gives the row length); then the same requirements as the CSV, and every status
/// value must be an integer code 0..6 (BinaryFormatError naming the row otherwise: a wrong layout shows here).
EstimateTable read_estimate_binary(std::istream& in, const std::string& source, BinaryLayout layout,
                                   const std::vector<std::string>& names);

}  // namespace accelid
