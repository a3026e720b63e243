#include "accelid/evaluate/survey_nav_table.hpp"

#include "accelid/gravity/normal_gravity.hpp"

namespace accelid {

void write_survey_nav_table(CsvWriter& writer, const SurveySimulation& sim) {
  writer.write_header(
      {"t", "lat", "lon", "h", "anomaly_true", "vert_accel_true", "eotvos_true", "specific_force_true"});
  for (std::size_t i = 0; i < sim.nav.t.size(); ++i) {
    writer.add(sim.nav.t[i]).add(sim.nav.lat[i]).add(sim.nav.lon[i]).add(sim.nav.h[i]);
    writer.add(sim.anomaly_true[i]).add(sim.vert_accel_true[i] / kMgal).add(sim.eotvos_true[i] / kMgal);
    writer.add(sim.specific_force[i] / kMgal);
    writer.end_row();
  }
}

}  // namespace accelid
