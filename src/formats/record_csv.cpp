#include "accelid/formats/record_csv.hpp"

#include "accelid/io/csv_reader.hpp"

namespace accelid {

const std::vector<std::string>& record_csv_columns() {
  static const std::vector<std::string> columns{
      "t",           "alpha",   "alpha_p_true",       "alpha_zm_true", "alpha_c_true", "alpha_s_true",
      "omega0_true", "xi_true", "alpha_p_accel_true", "noise_true"};
  return columns;
}

void write_record_csv(CsvWriter& writer, const SimulatedRecord& r) {
  const bool accel = !r.accel_true.empty();
  std::vector<std::string> columns = record_csv_columns();
  if (accel) columns.emplace_back("accel_true");
  writer.write_header(columns);
  for (std::size_t i = 0; i < r.size(); ++i) {
    writer.add(r.t[i]).add(r.alpha[i]).add(r.alpha_p_true[i]).add(r.alpha_zm_true[i]);
    writer.add(r.alpha_c_true[i]).add(r.alpha_s_true[i]).add(r.omega0_true[i]).add(r.xi_true[i]);
    writer.add(r.alpha_p_accel_true[i]).add(r.noise_true[i]);
    if (accel) writer.add(r.accel_true[i]);
    writer.end_row();
  }
}

PlotRecord read_plot_record(std::istream& in, const std::string& source, const std::string& time_column,
                            const std::string& signal_column) {
  CsvReader reader(in, source);
  std::vector<int> columns{reader.require_column(time_column), reader.require_column(signal_column)};
  const int truth = reader.find_column("alpha_p_true");
  if (truth >= 0) columns.push_back(truth);
  reader.select(columns);
  PlotRecord record;
  while (reader.read_row()) {
    record.t.push_back(reader.value(0));
    record.alpha.push_back(reader.value(1));
    if (truth >= 0) record.alpha_p_true.push_back(reader.value(2));
  }
  if (record.t.empty()) throw CsvError(source, reader.line(), "no data rows after the header");
  return record;
}

}  // namespace accelid
