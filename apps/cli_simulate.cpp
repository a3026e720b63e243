// accelid simulate: writes a simulated record (scenario.hpp) as CSV.
#include <optional>

#include "cli_common.hpp"
#include "accelid/formats/scenario_toml.hpp"
#include "accelid/formats/record_csv.hpp"
#include "accelid/evaluate/survey_nav_table.hpp"
#include "accelid/simulate/simulator.hpp"

namespace accelid::cli {
namespace {

struct SimulateFlags {
  std::string scenario = "default";
  std::uint64_t seed = 1;
  std::optional<double> omega0, xi, dt, duration, amplitude_deg, phase, alpha_p, sigma;
  std::string units, equilibrium;
  std::vector<std::string> set;
  std::string output = "-";
  std::string nav_out;
};

void apply_overrides(Scenario& s, const SimulateFlags& f) {
  const auto put = [&](const char* key, const std::optional<double>& v) {
    if (v) s.set_number(key, *v);
  };
  put("omega0", f.omega0);
  put("xi", f.xi);
  put("dt", f.dt);
  put("duration", f.duration);
  put("amplitude_deg", f.amplitude_deg);
  put("phase", f.phase);
  put("alpha_p", f.alpha_p);
  put("sigma", f.sigma);
  if (!f.units.empty()) set_scenario_key(s, "units", f.units);
  if (!f.equilibrium.empty()) set_scenario_key(s, "equilibrium", f.equilibrium);
  set_scenario_keys(s, f.set);
}

/// The survey's navigation and truth (evaluate/survey_nav_table.hpp).
void write_survey_nav(const std::string& path, const SurveySimulation& sim) {
  OutputFile out = open_output(path);
  CsvWriter writer(out.get());
  write_survey_nav_table(writer, sim);
  writer.flush();
  out.commit();
}

void run_simulate(const SimulateFlags& flags) {
  refuse_output_over_input(flags.output, {flags.scenario});
  Scenario scenario = load_scenario(flags.scenario);
  apply_overrides(scenario, flags);
  const bool survey = flags.scenario == "survey";
  if (!flags.nav_out.empty() && !survey) {
    throw CliError(kExitUsage, "--nav-out is written by --scenario survey only");
  }
  if (!flags.nav_out.empty()) {
    refuse_output_over_input(flags.nav_out, {flags.scenario}, "--nav-out");
    if (flags.nav_out == flags.output) throw CliError(kExitUsage, "--nav-out is the same file as --output");
  }
  SurveySimulation sim;
  if (survey) sim = simulate_survey(scenario, flags.seed);
  const SimulatedRecord record = survey ? sim.record : simulate(scenario, flags.seed);
  if (survey && !flags.nav_out.empty()) write_survey_nav(flags.nav_out, sim);
  OutputFile out = open_output(flags.output);
  CsvWriter writer(out.get());
  write_record_csv(writer, record);
  writer.flush();
  out.commit();
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto flags = std::make_shared<SimulateFlags>();
  CLI::App* cmd =
      app.add_subcommand("simulate", "Simulate the sensitive element and write CSV (t, alpha, truth)");
  cmd->add_option("--scenario", flags->scenario,
                  "Built-in scenario (default, hard, steps, survey, adverse) or a TOML file")
      ->capture_default_str();
  cmd->add_option("--nav-out", flags->nav_out,
                  "--scenario survey: write the navigation (t, lat, lon, h) and the anomaly truth to FILE");
  cmd->add_option("--seed", flags->seed, "Random seed (same seed, same record)")
      ->capture_default_str()
      ->check(seed_check());
  cmd->add_option("--omega0", flags->omega0, "True w0, rad/s");
  cmd->add_option("--xi", flags->xi, "True damping xi, 1/s");
  cmd->add_option("--dt", flags->dt, "Sampling interval, s");
  cmd->add_option("--duration", flags->duration, "Record length, s");
  cmd->add_option("--amplitude-deg", flags->amplitude_deg, "Release amplitude A, degrees");
  cmd->add_option("--phase", flags->phase,
                  "Release phase, rad: a(0) = A sin(phase), a'(0) = A w0 cos(phase)");
  cmd->add_option("--alpha-p", flags->alpha_p, "alpha_P, arcsec");
  cmd->add_option("--sigma", flags->sigma, "White sensor noise sigma, arcsec");
  cmd->add_option("--units", flags->units, "Units of the written angles")
      ->check(CLI::IsMember({"rad", "deg", "arcsec"}));
  cmd->add_option("--equilibrium", flags->equilibrium, "stable or unstable")
      ->check(CLI::IsMember({"stable", "unstable"}));
  cmd->add_option("--set", flags->set, "Any scenario key, KEY=VALUE (repeatable; see README)");
  cmd->add_option("-o,--output", flags->output, "Output CSV file ('-' = stdout)")->capture_default_str();
  cmd->callback([flags] { run_simulate(*flags); });
}

}  // namespace accelid::cli
