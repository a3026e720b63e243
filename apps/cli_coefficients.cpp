// accelid coefficients: the LSQ window's constant coefficients, its CRLB inflation and frequency response.
#include <optional>

#include "cli_common.hpp"
#include "accelid/formats/lsq_tables.hpp"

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
    write_lsq_summary(w, summary, f.sigma);
  } else if (f.table == "response") {
    require_parameter(f.steps >= 2, "--steps", f.steps, "must be >= 2");
    require_parameter(f.ratio_from >= 0.0 && f.ratio_to > f.ratio_from, "--ratio-to", f.ratio_to,
                      "must exceed --ratio-from >= 0");
    write_lsq_response(w, c, p, f.ratio_from, f.ratio_to, f.steps);
  } else {
    write_lsq_coefficients(w, c, p);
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
