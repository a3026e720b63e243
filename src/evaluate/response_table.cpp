#include "accelid/evaluate/response_table.hpp"

#include <cmath>
#include <sstream>

namespace accelid {

std::string response_summary(const EstimatorResponse& r) {
  std::ostringstream s;
  s.precision(4);
  s << "step delay (50 %) " << r.step_delay << " s, mean delay (centroid) " << r.centroid
    << " s, rise (10-90 %) " << r.rise << " s (10 % at " << r.t10 << " s, 90 % at " << r.t90 << " s), final "
    << r.final_value << "; -3 dB at " << r.f_3db << " Hz, -6 dB at " << r.f_6db << " Hz";
  return s.str();
}

std::string response_title(const std::string& method, const EstimatorResponse& r) {
  std::ostringstream title;
  title.precision(4);
  title << "accelid response --method " << method << ": step delay " << r.step_delay << " s, rise " << r.rise
        << " s, -3 dB at " << r.f_3db << " Hz, -6 dB at " << r.f_6db << " Hz";
  return title.str();
}

void write_response_table(CsvWriter& w, const EstimatorResponse& r, bool step) {
  if (step) {
    w.write_header({"t", "response"});
    for (std::size_t k = 0; k < r.t.size(); ++k) w.add(r.t[k]).add(r.step_response[k]).end_row();
  } else {
    w.write_header({"frequency", "magnitude", "magnitude_db", "phase_deg", "group_delay"});
    for (const FrequencyPoint& p : r.frequency) {
      w.add(p.frequency)
          .add(p.magnitude)
          .add(20.0 * std::log10(p.magnitude))
          .add(p.phase * 180.0 / 3.141592653589793);
      w.add(p.group_delay).end_row();
    }
  }
}

}  // namespace accelid
