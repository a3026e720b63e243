// tests/adaptive_test_util.hpp: what the adaptive-estimator tests share (the simulator's true state, the
// wrong first guesses).
#pragma once

#include <cmath>
#include <cstddef>
#include <numbers>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/adaptive/adaptive_model.hpp"
#include "accelid/simulate/scenario.hpp"
#include "accelid/simulate/simulator.hpp"

namespace accelid::test {

/// One arcsecond in radians (the adaptive state is in internal units, radians).
inline constexpr double kArcsecRad = std::numbers::pi / 648000.0;

/// The simulator's state at t = 0 (scenario.hpp: a = A sin(phase), a' = A w0 cos(phase)), internal units.
inline adaptive::State true_initial_state(const Scenario& s) {
  const double amplitude = s.amplitude_deg * std::numbers::pi / 180.0;
  adaptive::State x;
  x << amplitude * std::sin(s.phase), amplitude * s.omega0 * std::cos(s.phase), s.alpha_p * kArcsecRad,
      s.omega0, s.xi, 0.0;
  return x;
}

/// First guesses 10 % high in w0 and 50 % low in xi.
inline Scenario wrong_guesses(Scenario s) {
  s.assumed_omega0 = 1.1 * s.omega0;
  s.assumed_xi = 0.5 * s.xi;
  return s;
}

/// The estimates of `alpha` stepped through `ekf`, one per sample.
inline std::vector<Estimate> run(AdaptiveEkf& ekf, const std::vector<double>& alpha) {
  std::vector<Estimate> out;
  out.reserve(alpha.size());
  for (const double value : alpha) out.push_back(ekf.step(value));
  return out;
}

/// BM_WorstStep's record (bench/worst_step_record.hpp), which triggers every deferred job of a bounded step:
/// the start-up or acquisition, an alpha_P step of 10", w0 +8 % at 400 s and a burst of 30 samples 600" off
/// at 700 s (past max_consecutive_outliers: the gate's recovery).
inline std::vector<double> every_job_record(Scenario& s, unsigned seed) {
  s = wrong_guesses(default_scenario());
  s.duration = 1000.0;
  s.alpha_p_step = 10.0;
  s.omega0_step = 0.08;
  s.omega0_step_time = 400.0;
  std::vector<double> alpha = simulate(s, seed).alpha;
  const auto burst = static_cast<std::size_t>(700.0 / s.dt);
  for (std::size_t k = burst; k < burst + 30; ++k) alpha[k] += 600.0;
  return alpha;
}

}  // namespace accelid::test
