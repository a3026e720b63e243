// Simulator throughput on the built-in scenarios (items/s = samples/s).
#include <benchmark/benchmark.h>

#include "accelid/simulate/simulator.hpp"

namespace {

void BM_SimulateDefault(benchmark::State& state) {
  const accelid::Scenario scenario = accelid::default_scenario();
  std::uint64_t seed = 1;
  for (auto _ : state) benchmark::DoNotOptimize(accelid::simulate(scenario, seed++).alpha.data());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(scenario.sample_count()));
}
BENCHMARK(BM_SimulateDefault)->Unit(benchmark::kMillisecond);

void BM_SimulateHard(benchmark::State& state) {
  const accelid::Scenario scenario = accelid::hard_scenario();
  std::uint64_t seed = 1;
  for (auto _ : state) benchmark::DoNotOptimize(accelid::simulate(scenario, seed++).alpha.data());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(scenario.sample_count()));
}
BENCHMARK(BM_SimulateHard)->Unit(benchmark::kMillisecond);

}  // namespace
