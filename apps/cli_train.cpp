// accelid train: Widrow-Hoff training of the ADALINE from a calibration record or from the simulator.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>

#include "cli_common.hpp"
#include "accelid/estimate/adaline/adaline_options_table.hpp"
#include "option_owners.hpp"
#include "accelid/formats/scenario_toml.hpp"
#include "accelid/estimate/adaline/adaline_training.hpp"
#include "accelid/evaluate/calibration_training.hpp"
#include "accelid/evaluate/training_windows.hpp"
#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/io/signal_reader.hpp"
#include "accelid/formats/weights_json.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid::cli {
namespace {

struct TrainFlags {
  std::string calibration;  // CSV with t, alpha, alpha_p_true [, alpha_c_true, alpha_s_true]
  std::string scenario;  // or: a scenario to simulate
  std::optional<double> omega0, xi, dt, sigma;
  std::string equilibrium, units;  // "" = not given: stable, arcsec (or the scenario's)
  std::optional<int> window;
  std::optional<double> window_periods;
  std::string init = "lsq";
  std::string time_col = "t", signal_col = "alpha";
  std::size_t records = 20, stride = 10;
  std::uint64_t seed = 1000;
  double validation_fraction = 0.2;
  TrainingOptions training;
  std::string stopping = "validation";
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

void train(TrainFlags f);

void run_train(const TrainFlags& f) {
  try {
    train(f);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(with_flag_names(e.what(), kTrainFieldFlags));  // q_r -> --q-r style
  }
}

void train(TrainFlags f) {
  if (f.output.empty()) throw CliError(kExitUsage, "give the weights file to write: -o weights.json");
  refuse_output_over_input(f.output, {f.calibration, f.scenario});
  if (f.calibration.empty() == f.scenario.empty()) {
    throw CliError(
        kExitUsage,
        "give exactly one source of training data: --calibration FILE.csv or --scenario NAME|FILE");
  }
  std::optional<Scenario> scenario;
  if (!f.scenario.empty()) {
    scenario = load_scenario(f.scenario);
    // The simulated records and the nominal parameters follow --equilibrium/--units (the weights file
    // records them, so they must be what the records were made with).
    if (!f.equilibrium.empty()) set_scenario_key(*scenario, "equilibrium", f.equilibrium);
    if (!f.units.empty()) set_scenario_key(*scenario, "units", f.units);
    scenario->validate();
  }
  // Nominal parameters: the flags, else the scenario's assumed ones.
  OscillatorParameters nominal = scenario ? scenario->assumed_parameters() : OscillatorParameters{};
  if (f.omega0) nominal.omega0 = *f.omega0;
  if (f.xi) nominal.xi = *f.xi;
  if (!scenario) {
    if (!f.omega0 || !f.xi) throw CliError(kExitUsage, "--calibration needs the nominal --omega0 and --xi");
    nominal.equilibrium =
        parse_equilibrium(f.equilibrium.empty() ? "stable" : f.equilibrium, "--equilibrium");
    nominal.units = parse_angle_unit(f.units.empty() ? "arcsec" : f.units, "--units");
  }
  CalibrationRecord store;
  if (!scenario) {
    store = read_calibration(f);
    nominal.dt = store.dt;
  }
  nominal.validate();
  if (!f.window && !f.window_periods && nominal.equilibrium == Equilibrium::kUnstable) {
    throw CliError(
        kExitUsage,
        "--equilibrium unstable: there is no period to size the default 2-period window; give --window K");
  }
  const int window = f.window ? *f.window : lsq_window_from_periods(nominal, f.window_periods.value_or(2.0));
  f.training.stopping = parse_stopping_rule(f.stopping, "--stopping");
  if (f.sigma)
    f.training.sigma_dk = *f.sigma;
  else if (scenario)
    f.training.sigma_dk = arcsec_to_units(scenario->sigma, nominal.units);
  require_parameter(f.validation_fraction > 0.0 && f.validation_fraction < 1.0, "--validation-fraction",
                    f.validation_fraction, "must be in (0, 1)");

  SimulatedTrainingOptions sim;
  sim.records = f.records;
  sim.stride = f.stride;
  const TrainingSet all = training_windows(scenario, store, window, f.seed, sim, [](std::size_t changes) {
    std::fprintf(stderr,
                 "accelid: %zu training windows skipped: the reference alpha_p_true changes within them "
                 "(a constant-coefficient estimator cannot fit a window in which alpha_P changes)\n",
                 changes);
  });
  auto [training, validation] = all.split_tail(f.validation_fraction);
  AdalineWeights weights = initial_weights(nominal, window, parse_weight_init(f.init, "--init"));
  f.training.neurons &= training.neurons();
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const TrainingResult result =
      AdalineTrainer(f.training)
          .train(weights, training, validation, tty ? ProgressCallback(print_progress) : ProgressCallback{});
  if (tty) std::fputc('\n', stderr);

  AdalineWeightsFile file;
  file.nominal = nominal;
  file.init = parse_weight_init(f.init, "--init");
  file.training = f.training;
  file.training_windows = training.size();
  file.validation_windows = validation.size();
  file.result = result;
  file.weights = weights;
  write_file_atomically(f.output, weights_to_json(file));
  std::fprintf(stderr,
               "trained %d epochs (%zu updates) on %zu windows: %s; validation MSE %.4g (bound %.4g)\n",
               result.epochs, result.updates, training.size(), std::string(to_string(result.reason)).c_str(),
               result.validation_mse, result.bound);
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto f = std::make_shared<TrainFlags>();
  CLI::App* cmd =
      app.add_subcommand("train", "Train the ADALINE (Widrow-Hoff) and write a weights JSON file");
  cmd->add_option("--calibration", f->calibration,
                  "Calibration CSV: t, alpha, alpha_p_true [, alpha_c_true, alpha_s_true]");
  cmd->add_option("--scenario", f->scenario,
                  "Or: simulate training records of this scenario (default, hard, FILE)");
  cmd->add_option("--omega0", f->omega0,
                  "Nominal w0, rad/s (start weights; default: the scenario's assumed one)");
  cmd->add_option("--xi", f->xi, "Nominal xi, 1/s");
  cmd->add_option("--dt", f->dt, "Sampling interval of the calibration record, s (default: its first step)");
  cmd->add_option("--equilibrium", f->equilibrium, "stable | unstable (default: stable, or the scenario's)")
      ->check(CLI::IsMember({"stable", "unstable"}));
  cmd->add_option("--units", f->units, "Units of the signal (default: arcsec, or the scenario's)")
      ->check(CLI::IsMember({"rad", "deg", "arcsec"}));
  cmd->add_option("--window", f->window, "K, samples (default: 2 periods)");
  cmd->add_option("--window-periods", f->window_periods, "K in damped periods");
  cmd->add_option("--init", f->init, "Start weights: lsq | zero")->capture_default_str();
  cmd->add_option("--time-col", f->time_col, "Time column of the calibration CSV")->capture_default_str();
  cmd->add_option("--signal-col", f->signal_col, "Signal column of the calibration CSV")
      ->capture_default_str();
  cmd->add_option("--records", f->records, "Simulated training records")
      ->capture_default_str()
      ->check(at_least(1));
  cmd->add_option("--stride", f->stride, "Samples between consecutive training windows")
      ->capture_default_str()
      ->check(at_least(1));
  cmd->add_option("--seed", f->seed, "First seed of the simulated records")
      ->capture_default_str()
      ->check(seed_check());
  cmd->add_option("--validation-fraction", f->validation_fraction, "Share of windows held out")
      ->capture_default_str();
  cmd->add_option("--stopping", f->stopping, "validation (default, sound) | paper (eq. 22)")
      ->capture_default_str()
      ->check(CLI::IsMember({"validation", "paper"}));
  // gamma (the training gain, --training-gamma), eps, max_epochs, patience, ...: from the option table
  // (adaline_options_table.hpp); --sigma by hand (not given: the scenario's).
  TableOptions training_options;
  training_options.add<TrainingOptions>(kTrainingOptionRows, f->training, {"--sigma"});
  training_options.declare(*cmd, {}, {});
  cmd->add_option("--sigma", f->sigma, "Sensor noise std sigma_DK, signal units (default: the scenario's)");
  cmd->add_option("-o,--output", f->output, "Weights JSON file to write")->required();
  cmd->callback([f, cmd] {
    if (f->calibration.empty() != f->scenario.empty()) {
      refuse_foreign_options(*cmd, f->scenario.empty() ? "--calibration" : "--scenario", kTrainOptionOwners,
                             "");
    }
    run_train(*f);
  });
}

}  // namespace accelid::cli
