#include "accelid/formats/calibration_report.hpp"

#include <cmath>
#include <sstream>

#include "accelid/io/csv_writer.hpp"

namespace accelid {

std::string calibration_summary(const CalibrationResult& r, const CalibrationOptions& o) {
  const AccelerationModel& m = r.model;
  const std::string su(to_string(m.signal_units)), au(to_string(m.units));
  std::ostringstream out;
  out.precision(6);
  out << "accelid calibrate: " << to_string(m.kind) << " model, " << r.positions.size()
      << " positions, method " << to_string(o.method) << "\n";
  out << "  scale_factor = " << m.scale_factor << " +- " << std::sqrt(m.covariance(1, 1)) << " " << su
      << " per " << (m.kind == AccelModelKind::kLinear ? au : std::string("rad")) << "\n";
  out << "  bias         = " << m.bias << " +- " << std::sqrt(m.covariance(0, 0)) << " " << su << "\n";
  if (o.second_order) out << "  k2           = " << m.k2 << " +- " << std::sqrt(m.covariance(2, 2)) << "\n";
  out << "  chi2 = " << r.chi2 << " (dof " << r.dof << ", p = " << r.p_value << ", threshold "
      << r.chi2_threshold << "); flag threshold |w| > " << r.flag_threshold << "\n";
  out << "  position  lines          known (" << au << ")  alpha_p (" << su
      << ")  std  residual  w  flagged\n";
  for (const auto& p : r.positions) {
    out << "  " << p.index + 1 << "  " << p.first_line << "-" << p.last_line << "  " << p.known << "  "
        << p.alpha_p << "  " << p.alpha_p_std << "  " << p.residual << "  " << p.normalised_residual << "  "
        << (p.flagged ? "FLAGGED" : "") << "\n";
  }
  out << "  status: " << r.status << "\n";
  return out.str();
}

std::string calibration_failure(const CalibrationResult& r, const std::string& input) {
  std::string flagged;
  for (const auto& p : r.positions) {
    if (p.flagged) {
      flagged += (flagged.empty() ? "" : ", ") + std::to_string(p.index + 1) + " (lines " +
          std::to_string(p.first_line) + "-" + std::to_string(p.last_line) + ")";
    }
  }
  return input + ": the calibration fails its goodness-of-fit test (status " + r.status + ")" +
      (flagged.empty() ? ": chi2 " + format_number(r.chi2) + " > " + format_number(r.chi2_threshold) +
               " (are --sigma and the model right?)"
                       : ": position(s) " + flagged +
               " have residuals too large for their std "
               "(mislabelled known input?)") +
      "; the file was written with this status and `estimate --accel` refuses it";
}

}  // namespace accelid
