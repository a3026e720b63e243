#include "accelid/evaluate/training_run.hpp"

#include <stdexcept>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/evaluate/training_windows.hpp"
#include "accelid/formats/scenario_toml.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid {

AdalineWeightsFile run_training(const TrainingRequest& r,
                                const std::function<CalibrationRecord()>& read_calibration,
                                const std::function<void(std::size_t)>& reference_changes,
                                const ProgressCallback& progress) {
  std::optional<Scenario> scenario;
  if (!r.scenario.empty()) {
    scenario = load_scenario(r.scenario);
    // The simulated records and the nominal parameters follow --equilibrium/--units (the weights file
    // records them, so they must be what the records were made with).
    if (!r.equilibrium.empty()) set_scenario_key(*scenario, "equilibrium", r.equilibrium);
    if (!r.units.empty()) set_scenario_key(*scenario, "units", r.units);
    scenario->validate();
  }
  // Nominal parameters: the flags, else the scenario's assumed ones.
  OscillatorParameters nominal = scenario ? scenario->assumed_parameters() : OscillatorParameters{};
  if (r.omega0) nominal.omega0 = *r.omega0;
  if (r.xi) nominal.xi = *r.xi;
  if (!scenario) {
    if (!r.omega0 || !r.xi) throw std::invalid_argument("--calibration needs the nominal --omega0 and --xi");
    nominal.equilibrium =
        parse_equilibrium(r.equilibrium.empty() ? "stable" : r.equilibrium, "--equilibrium");
    nominal.units = parse_angle_unit(r.units.empty() ? "arcsec" : r.units, "--units");
  }
  CalibrationRecord store;
  if (!scenario) {
    store = read_calibration();
    nominal.dt = store.dt;
  }
  nominal.validate();
  if (!r.window && !r.window_periods && nominal.equilibrium == Equilibrium::kUnstable) {
    throw std::invalid_argument(
        "--equilibrium unstable: there is no period to size the default 2-period window; give --window K");
  }
  const int window = r.window ? *r.window : lsq_window_from_periods(nominal, r.window_periods.value_or(2.0));
  AdalineWeightsFile file;
  file.training = r.training;
  file.training.stopping = parse_stopping_rule(r.stopping, "--stopping");
  if (r.sigma)
    file.training.sigma_dk = *r.sigma;
  else if (scenario)
    file.training.sigma_dk = arcsec_to_units(scenario->sigma, nominal.units);
  require_parameter(r.validation_fraction > 0.0 && r.validation_fraction < 1.0, "--validation-fraction",
                    r.validation_fraction, "must be in (0, 1)");

  SimulatedTrainingOptions sim;
  sim.records = r.records;
  sim.stride = r.stride;
  const TrainingSet all = training_windows(scenario, store, window, r.seed, sim, reference_changes);
  auto [training, validation] = all.split_tail(r.validation_fraction);
  file.init = parse_weight_init(r.init, "--init");
  file.weights = initial_weights(nominal, window, file.init);
  file.training.neurons &= training.neurons();
  file.result = AdalineTrainer(file.training).train(file.weights, training, validation, progress);
  file.nominal = nominal;
  file.training_windows = training.size();
  file.validation_windows = validation.size();
  return file;
}

}  // namespace accelid
