#include "accelid/evaluate/demo.hpp"

#include <sstream>

#include "accelid/evaluate/sweep.hpp"
#include "accelid/model/acceleration.hpp"

namespace accelid {
namespace {

/// The mismatch sweep of docs/theory.md 3.4 on the default scenario: assumed w0 from 5 % low to 5 % high.
constexpr const char* kDemoSweep = "omega0_error=-0.05:0.05:11";
EvaluationSetup setup_for(Scenario scenario, const DemoOptions& f) {
  EvaluationSetup setup{std::move(scenario), MethodOptions{}};
  for (const auto& assignment : f.assignments) apply_assignment(setup, assignment, "--set");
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

}  // namespace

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

EvaluationReport run_demo(const DemoOptions& f, const DemoProgress& progress) {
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
                     .assignments = f.assignments};
  const EvaluationSetup base = setup_for(default_scenario(), f);
  // The window fit's damped sinusoid exists only near the stable equilibrium (equilibrium=unstable).
  if (base.scenario.equilibrium == Equilibrium::kUnstable) std::erase(methods, Method::kWindowFit);
  for (const Scenario& scenario : {default_scenario(), hard_scenario()}) {
    const EvaluationSetup setup = setup_for(scenario, f);
    const MethodFactory factory(setup.scenario, methods, setup.methods);
    report.evaluations.push_back(run_monte_carlo(factory, mc, progress(scenario.name)));
  }
  if (f.sweep_runs > 0) {
    MonteCarloOptions sweep_mc = mc;
    sweep_mc.runs = f.sweep_runs;
    report.sweep =
        run_sweep(base, methods, parse_sweep(kDemoSweep), sweep_mc, progress("sweep omega0_error"));
  }
  return report;
}

std::string demo_markdown(const EvaluationReport& report, const DemoOptions& f,
                          const std::string& report_path) {
  std::ostringstream out;
  out << "## accelid demo: " << f.runs << " runs per scenario, seed " << f.seed << "\n\n"
      << markdown_comparison(report.evaluations) << '\n'
      << markdown_honesty_comparison(report.evaluations) << '\n'
      << verdict(report.evaluations) << "\n\n"
      << acceleration_table(report.evaluations) << "\n"
      << "Report: " << report_path << "\n";
  return out.str();
}

}  // namespace accelid
