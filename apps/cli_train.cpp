// accelid train: Widrow-Hoff training of the ADALINE from a calibration record or from the simulator.
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <optional>

#include "cli_common.hpp"
#include "accelid/estimate/adaline/adaline_options_table.hpp"
#include "option_owners.hpp"
#include "accelid/evaluate/training_run.hpp"
#include "accelid/formats/weights_json.hpp"

namespace accelid::cli {
namespace {

struct TrainFlags {
  std::string calibration;  // CSV with t, alpha, alpha_p_true [, alpha_c_true, alpha_s_true]
  std::optional<double> dt;
  std::string time_col = "t", signal_col = "alpha";
  TrainingRequest request;  // or: request.scenario, a scenario to simulate
  std::string output;
};

/// Reads the calibration CSV (evaluate/calibration_training.hpp).
CalibrationRecord read_calibration(const TrainFlags& f) {
  require_readable_file(f.calibration);
  std::ifstream in(f.calibration, std::ios::binary);
  if (!in) throw CliError(kExitIo, "cannot read '" + f.calibration + "'");
  return read_calibration_record(in, f.calibration, f.time_col, f.signal_col, f.dt);
}

void print_progress(const TrainingProgress& p) {
  std::fprintf(stderr, "\repoch %4d  updates %9zu  train MSE %.4g  validation MSE %.4g  bound %.4g   ",
               p.epoch, p.updates, p.train_mse, p.validation_mse, p.bound);
  std::fflush(stderr);
}

void train(const TrainFlags& f);

void run_train(const TrainFlags& f) {
  try {
    train(f);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(with_flag_names(e.what(), kTrainFieldFlags));  // q_r -> --q-r style
  }
}

void train(const TrainFlags& f) {
  if (f.output.empty()) throw CliError(kExitUsage, "give the weights file to write: -o weights.json");
  refuse_output_over_input(f.output, {f.calibration, f.request.scenario});
  if (f.calibration.empty() == f.request.scenario.empty()) {
    throw CliError(
        kExitUsage,
        "give exactly one source of training data: --calibration FILE.csv or --scenario NAME|FILE");
  }
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const AdalineWeightsFile file = run_training(
      f.request, [&f] { return read_calibration(f); },
      [](std::size_t changes) {
        std::fprintf(stderr,
                     "accelid: %zu training windows skipped: the reference alpha_p_true changes within them "
                     "(a constant-coefficient estimator cannot fit a window in which alpha_P changes)\n",
                     changes);
      },
      tty ? ProgressCallback(print_progress) : ProgressCallback{});
  if (tty) std::fputc('\n', stderr);
  write_file_atomically(f.output, weights_to_json(file));
  const TrainingResult& result = file.result;
  std::fprintf(stderr,
               "trained %d epochs (%zu updates) on %zu windows: %s; validation MSE %.4g (bound %.4g)\n",
               result.epochs, result.updates, file.training_windows,
               std::string(to_string(result.reason)).c_str(), result.validation_mse, result.bound);
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto f = std::make_shared<TrainFlags>();
  CLI::App* cmd =
      app.add_subcommand("train", "Train the ADALINE (Widrow-Hoff) and write a weights JSON file");
  cmd->add_option("--calibration", f->calibration,
                  "Calibration CSV: t, alpha, alpha_p_true [, alpha_c_true, alpha_s_true]");
  cmd->add_option("--scenario", f->request.scenario,
                  "Or: simulate training records of this scenario (default, hard, FILE)");
  cmd->add_option("--omega0", f->request.omega0,
                  "Nominal w0, rad/s (start weights; default: the scenario's assumed one)");
  cmd->add_option("--xi", f->request.xi, "Nominal xi, 1/s");
  cmd->add_option("--dt", f->dt, "Sampling interval of the calibration record, s (default: its first step)");
  cmd->add_option("--equilibrium", f->request.equilibrium,
                  "stable | unstable (default: stable, or the scenario's)")
      ->check(CLI::IsMember({"stable", "unstable"}));
  cmd->add_option("--units", f->request.units, "Units of the signal (default: arcsec, or the scenario's)")
      ->check(CLI::IsMember({"rad", "deg", "arcsec"}));
  cmd->add_option("--window", f->request.window, "K, samples (default: 2 periods)");
  cmd->add_option("--window-periods", f->request.window_periods, "K in damped periods");
  cmd->add_option("--init", f->request.init, "Start weights: lsq | zero")->capture_default_str();
  cmd->add_option("--time-col", f->time_col, "Time column of the calibration CSV")->capture_default_str();
  cmd->add_option("--signal-col", f->signal_col, "Signal column of the calibration CSV")
      ->capture_default_str();
  cmd->add_option("--records", f->request.records, "Simulated training records")
      ->capture_default_str()
      ->check(at_least(1));
  cmd->add_option("--stride", f->request.stride, "Samples between consecutive training windows")
      ->capture_default_str()
      ->check(at_least(1));
  cmd->add_option("--seed", f->request.seed, "First seed of the simulated records")
      ->capture_default_str()
      ->check(seed_check());
  cmd->add_option("--validation-fraction", f->request.validation_fraction, "Share of windows held out")
      ->capture_default_str();
  cmd->add_option("--stopping", f->request.stopping, "validation (default, sound) | paper (eq. 22)")
      ->capture_default_str()
      ->check(CLI::IsMember({"validation", "paper"}));
  // gamma (the training gain, --training-gamma), eps, max_epochs, patience, ...: from the option table
  // (adaline_options_table.hpp); --sigma by hand (not given: the scenario's).
  TableOptions training_options;
  training_options.add<TrainingOptions>(kTrainingOptionRows, f->request.training, {"--sigma"});
  training_options.declare(*cmd, {}, {});
  cmd->add_option("--sigma", f->request.sigma,
                  "Sensor noise std sigma_DK, signal units (default: the scenario's)");
  cmd->add_option("-o,--output", f->output, "Weights JSON file to write")->required();
  cmd->callback([f, cmd] {
    if (f->calibration.empty() != f->request.scenario.empty()) {
      refuse_foreign_options(*cmd, f->request.scenario.empty() ? "--calibration" : "--scenario",
                             kTrainOptionOwners, "");
    }
    run_train(*f);
  });
}

}  // namespace accelid::cli
