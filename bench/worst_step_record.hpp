// bench/worst_step_record.hpp: the record of BM_WorstStep (worst_step_bench.cpp) and of the worst step's
// instruction count (instructions.cpp, scripts/callgrind-worst-step): the default element at 10 Hz for 1000 s,
// first guesses 10 % / 50 % off, an alpha_P step of 10", w0 +8 % at 400 s and a burst of 30 samples 600" off
// at 700 s, so that the start-up, a re-acquisition, detected changes, gate recovery and LSQ's direct
// recomputation all run.
#pragma once

#include <cstddef>
#include <vector>

#include "accelid/simulate/simulator.hpp"

namespace accelid::bench {

struct WorstStepRecord {
  Scenario scenario;
  std::vector<double> alpha;
};

inline const WorstStepRecord& worst_step_record() {
  static const WorstStepRecord record = [] {
    WorstStepRecord r;
    Scenario& s = r.scenario;
    s = default_scenario();
    s.assumed_omega0 = 1.1 * s.omega0;
    s.assumed_xi = 0.5 * s.xi;
    s.duration = 1000.0;
    s.alpha_p_step = 10.0;
    s.omega0_step = 0.08;
    s.omega0_step_time = 400.0;
    r.alpha = simulate(s, 20260712).alpha;
    const auto burst = static_cast<std::size_t>(700.0 / s.dt);
    for (std::size_t k = burst; k < burst + 30; ++k) r.alpha[k] += 600.0;
    return r;
  }();
  return record;
}

}  // namespace accelid::bench
