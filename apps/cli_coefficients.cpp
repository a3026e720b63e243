// accelid coefficients: the LSQ window's constant coefficients, its CRLB inflation and frequency response.
#include <complex>
#include <optional>

#include "cli_common.hpp"
#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid::cli {
namespace {

struct CoefficientFlags {
  double omega0 = 0.0, xi = 0.0, dt = 0.1, sigma = 1.0;
  std::optional<int> window;
  std::optional<double> window_s, window_periods;
  std::string equilibrium = "stable";
  std::string table = "coefficients";
  double ratio_from = 0.5, ratio_to = 1.5;
  int steps = 201;
  std::string output = "-";
};

int window_of(const CoefficientFlags& f, const OscillatorParameters& p) {
  const int given = (f.window ? 1 : 0) + (f.window_s ? 1 : 0) + (f.window_periods ? 1 : 0);
  if (given != 1) throw CliError(kExitUsage, "give exactly one of --window, --window-s, --window-periods");
  if (f.window_s) return lsq_window_from_seconds(p, *f.window_s);
  if (f.window_periods) return lsq_window_from_periods(p, *f.window_periods);
  return *f.window;
}

void write_summary(CsvWriter& w, const LsqWindowSummary& s, double sigma) {
  w.write_header({"key", "value"});
  const std::pair<const char*, double> rows[] = {
      {"window", s.window},       {"seconds", s.seconds},
      {"periods", s.periods},     {"rank", s.rank},
      {"condition", s.condition}, {"noise_gain", s.noise_gain},
      {"inflation", s.inflation}, {"crlb", s.noise_gain * sigma},
      {"sum_l_p", s.sum_l_p},     {"shorter_than_period", s.shorter_than_period ? 1.0 : 0.0}};
  for (const auto& [key, value] : rows) w.add(key).add(value).end_row();
}

void run_coefficients(const CoefficientFlags& f) {
  OscillatorParameters p{.omega0 = f.omega0,
                         .xi = f.xi,
                         .dt = f.dt,
                         .equilibrium = parse_equilibrium(f.equilibrium, "--equilibrium")};
  p.validate();
  require_parameter(f.sigma > 0.0, "--sigma", f.sigma, "must be > 0");
  const int window = window_of(f, p);
  const LsqCoefficients c = lsq_coefficients(p, window);
  const LsqWindowSummary summary = summarise_lsq_window(p, c);
  OutputFile out = open_output(f.output);
  CsvWriter w(out.get());
  if (f.table == "summary") {
    write_summary(w, summary, f.sigma);
  } else if (f.table == "response") {
    require_parameter(f.steps >= 2, "--steps", f.steps, "must be >= 2");
    require_parameter(f.ratio_from >= 0.0 && f.ratio_to > f.ratio_from, "--ratio-to", f.ratio_to,
                      "must exceed --ratio-from >= 0");
    w.write_header({"omega", "ratio", "h_p_abs", "h_p_re", "h_p_im", "h_c_abs", "h_s_abs"});
    const double w_damped = p.damped_rate();
    for (int i = 0; i < f.steps; ++i) {
      const double ratio = f.ratio_from + (f.ratio_to - f.ratio_from) * i / (f.steps - 1);
      const double omega = ratio * w_damped;
      const std::complex<double> hp = lsq_frequency_response(c, p.dt, omega, LsqOutput::kAlphaP);
      w.add(omega).add(ratio).add(std::abs(hp)).add(hp.real()).add(hp.imag());
      w.add(std::abs(lsq_frequency_response(c, p.dt, omega, LsqOutput::kAlphaC)));
      w.add(std::abs(lsq_frequency_response(c, p.dt, omega, LsqOutput::kAlphaS))).end_row();
    }
  } else {
    w.write_header({"j", "tau", "l_p", "l_c", "l_s"});
    for (int j = 0; j < window; ++j) {
      w.add(static_cast<double>(j)).add(static_cast<double>(j - window + 1) * p.dt);
      w.add(c.rows(0, j)).add(c.rows(1, j)).add(c.rows(2, j)).end_row();
    }
  }
  w.flush();
  out.commit();
}

}  // namespace

void add_coefficients_command(CLI::App& app) {
  auto f = std::make_shared<CoefficientFlags>();
  CLI::App* cmd =
      app.add_subcommand("coefficients", "LSQ window coefficients, CRLB inflation, frequency response (CSV)");
  cmd->add_option("--omega0", f->omega0, "w0, rad/s")->required();
  cmd->add_option("--xi", f->xi, "xi, 1/s")->required();
  cmd->add_option("--dt", f->dt, "Sampling interval, s")->capture_default_str();
  cmd->add_option("--window", f->window, "Window K, samples");
  cmd->add_option("--window-s", f->window_s, "Window, seconds");
  cmd->add_option("--window-periods", f->window_periods, "Window, damped periods");
  cmd->add_option("--equilibrium", f->equilibrium, "stable | unstable")
      ->capture_default_str()
      ->check(CLI::IsMember({"stable", "unstable"}));
  cmd->add_option("--sigma", f->sigma, "Noise std for the crlb row of the summary")->capture_default_str();
  cmd->add_option("--table", f->table, "coefficients (j, tau, l_p, l_c, l_s) | summary | response")
      ->capture_default_str()
      ->check(CLI::IsMember({"coefficients", "summary", "response"}));
  cmd->add_option("--ratio-from", f->ratio_from, "response: first W/w")->capture_default_str();
  cmd->add_option("--ratio-to", f->ratio_to, "response: last W/w")->capture_default_str();
  cmd->add_option("--steps", f->steps, "response: number of frequencies")->capture_default_str();
  cmd->add_option("-o,--output", f->output, "Output CSV ('-' = stdout)")->capture_default_str();
  cmd->callback([f] { run_coefficients(*f); });
}

}  // namespace accelid::cli
