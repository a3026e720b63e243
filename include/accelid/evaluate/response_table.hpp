// accelid/evaluate/response_table.hpp: the text forms of an estimator's response (response.hpp): its
// one-line summary, the figure's title and the CSV table (`accelid response`'s output).
#pragma once

#include <string>

#include "accelid/evaluate/response.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid {

/// "step delay (50 %) D s, rise (10-90 %) ...; -3 dB at F Hz, -6 dB at F Hz".
std::string response_summary(const EstimatorResponse& r);
/// The figure's title for `method`.
std::string response_title(const std::string& method, const EstimatorResponse& r);
/// The step table (t, response) when `step`, else the frequency table (frequency, magnitude, magnitude_db,
/// phase_deg, group_delay).
void write_response_table(CsvWriter& w, const EstimatorResponse& r, bool step);

}  // namespace accelid
