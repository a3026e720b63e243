// accelid/simulate/simulator.hpp: the nonlinear SE simulator (scenario.hpp has the equations).
//
// Integration: Boost.Odeint's Dormand-Prince 5(4) with error control (abs 1e-14 rad, rel 1e-12) and dense
// output, evaluated exactly at the sample times t_i = i dt. Noise: std::mt19937_64 seeded by `seed`; each
// disturbance has its own stream derived from the seed, so switching one on does not change the others.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "accelid/simulate/scenario.hpp"

namespace accelid {

/// A simulated record, column by column, all angles in `scenario.units`.
struct SimulatedRecord {
  Scenario scenario;
  std::uint64_t seed = 0;
  std::vector<double> t;  ///< s
  std::vector<double> alpha;  ///< the measured angle alpha* (NaN at dropouts)
  std::vector<double> alpha_p_true;  ///< equilibrium reading alpha_P(t) + R_th(t): what an estimator can see
  std::vector<double> alpha_p_accel_true;  ///< alpha_P(t) alone (the acceleration part)
  std::vector<double> alpha_zm_true;  ///< the oscillation a(t) of equation (1)
  std::vector<double> alpha_c_true;  ///< current-time amplitudes of a (types.hpp), with w0(t), xi
  std::vector<double> alpha_s_true;
  std::vector<double> omega0_true;  ///< w0(t), rad/s
  std::vector<double> xi_true;  ///< xi, 1/s
  std::vector<double> noise_true;  ///< white + coloured + outliers + quantisation error (what is left)
  std::vector<double> accel_true;  ///< a(t) in accel_units; empty unless the scenario has an accel_model

  std::size_t size() const noexcept { return t.size(); }
};

/// Simulates `scenario` (validated first; throws std::invalid_argument on a bad key).
SimulatedRecord simulate(const Scenario& scenario, std::uint64_t seed);

/// As above, with the acceleration profile a(t) (accel_units) given instead of accel/accel_step/
/// accel_positions: e.g. the specific force along a simulated survey line (evaluate/survey.hpp). The scenario
/// must have an accel_model (std::invalid_argument otherwise).
SimulatedRecord simulate(const Scenario& scenario, std::uint64_t seed,
                         const std::function<double(double)>& acceleration);

}  // namespace accelid
