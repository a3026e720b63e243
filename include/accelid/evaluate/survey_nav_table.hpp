// accelid/evaluate/survey_nav_table.hpp: the navigation file of a simulated survey line (`accelid simulate
// --scenario survey --nav-out`): t, lat, lon, h (what `accelid gravity --nav` reads) and the truth columns
// anomaly_true (mGal), vert_accel_true, eotvos_true, specific_force_true (mGal).
#pragma once

#include "accelid/evaluate/survey.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid {

/// The header and one row per sample of `sim`.
void write_survey_nav_table(CsvWriter& writer, const SurveySimulation& sim);

}  // namespace accelid
