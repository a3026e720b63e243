// accelid demo: the default and hard scenarios through every estimator, one comparison table and a report.
#include <filesystem>
#include <iostream>

#include "cli_common.hpp"
#include "cli_report.hpp"
#include "accelid/evaluate/demo.hpp"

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

void run_demo(const DemoFlags& f) {
  require_report_folder(f.output);
  const DemoOptions options{
      .runs = f.runs, .sweep_runs = f.sweep_runs, .seed = f.seed, .threads = f.threads, .assignments = f.set};
  EvaluationReport report =
      run_demo(options, [](const std::string& label) { return terminal_progress(label); });
  std::cout << demo_markdown(report, options, (std::filesystem::path(f.output) / "report.md").string());
  flush_standard_output();
  // The report gets the acceleration view of the comparison too.
  write_report(f.output, report, kDemoPrefixes, "default_", "demo.json",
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
