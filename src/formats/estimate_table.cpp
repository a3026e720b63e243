#include "accelid/formats/estimate_table.hpp"

#include <cmath>
#include <stdexcept>

#include "accelid/io/csv_reader.hpp"

namespace accelid {
namespace {

bool ends_with(const std::string& text, std::string_view suffix) {
  return text.size() >= suffix.size() &&
      text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void require_columns(const EstimateTable& table) {
  for (const char* name : {"t", "alpha_p", "status"}) {
    if (table.find(name) != nullptr) continue;
    std::string known;
    for (const auto& n : table.names) known += (known.empty() ? "" : ", ") + n;
    throw CsvError(table.source, 1,
                   "no column named '" + std::string(name) + "' (columns: " + known +
                       "): not an output of `accelid estimate`");
  }
}

}  // namespace

BinaryLayout binary_layout(TableFormat format) noexcept {
  return format == TableFormat::kNpy ? BinaryLayout::kNpy : BinaryLayout::kRawF64;
}

TableFormat parse_table_format(std::string_view text, const std::string& path, std::string_view flag) {
  if (text == "csv") return TableFormat::kCsv;
  if (text == "f64") return TableFormat::kF64;
  if (text == "npy") return TableFormat::kNpy;
  if (text == "auto") {
    if (ends_with(path, ".npy")) return TableFormat::kNpy;
    if (ends_with(path, ".f64")) return TableFormat::kF64;
    return TableFormat::kCsv;
  }
  throw std::invalid_argument(std::string(flag) + " '" + std::string(text) + "': use auto, csv, f64 or npy");
}

std::vector<std::string> estimate_columns(const MethodOutputs& outputs, bool accel) {
  std::vector<std::string> columns{"t", "alpha_p", "alpha_c", "alpha_s", "alpha_p_std", "nis"};
  if (outputs.parameters) columns.insert(columns.end(), {"omega0", "omega0_std", "xi", "xi_std"});
  for (const std::string_view name : outputs.extra) columns.emplace_back(name);
  if (accel) columns.insert(columns.end(), {"accel", "accel_std"});
  columns.emplace_back("status");
  return columns;
}

namespace {
constexpr std::string_view kLayoutMethods[] = {"kalman", "lsq", "adaline", "adaptive"};
}  // namespace

std::vector<std::string> named_estimate_layout(std::string_view method) {
  for (const std::string_view m : kLayoutMethods)
    if (method == m) return estimate_columns(method_outputs(parse_method(m)), /*accel=*/false);
  return {};
}

std::vector<std::string> estimate_layout_with(std::size_t count, std::string* known) {
  std::vector<std::string> match;
  for (const std::string_view m : kLayoutMethods) {
    const auto layout = named_estimate_layout(m);
    if (known != nullptr)
      *known +=
          std::string(known->empty() ? "" : ", ") + std::string(m) + " " + std::to_string(layout.size());
    if (layout.size() == count && (match.empty() || match == layout)) {
      match = layout;
    } else if (layout.size() == count) {
      return {};  // two layouts of this width: the names cannot be told
    }
  }
  return match;
}

EstimateTableWriter::EstimateTableWriter(std::FILE* out, TableFormat format, bool follow,
                                         const std::vector<std::string>& columns) {
  if (format == TableFormat::kCsv) {
    csv_ = std::make_unique<CsvWriter>(out, follow);
    csv_->write_header(columns);
    return;
  }
  if (format == TableFormat::kNpy && follow) {
    throw std::invalid_argument(
        "--follow with .npy output: an .npy file cannot be read before its end (its header "
        "holds the row count); use --output-format f64 or csv for live streams");
  }
  binary_ = std::make_unique<BinaryTableWriter>(out, binary_layout(format), columns.size(), follow);
}

void EstimateTableWriter::add(Status status) {
  if (csv_) {
    csv_->add(to_string(status));
  } else {
    binary_->add(static_cast<double>(static_cast<int>(status)));
  }
}

void EstimateTableWriter::finish() {
  if (csv_) {
    csv_->flush();
  } else {
    binary_->finish();
  }
}

const std::vector<double>* EstimateTable::find(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return &columns[i];
  return nullptr;
}

EstimateTable read_estimate_csv(std::istream& in, const std::string& source) {
  CsvReader reader(in, source);
  EstimateTable table;
  table.source = source;
  const int status_index = reader.find_column("status");
  std::vector<int> numeric;
  for (std::size_t i = 0; i < reader.header().size(); ++i) {
    if (static_cast<int>(i) == status_index) continue;
    numeric.push_back(static_cast<int>(i));
    table.names.push_back(reader.header()[i]);
  }
  if (status_index >= 0) table.names.emplace_back("status");
  table.columns.resize(table.names.size());
  require_columns(table);
  reader.select(numeric);
  reader.select_text(status_index);
  while (reader.read_row()) {
    for (std::size_t k = 0; k < numeric.size(); ++k) table.columns[k].push_back(reader.value(k));
    const int code = status_code(reader.text());
    if (code < 0) {
      throw CsvError(source, reader.line(),
                     "column 'status': '" + reader.text() +
                         "' is not a status word (ok, "
                         "warmup, gap, outlier, rank_deficient, numerical_failure, model_mismatch)");
    }
    table.columns.back().push_back(static_cast<double>(code));
  }
  if (table.rows() == 0) throw CsvError(source, reader.line(), "no data rows after the header");
  return table;
}

EstimateTable read_estimate_binary(std::istream& in, const std::string& source, BinaryLayout layout,
                                   const std::vector<std::string>& names) {
  if (names.empty()) throw std::invalid_argument("read_estimate_binary: no column names");
  BinaryTableReader reader(in, source, layout, names.size());
  if (reader.columns() != names.size()) {
    throw BinaryFormatError(source, 0,
                            "the file has " + std::to_string(reader.columns()) + " columns, but " +
                                std::to_string(names.size()) + " column names were given");
  }
  EstimateTable table;
  table.source = source;
  table.names = names;
  table.columns.resize(names.size());
  require_columns(table);
  std::size_t status_index = 0;
  while (names[status_index] != "status") ++status_index;
  std::vector<double> row(names.size());
  while (true) {
    const std::uint64_t offset = reader.offset();
    if (!reader.read_row(row)) break;
    const double s = row[status_index];
    if (!(s >= 0.0 && s < kStatusCodeCount && s == std::floor(s))) {
      throw BinaryFormatError(source, offset,
                              "row " + std::to_string(reader.rows_read()) + ": status " + format_number(s) +
                                  " is not a status code 0..6 (wrong column layout? "
                                  "give the columns in the order the file has them)");
    }
    for (std::size_t k = 0; k < row.size(); ++k) table.columns[k].push_back(row[k]);
  }
  if (table.rows() == 0) throw BinaryFormatError(source, reader.offset(), "no rows");
  return table;
}

}  // namespace accelid
