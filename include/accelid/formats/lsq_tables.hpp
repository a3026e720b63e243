// accelid/formats/lsq_tables.hpp: the CSV tables of an LSQ window (estimate/lsq/lsq_analysis.hpp) that
// `accelid coefficients` writes: its summary, its frequency response and its constant coefficients.
#pragma once

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid {

/// key,value rows: window, seconds, periods, rank, condition, noise_gain, inflation, crlb (noise_gain x
/// sigma), sum_l_p, shorter_than_period.
void write_lsq_summary(CsvWriter& w, const LsqWindowSummary& s, double sigma);
/// |H| and H of alpha_P (and |H| of alpha_C, alpha_S) at `steps` >= 2 frequencies from ratio_from to ratio_to
/// times the damped rate of `p`.
void write_lsq_response(CsvWriter& w, const LsqCoefficients& c, const OscillatorParameters& p,
                        double ratio_from, double ratio_to, int steps);
/// j, tau (s before the newest sample), l_p, l_c, l_s.
void write_lsq_coefficients(CsvWriter& w, const LsqCoefficients& c, const OscillatorParameters& p);

}  // namespace accelid
