// accelid/formats/record_csv.hpp: the CSV layout of a simulated record (`accelid simulate`).
//
// Columns: t, alpha (the measured angle, empty at dropouts), then the truth: alpha_p_true (the equilibrium
// reading alpha_P + thermal drift, what an estimator can see), alpha_zm_true (the oscillation a),
// alpha_c_true, alpha_s_true (amplitudes at the current time, types.hpp), omega0_true (w0(t), rad/s),
// xi_true (1/s), alpha_p_accel_true (alpha_P alone) and noise_true (everything left: white + coloured +
// outliers + quantisation). Angles in the scenario's units. A scenario with an accel_model adds accel_true
// (the acceleration a(t), accel_units) as the last column.
#pragma once

#include <istream>
#include <string>
#include <vector>

#include "accelid/io/csv_writer.hpp"
#include "accelid/simulate/simulator.hpp"

namespace accelid {

/// The columns of every record (accel_true, when present, follows them).
const std::vector<std::string>& record_csv_columns();
/// Writes the header and one row per sample.
void write_record_csv(CsvWriter& writer, const SimulatedRecord& record);

/// The measured record an estimate was made from: its time and signal columns, and alpha_p_true when present.
struct PlotRecord {
  std::vector<double> t, alpha, alpha_p_true;  ///< alpha_p_true empty when the column is absent
};
/// Reads a CSV record (`accelid simulate` output or any CSV with the two columns); CsvError names a missing one.
PlotRecord read_plot_record(std::istream& in, const std::string& source, const std::string& time_column = "t",
                            const std::string& signal_column = "alpha");

}  // namespace accelid
