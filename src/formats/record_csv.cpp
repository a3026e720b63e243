#include "accelid/formats/record_csv.hpp"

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

}  // namespace accelid
