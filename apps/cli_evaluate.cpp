// accelid evaluate: Monte Carlo of a scenario through the estimators; Markdown on stdout, files in --output.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>

#include "cli_common.hpp"
#include "accelid/io/number_parse.hpp"
#include "cli_report.hpp"
#include "mpi_campaign.hpp"
#include "accelid/formats/scenario_toml.hpp"
#include "accelid/evaluate/checkpoint.hpp"
#include "accelid/evaluate/evaluation_run.hpp"
#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/evaluate/report.hpp"
#include "accelid/evaluate/survey.hpp"
#include "accelid/gravity/gravity_settings.hpp"
#include "accelid/evaluate/sweep.hpp"

namespace accelid::cli {
namespace {

struct EvaluateFlags {
  std::string scenario = "default";
  int runs = 20;
  std::uint64_t seed = 1;
  std::string methods = "all";
  int threads = 0;
  std::string sweep;
  std::vector<std::string> set;
  std::string output;
  std::optional<double> span_begin, span_end;
  std::optional<double> settling_threshold;
  std::string checkpoint;
  bool progress = false;
  std::string nav_lag = "0";
  std::string filter;  // survey: empty = from --resolution
  double resolution = 1440.0;
  std::string estimator_delay = "auto";
};

/// The checkpoint of this campaign, opened on the root (the only rank that writes it).
std::unique_ptr<Checkpoint> open_checkpoint(const std::string& path,
                                            const std::vector<CampaignSetting>& settings, int& code,
                                            std::string& message) {
  try {
    return std::make_unique<Checkpoint>(path, settings);
  } catch (const CheckpointFileError& e) {
    code = kExitIo;
    message = std::string("--checkpoint: ") + e.what();
  } catch (const CheckpointMismatch& e) {
    code = kExitUsage;
    message = std::string("--checkpoint: ") + e.what();
  } catch (const CheckpointFormatError& e) {
    code = kExitBadInput;
    message = std::string("--checkpoint: ") + e.what();
  }
  return nullptr;
}

/// The exit code main() gives an exception (main.cpp), for a rank that must end the whole job itself.
int exit_code_of(const std::exception& e) {
  if (const auto* cli = dynamic_cast<const CliError*>(&e)) return cli->code();
  if (dynamic_cast<const ScenarioFileError*>(&e) != nullptr) return kExitIo;
  if (dynamic_cast<const FileAccessError*>(&e) != nullptr) return kExitIo;
  if (dynamic_cast<const OutputOverInputError*>(&e) != nullptr) return kExitUsage;
  if (dynamic_cast<const CheckpointFileError*>(&e) != nullptr) return kExitIo;
  if (dynamic_cast<const std::invalid_argument*>(&e) != nullptr) return kExitUsage;
  return kExitBadInput;
}

void run_campaign(const EvaluateFlags& f, MpiSession& mpi);
void write_campaign(const EvaluateFlags& f, const EvaluationSetup& setup, const std::vector<Method>& methods,
                    const std::optional<SweepSpec>& sweep, const MonteCarloOptions& mc,
                    const CampaignContext& context, bool root);

/// --scenario survey: the anomaly error of each method along the simulated line against that of the same
/// filter on the true specific force (evaluate/survey.hpp); Markdown on stdout.
void run_survey_evaluation(const EvaluateFlags& f) {
  if (!f.sweep.empty() || !f.checkpoint.empty() || !f.output.empty() || f.span_begin || f.span_end ||
      f.settling_threshold) {
    throw CliError(kExitUsage,
                   "--scenario survey reports the anomaly error only: --sweep, --checkpoint, --output, "
                   "--span-begin/--span-end and --settling-threshold do not apply");
  }
  const SurveyRequest request{
      .scenario = f.scenario,
      .assignments = f.set,
      .methods = f.methods,
      .runs = f.runs,
      .seed = f.seed,
      .filter = f.filter,
      .resolution = f.resolution,
      .nav_lag = seconds_or_auto(f.nav_lag, "--nav-lag").value_or(kNaN),
      .estimator_delay = seconds_or_auto(f.estimator_delay, "--estimator-delay", "seconds").value_or(kNaN)};
  std::cout << survey_evaluation_markdown(request);
  flush_standard_output();
}

void run_evaluate(const EvaluateFlags& f) {
  if (f.scenario == "survey") return run_survey_evaluation(f);
  if (f.nav_lag != "0" || !f.filter.empty() || f.resolution != 1440.0 || f.estimator_delay != "auto") {
    throw CliError(kExitUsage,
                   "--nav-lag, --filter, --resolution and --estimator-delay apply to --scenario survey only");
  }
  if (!f.checkpoint.empty() && std::filesystem::is_directory(f.checkpoint)) {
    throw CliError(kExitIo, "--checkpoint '" + f.checkpoint + "': it is a directory, not a file");
  }
  if (!f.output.empty()) {
    require_report_folder(f.output);
    const std::string prefixes[] = {""};
    for (const std::string& name :
         report_directory_files(prefixes, "", !f.sweep.empty(), "evaluation.json")) {
      refuse_output_over_input((std::filesystem::path(f.output) / name).string(), {f.scenario, f.checkpoint},
                               "--output");
    }
  }
  // Every rank parses the same flags, so a bad flag ends every rank alike before any communication.
  MpiSession mpi;
  run_campaign(f, mpi);
}

void run_campaign(const EvaluateFlags& f, MpiSession& mpi) {
  EvaluationSetup setup{load_scenario(f.scenario), MethodOptions{}};
  for (const auto& assignment : f.set) apply_assignment(setup, assignment, "--set");
  setup.scenario.validate();
  std::vector<Method> methods = parse_method_list(f.methods, "--methods");
  // "all" is every method that can run: the window fit's damped sinusoid exists only near the stable
  // equilibrium (asked for by name, it is refused naming the equilibrium).
  if (f.methods == "all" && setup.scenario.equilibrium == Equilibrium::kUnstable)
    std::erase(methods, Method::kWindowFit);
  refuse_keys_of_other_methods(f.set, methods);
  std::optional<SweepSpec> sweep;
  if (!f.sweep.empty()) sweep = parse_sweep(f.sweep, "--sweep");

  MonteCarloOptions mc;
  mc.runs = f.runs;
  mc.base_seed = f.seed;
  mc.threads = f.threads;
  if (f.span_begin) mc.span_begin = *f.span_begin;
  if (f.span_end) mc.span_end = *f.span_end;
  if (f.settling_threshold) mc.settling_threshold = *f.settling_threshold;
  mc.validate();

  std::unique_ptr<Checkpoint> checkpoint;
  {
    int code = 0;
    std::string message;
    if (mpi.is_root() && !f.checkpoint.empty()) {
      checkpoint = open_checkpoint(
          f.checkpoint, campaign_settings(setup, methods, mc, sweep ? &*sweep : nullptr), code, message);
      if (checkpoint && (checkpoint->runs_read() > 0 || checkpoint->dropped_truncated_line())) {
        std::cerr << "accelid: checkpoint '" << f.checkpoint << "': " << checkpoint->runs_read()
                  << " finished runs read, not run again"
                  << (checkpoint->dropped_truncated_line()
                          ? "; a truncated last line was dropped (its run is run again)"
                          : "")
                  << "\n";
      }
    }
    const auto [shared_code, shared_message] = mpi.share_status(code, message);
    if (shared_code != 0) throw CliError(shared_code, shared_message);
  }
  try {
    const std::unique_ptr<RunExecutor> executor = mpi.executor();
    const CampaignContext context{.executor = executor.get(), .store = checkpoint.get(), .point = 0};
    write_campaign(f, setup, methods, sweep, mc, context, mpi.is_root());
  } catch (const std::exception& e) {
    mpi.abort_if_shared(exit_code_of(e), e.what());
    throw;
  }
}

void write_campaign(const EvaluateFlags& f, const EvaluationSetup& setup, const std::vector<Method>& methods,
                    const std::optional<SweepSpec>& sweep, const MonteCarloOptions& mc,
                    const CampaignContext& context, bool root) {
  const auto progress = [&](const std::string& label) {
    return root ? terminal_progress(label, f.progress) : std::function<void(int, int)>{};
  };
  EvaluationReport report;
  report.settings = {.command = "evaluate",
                     .scenario_source = f.scenario,
                     .seed = f.seed,
                     .runs = f.runs,
                     .threads = f.threads,
                     .assignments = f.set};
  {
    const MethodFactory factory(setup.scenario, methods, setup.methods);
    report.evaluations.push_back(run_monte_carlo(factory, mc, progress("evaluate"), context));
  }
  if (sweep) {
    CampaignContext sweep_context = context;
    sweep_context.point = 1;
    report.sweep = run_sweep(setup, methods, *sweep, mc, progress("sweep " + sweep->key), sweep_context);
  }
  if (!root) return;
  std::cout << evaluation_markdown(report, f.runs, f.seed, sweep ? sweep->key : std::string());
  flush_standard_output();
  const std::string prefixes[] = {""};
  if (!f.output.empty()) write_report(f.output, report, prefixes, "", "evaluation.json");
}

}  // namespace

void add_evaluate_command(CLI::App& app) {
  auto f = std::make_shared<EvaluateFlags>();
  CLI::App* cmd =
      app.add_subcommand("evaluate", "Monte Carlo evaluation of the estimators on a simulated scenario");
  cmd->add_option("--scenario", f->scenario,
                  "Built-in scenario (default, hard, steps, survey, adverse) or a TOML file")
      ->capture_default_str();
  cmd->add_option("--runs", f->runs, "Number of seeded runs")->capture_default_str()->check(at_least(1));
  cmd->add_option("--seed", f->seed, "Base seed: run r uses seed + r")
      ->capture_default_str()
      ->check(seed_check());
  cmd->add_option("--methods", f->methods, "Comma-separated methods (kalman,lsq,adaline,...) or all")
      ->capture_default_str();
  cmd->add_option("--threads", f->threads, "Worker threads (0 = all cores); results do not depend on it")
      ->capture_default_str()
      ->check(at_least(0));
  cmd->add_option("--sweep", f->sweep, "Sweep one key, KEY=FROM:TO:STEPS (e.g. omega0_error=-0.05:0.05:11)");
  cmd->add_option("--set", f->set,
                  "Scenario or method key, KEY=VALUE (repeatable; omega0_error, xi_error, "
                  "window_periods, kalman_q_r, ... too)");
  cmd->add_option("-o,--output", f->output,
                  "Directory for evaluation.json, report.md, CSV curves and figures");
  cmd->add_option("--span-begin", f->span_begin,
                  "Evaluation span start, s (default: end of the first 2-period CRLB window)");
  cmd->add_option("--span-end", f->span_end, "Evaluation span end, s (default: the last sample)");
  cmd->add_option("--settling-threshold", f->settling_threshold,
                  "Settling threshold on the ensemble RMSE, signal units (default: 3 CRLB)");
  cmd->add_option(
      "--checkpoint", f->checkpoint,
      "Resumable campaign: append each finished run to FILE; runs already in FILE are not run again");
  cmd->add_flag(
      "--progress", f->progress,
      "Draw the progress line on stderr even when it is not a terminal (under mpirun: the ranks' stderr "
      "is a pipe)");
  cmd->add_option("--nav-lag", f->nav_lag,
                  "--scenario survey: the estimate's navigation lag, s, or auto (as accelid gravity)")
      ->capture_default_str();
  cmd->add_option("--filter", f->filter,
                  "--scenario survey: the survey filter, blackman:S|gaussian:S|none (as accelid gravity; "
                  "default: from --resolution)");
  cmd->add_option(
         "--resolution", f->resolution,
         "--scenario survey: half-wavelength resolution, m: a Blackman filter of 2 x this / the "
         "line's median speed, and from it the lsq/adaline window, kalman's q_r and adaptive's memory "
         "(unless --filter)")
      ->capture_default_str();
  cmd->add_option(
         "--estimator-delay", f->estimator_delay,
         "--scenario survey: auto (t - t_ref, or the measured response's centroid) | S: the row at t is "
         "reduced at t - S")
      ->capture_default_str();
  cmd->callback([f] { run_evaluate(*f); });
}

}  // namespace accelid::cli
