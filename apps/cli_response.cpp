// accelid response: an estimator's response from a change of alpha_P to its output, measured by simulation
// (evaluate/response.hpp): magnitude, phase and group delay against frequency, -3/-6 dB, step delay, rise.
#include <iostream>
#include <optional>

#include "accelid/evaluate/figures.hpp"
#include "accelid/evaluate/response_estimator.hpp"
#include "accelid/evaluate/response_table.hpp"
#include "accelid/formats/scenario_toml.hpp"
#include "accelid/io/csv_writer.hpp"
#include "cli_common.hpp"

namespace accelid::cli {
namespace {

struct ResponseFlags {
  std::string method;
  std::string scenario = "default";
  std::vector<std::string> set;
  double step = ResponseOptions{}.step;
  int runs = ResponseOptions{}.runs;
  std::uint64_t seed = ResponseOptions{}.seed;
  int frequencies = ResponseOptions{}.frequencies;
  std::string table = "frequency";
  double after = ResponseOptions{}.after;
  std::string baseline = "paired";
  std::string output = "-";
  std::string plot;  // directory for the figure; empty: none
  ResponseMethodOptions methods;  // --window-periods, --q-r, --memory*, --change-threshold, --alpha-p-walk
};

void run_response(const ResponseFlags& f) {
  refuse_output_over_input(f.output, {f.scenario});
  if (!f.plot.empty()) {
    for (const auto& name : response_figure_files(f.method + "_"))
      refuse_output_over_input(f.plot + "/" + name, {f.scenario, f.output});
  }
  const Method method = parse_method(f.method, "--method");
  Scenario scenario = load_scenario(f.scenario);
  set_scenario_keys(scenario, f.set);
  const auto make = response_estimator(scenario, method, f.methods);
  const EstimatorResponse r = measure_response(scenario, make,
                                               {.step = f.step,
                                                .runs = f.runs,
                                                .seed = f.seed,
                                                .frequencies = f.frequencies,
                                                .after = f.after,
                                                .paired = f.baseline == "paired"});
  OutputFile out = open_output(f.output);
  std::fputs(("# accelid response --method " + f.method + ": " + response_summary(r) + "\n").c_str(),
             out.get());
  CsvWriter w(out.get());
  write_response_table(w, r, f.table == "step");
  w.flush();
  out.commit();
  std::cerr << "accelid: response: " << f.method << " on " << f.scenario << " (" << f.runs << " runs, step "
            << f.step << "): " << response_summary(r) << "\n";
  if (!f.plot.empty()) {
    const std::string prefix = f.method + "_";
    const FigureResult fig = write_response_figures(f.plot, prefix, r, response_title(f.method, r));
    for (const auto& name : fig.figures)
      std::cerr << "accelid: response: wrote " << f.plot << "/" << name << "\n";
    if (!fig.rendered) {
      std::cerr << "accelid: warning: response figure: " << fig.message << " (the data and the script are in "
                << f.plot << ")\n";
    }
  }
}

}  // namespace

void add_response_command(CLI::App& app) {
  auto f = std::make_shared<ResponseFlags>();
  CLI::App* cmd = app.add_subcommand(
      "response",
      "An estimator's response to a change of alpha_P: frequency response, step delay, rise (CSV)");
  cmd->add_option("--method", f->method, "kalman | lsq | adaline | adaptive")->required();
  cmd->add_option("--scenario", f->scenario, "Built-in scenario or a TOML file (the element and its noise)")
      ->capture_default_str();
  cmd->add_option("--set", f->set, "Any scenario key, KEY=VALUE (repeatable), e.g. duration=1200");
  cmd->add_option("--step", f->step, "Size of the alpha_P step, signal units")->capture_default_str();
  cmd->add_option("--runs", f->runs, "Seeded pairs of records averaged")
      ->capture_default_str()
      ->check(at_least(1));
  cmd->add_option("--seed", f->seed, "Base seed: run r uses seed + r")
      ->capture_default_str()
      ->check(seed_check());
  cmd->add_option("--frequencies", f->frequencies, "Points of the frequency grid")
      ->capture_default_str()
      ->check(at_least(2));
  cmd->add_option("--table", f->table,
                  "frequency (frequency, magnitude, magnitude_db, phase_deg, group_delay) | step")
      ->capture_default_str()
      ->check(CLI::IsMember({"frequency", "step"}));
  cmd->add_option("-o,--output", f->output, "Output CSV ('-' = stdout)")->capture_default_str();
  cmd->add_option("--plot", f->plot,
                  "Directory for the figure METHOD_response.png/.svg (magnitude, phase and group delay "
                  "against frequency, gnuplot) with its data and script");
  cmd->add_option("--after", f->after,
                  "Seconds simulated after the step (the scenario's duration is step_time + this)")
      ->capture_default_str();
  cmd->add_option(
         "--baseline", f->baseline,
         "paired: difference of two records with the same noise; truth: the estimate against the truth")
      ->capture_default_str()
      ->check(CLI::IsMember({"paired", "truth"}));
  cmd->add_option("--window-periods", f->methods.window_periods, "lsq, adaline: window, damped periods")
      ->capture_default_str();
  cmd->add_option("--q-r", f->methods.q_r, "kalman: random-walk variance of alpha_P per step")
      ->capture_default_str();
  cmd->add_option("--memory", f->methods.memory, "adaptive: finite | whole")
      ->capture_default_str()
      ->check(CLI::IsMember({"finite", "whole"}));
  cmd->add_option("--memory-periods", f->methods.memory_periods,
                  "adaptive: alpha_P memory, damped periods (default 2)");
  cmd->add_option("--memory-s", f->methods.memory_s, "adaptive: alpha_P memory, s");
  cmd->add_option("--change-threshold", f->methods.change_threshold,
                  "adaptive: change detector's h (inf: off)");
  cmd->add_option("--alpha-p-walk", f->methods.alpha_p_walk, "adaptive: extra random walk of alpha_P")
      ->capture_default_str();
  cmd->callback([f] { run_response(*f); });
}

}  // namespace accelid::cli
