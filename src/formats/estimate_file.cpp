#include "accelid/formats/estimate_file.hpp"

#include <stdexcept>

#include "accelid/formats/input_stream.hpp"

namespace accelid {
namespace {

std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    out.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (out.back().empty()) throw std::invalid_argument("--columns '" + text + "': an empty column name");
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<std::string> binary_columns(const std::string& path, TableFormat format,
                                        const std::string& columns, const std::function<bool()>& stop) {
  if (!columns.empty()) {
    auto layout = named_estimate_layout(columns);
    return layout.empty() ? split_names(columns) : layout;
  }
  if (format == TableFormat::kF64) {
    throw std::invalid_argument(
        path +
        ": a raw float64 file does not say how many columns it has: give "
        "--columns (kalman, lsq, adaline, adaptive, or the names, e.g. t,alpha_p,...,status)");
  }
  InputFile file(path, stop);
  const std::size_t count = read_npy_header(file.stream(), file.name()).columns;
  std::string known;
  std::vector<std::string> match = estimate_layout_with(count, &known);
  if (match.empty()) {
    throw std::invalid_argument(path + ": " + std::to_string(count) +
                                " columns match no single layout of "
                                "`accelid estimate` (" +
                                known + " columns): give --columns");
  }
  return match;
}

}  // namespace

EstimateTable read_estimate_file(const std::string& path, TableFormat format, const std::string& columns,
                                 const std::function<bool()>& stop) {
  if (format == TableFormat::kCsv) {
    InputFile file(path, stop);
    return read_estimate_csv(file.stream(), file.name());
  }
  const std::vector<std::string> names = binary_columns(path, format, columns, stop);
  InputFile file(path, stop);
  return read_estimate_binary(file.stream(), file.name(), binary_layout(format), names);
}

}  // namespace accelid
