#include "accelid/formats/lsq_tables.hpp"

#include <complex>
#include <utility>

namespace accelid {

void write_lsq_summary(CsvWriter& w, const LsqWindowSummary& s, double sigma) {
  w.write_header({"key", "value"});
  const std::pair<const char*, double> rows[] = {
      {"window", s.window},       {"seconds", s.seconds},
      {"periods", s.periods},     {"rank", s.rank},
      {"condition", s.condition}, {"noise_gain", s.noise_gain},
      {"inflation", s.inflation}, {"crlb", s.noise_gain * sigma},
      {"sum_l_p", s.sum_l_p},     {"shorter_than_period", s.shorter_than_period ? 1.0 : 0.0}};
  for (const auto& [key, value] : rows) w.add(key).add(value).end_row();
}

void write_lsq_response(CsvWriter& w, const LsqCoefficients& c, const OscillatorParameters& p,
                        double ratio_from, double ratio_to, int steps) {
  w.write_header({"omega", "ratio", "h_p_abs", "h_p_re", "h_p_im", "h_c_abs", "h_s_abs"});
  const double w_damped = p.damped_rate();
  for (int i = 0; i < steps; ++i) {
    const double ratio = ratio_from + (ratio_to - ratio_from) * i / (steps - 1);
    const double omega = ratio * w_damped;
    const std::complex<double> hp = lsq_frequency_response(c, p.dt, omega, LsqOutput::kAlphaP);
    w.add(omega).add(ratio).add(std::abs(hp)).add(hp.real()).add(hp.imag());
    w.add(std::abs(lsq_frequency_response(c, p.dt, omega, LsqOutput::kAlphaC)));
    w.add(std::abs(lsq_frequency_response(c, p.dt, omega, LsqOutput::kAlphaS))).end_row();
  }
}

void write_lsq_coefficients(CsvWriter& w, const LsqCoefficients& c, const OscillatorParameters& p) {
  w.write_header({"j", "tau", "l_p", "l_c", "l_s"});
  for (Eigen::Index j = 0; j < c.rows.cols(); ++j) {
    w.add(static_cast<double>(j)).add(static_cast<double>(j - c.rows.cols() + 1) * p.dt);
    w.add(c.rows(0, j)).add(c.rows(1, j)).add(c.rows(2, j)).end_row();
  }
}

}  // namespace accelid
