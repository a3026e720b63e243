// accelid demo: the default and hard scenarios through every estimator, one comparison table and a report.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli_common.hpp"
#include "cli_report.hpp"
#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/evaluate/report.hpp"
#include "accelid/evaluate/sweep.hpp"
#include "accelid/model/acceleration.hpp"

namespace accelid::cli {
namespace {

struct DemoFlags {
  std::string output = "accelid-demo";
  int runs = 10;
  int sweep_runs = 4;
  std::uint64_t seed = 1;
  int threads = 0;
  std::vector<std::string> set;
};

/// The mismatch sweep of docs/theory.md 3.4 on the default scenario: assumed w0 from 5 % low to 5 % high.
constexpr const char* kDemoSweep = "omega0_error=-0.05:0.05:11";
/// File-name prefixes of the two scenarios' figures, in the order they are run (fixed, not the scenario
/// names, which --set name=... could make equal).
const std::string kPrefixes[] = {"default_", "hard_"};

EvaluationSetup setup_for(Scenario scenario, const DemoFlags& f) {
  EvaluationSetup setup{std::move(scenario), MethodOptions{}};
  for (const auto& assignment : f.set) apply_assignment(setup, assignment, "--set");
  setup.scenario.validate();
  return setup;
}

/// The scenario's acceleration model (accel_*; a scenario without accel_model reads alpha_P with the linear
/// model of its accel_scale, accel_bias, accel_units) and its slope |da / d alpha_P| at the scenario's alpha_P,
/// in acceleration units per signal unit: an alpha_P error e is an acceleration error slope * e.
struct DemoAccel {
  AccelerationModel model;
  double slope;
};

DemoAccel demo_accel(const Scenario& s) {
  AccelerationModel m;
  if (s.has_acceleration()) {
    m = s.acceleration_model();
  } else {
    m.kind = AccelModelKind::kLinear;
    m.scale_factor = s.accel_scale;
    m.bias = s.accel_bias;
    m.units = parse_accel_unit(s.accel_units, "accel_units");
  }
  m.validate();
  const double alpha_p = s.has_acceleration() ? m.angle(s.acceleration_at(0.0)) : s.alpha_p;
  const double per_signal_unit = radians_per_unit(s.units) / radians_per_unit(AngleUnit::kArcsec);
  return {m, m.convert(alpha_p, 1.0).accel_std * per_signal_unit};
}

/// The comparison's alpha_P RMSE and bias as accelerations (the `accel` column of estimate --accel).
std::string acceleration_table(const std::vector<MonteCarloResult>& evaluations) {
  std::ostringstream out;
  out << "### Acceleration (alpha_P -> a with each scenario's acceleration model)\n\n";
  for (const auto& r : evaluations) {
    const DemoAccel a = demo_accel(r.scenario);
    out << "- " << r.scenario.name << ": " << to_string(a.model.kind) << ", scale factor "
        << format_metric(a.model.resolved_scale_factor()) << " arcsec per " << to_string(a.model.units)
        << ", bias " << format_metric(a.model.bias) << " arcsec (keys accel_model, accel_scale, accel_bias, "
        << "accel_units)\n";
  }
  out << "\n| method |";
  for (const auto& r : evaluations) {
    const std::string u(to_string(demo_accel(r.scenario).model.units));
    out << ' ' << r.scenario.name << " accel RMSE (" << u << ") | " << r.scenario.name << " accel bias (" << u
        << ") |";
  }
  out << "\n|---|";
  for (std::size_t k = 0; k < evaluations.size(); ++k) out << "---:|---:|";
  out << '\n';
  for (const auto& m0 : evaluations.front().methods) {
    out << "| " << to_string(m0.method) << " |";
    for (const auto& r : evaluations) {
      const MethodMetrics* m = r.find(m0.method);
      const double slope = demo_accel(r.scenario).slope;
      if (m == nullptr) {
        out << " - | - |";
      } else {
        // The bias's sign follows a = (alpha_P - bias) / K: an alpha_P error e is an acceleration error e / K.
        const double sign = demo_accel(r.scenario).model.resolved_scale_factor() < 0 ? -1.0 : 1.0;
        out << ' ' << format_metric(m->alpha_p.rmse() * slope) << " | "
            << format_metric(sign * m->alpha_p.bias() * slope) << " |";
      }
    }
    out << '\n';
  }
  return out.str();
}

void run_demo(const DemoFlags& f) {
  require_report_folder(f.output);
  std::vector<Method> methods = all_methods();
  MonteCarloOptions mc;
  mc.runs = f.runs;
  mc.base_seed = f.seed;
  mc.threads = f.threads;
  mc.validate();
  EvaluationReport report;
  report.settings = {.command = "demo",
                     .scenario_source = "default, hard",
                     .seed = f.seed,
                     .runs = f.runs,
                     .threads = f.threads,
                     .assignments = f.set};
  const EvaluationSetup base = setup_for(default_scenario(), f);
  // The window fit's damped sinusoid exists only near the stable equilibrium (--set equilibrium=unstable).
  if (base.scenario.equilibrium == Equilibrium::kUnstable) std::erase(methods, Method::kWindowFit);
  for (const Scenario& scenario : {default_scenario(), hard_scenario()}) {
    const EvaluationSetup setup = setup_for(scenario, f);
    const MethodFactory factory(setup.scenario, methods, setup.methods);
    report.evaluations.push_back(run_monte_carlo(factory, mc, terminal_progress(scenario.name)));
  }
  if (f.sweep_runs > 0) {
    MonteCarloOptions sweep_mc = mc;
    sweep_mc.runs = f.sweep_runs;
    report.sweep =
        run_sweep(base, methods, parse_sweep(kDemoSweep), sweep_mc, terminal_progress("sweep omega0_error"));
  }
  std::cout << "## accelid demo: " << f.runs << " runs per scenario, seed " << f.seed << "\n\n"
            << markdown_comparison(report.evaluations) << '\n'
            << markdown_honesty_comparison(report.evaluations) << '\n'
            << verdict(report.evaluations) << "\n\n"
            << acceleration_table(report.evaluations) << "\n"
            << "Report: " << (std::filesystem::path(f.output) / "report.md").string() << "\n";
  flush_standard_output();
  // The report gets the acceleration view of the comparison too.
  write_report(f.output, report, kPrefixes, "default_", "demo.json",
               "\n" + acceleration_table(report.evaluations));
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto f = std::make_shared<DemoFlags>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "Default and hard scenarios through every estimator: comparison table, report with figures");
  cmd->add_option("-o,--output", f->output, "Report directory (report.md, demo.json, CSV, figures)")
      ->capture_default_str();
  cmd->add_option("--runs", f->runs, "Seeded runs per scenario")->capture_default_str()->check(at_least(1));
  cmd->add_option("--sweep-runs", f->sweep_runs, "Runs per point of the assumed-w0 sweep (0 = no sweep)")
      ->capture_default_str()
      ->check(at_least(0));
  cmd->add_option("--seed", f->seed, "Base seed: run r uses seed + r")
      ->capture_default_str()
      ->check(seed_check());
  cmd->add_option("--threads", f->threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(at_least(0));
  cmd->add_option("--set", f->set, "Key applied to both scenarios, KEY=VALUE (repeatable)");
  cmd->callback([f] { run_demo(*f); });
}

}  // namespace accelid::cli
