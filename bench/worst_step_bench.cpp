// The worst step of every method: the per-call time of step() over a record that triggers the start-up,
// re-acquisition, a detected change, gate recovery and LSQ's direct recomputation (the default element at
// 10 Hz, window 1257 samples, first guesses 10 % / 50 % off; an alpha_P step of 10"; w0 +8 % at 400 s; a
// burst of 30 samples 600" off at 700 s; 1000 s). Each benchmark iteration runs a fresh estimator over the
// whole record and times every call; a sample's time is the fastest of the iterations (so that preemption
// by the machine does not count, as for a real-time loop on a dedicated core). Counters, microseconds:
// worst_us (max over samples), p9999_us (99.99th percentile), median_us, worst_over_median; raw_max_us is
// the slowest single call of any iteration (preemption included). Run with --benchmark_repetitions=1.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "accelid/estimate/registry.hpp"
#include "accelid/estimate/window_fit/window_fit.hpp"
#include "accelid/simulate/simulator.hpp"
#include "worst_step_record.hpp"

namespace {

using accelid::bench::worst_step_record;
using accelid::bench::WorstStepRecord;

// Times every call of `make()`'s estimator over the record, iteration after iteration, and sets the counters.
template <typename Make>
void time_every_step(benchmark::State& state, Make make) {
  const WorstStepRecord& record = worst_step_record();
  const std::size_t n = record.alpha.size();
  std::vector<double> fastest(n, std::numeric_limits<double>::infinity());
  double raw_max = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    auto estimator = make(record);
    state.ResumeTiming();
    for (std::size_t k = 0; k < n; ++k) {
      const auto begin = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(estimator->step(record.alpha[k]));
      const auto end = std::chrono::steady_clock::now();
      const double us = std::chrono::duration<double, std::micro>(end - begin).count();
      fastest[k] = std::min(fastest[k], us);
      raw_max = std::max(raw_max, us);
    }
  }
  std::vector<double> sorted = fastest;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[n / 2];
  const double worst = sorted.back();
  state.counters["worst_us"] = worst;
  state.counters["p9999_us"] =
      sorted[std::min(n - 1, static_cast<std::size_t>(0.9999 * static_cast<double>(n)))];
  state.counters["median_us"] = median;
  state.counters["worst_over_median"] = worst / median;
  state.counters["raw_max_us"] = raw_max;
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

void BM_WorstStep(benchmark::State& state, accelid::Method method) {
  time_every_step(state, [method](const WorstStepRecord& record) {
    return accelid::make_estimator(method, record.scenario.assumed_parameters(),
                                   accelid::EstimatorSettings{});
  });
}

// The adaptive estimator without the per-step budget (AdaptiveEkf::kUnlimitedBudget, `--step-budget 0`): every
// deferred job in the step that starts it. The registry's (BM_WorstStep/adaptive) has the default budget.
void BM_WorstStepAdaptiveUnlimited(benchmark::State& state) {
  time_every_step(state, [](const WorstStepRecord& record) {
    return std::make_unique<accelid::AdaptiveEkf>(record.scenario.assumed_parameters(),
                                                  accelid::AdaptiveEkf::Options{},
                                                  accelid::AdaptiveEkf::kUnlimitedBudget);
  });
}

// The window fit without the per-step budget (`--sweep-budget 0`): the acquisition in the step that fills the
// window. The registry's (BM_WorstStep/window-fit) has the default budget.
void BM_WorstStepWindowFitUnlimited(benchmark::State& state) {
  time_every_step(state, [](const WorstStepRecord& record) {
    accelid::WindowFit::Options options;
    options.sweep_budget = 0;
    return std::make_unique<accelid::WindowFit>(record.scenario.assumed_parameters(), options);
  });
}

// BM_WorstStep/<method> for every method of the registry, and the two without a budget.
[[maybe_unused]] const bool kRegistered = [] {
  for (const accelid::Method method : accelid::all_methods()) {
    const std::string name = "BM_WorstStep/" + std::string(accelid::to_string(method));
    benchmark::RegisterBenchmark(name.c_str(), BM_WorstStep, method)
        ->Iterations(3)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("BM_WorstStep/adaptive-unlimited", BM_WorstStepAdaptiveUnlimited)
      ->Iterations(3)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_WorstStep/window-fit-unlimited", BM_WorstStepWindowFitUnlimited)
      ->Iterations(3)
      ->Unit(benchmark::kMillisecond);
  return true;
}();

}  // namespace
