// Benchmarks of the self-calibrating estimator: samples/s of the EKF step, of the start-up fit
// and of the fixed-interval smoother, on the default scenario (docs/theory.md 5.3: dt = 0.1 s, 600 s, A = 0.5 deg,
// sigma = 1") with first guesses 10 % off in w0 and 50 % off in xi.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <span>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/adaptive/adaptive_fit.hpp"
#include "accelid/estimate/adaptive/adaptive_smoother.hpp"
#include "accelid/simulate/simulator.hpp"

namespace {

constexpr std::uint64_t kSeed = 20260701;

accelid::Scenario wrong_guess_scenario() {
  accelid::Scenario s = accelid::default_scenario();
  s.assumed_omega0 = 1.1 * s.omega0;
  s.assumed_xi = 0.5 * s.xi;
  return s;
}

const accelid::SimulatedRecord& default_record() {
  static const accelid::SimulatedRecord record = accelid::simulate(wrong_guess_scenario(), kSeed);
  return record;
}

// Steady-state cost per sample: the filter is started (start-up fit done) before the timed loop, which then
// feeds the record over and over.
void BM_AdaptiveEkfStep(benchmark::State& state) {
  const auto& record = default_record();
  accelid::AdaptiveEkf ekf(record.scenario.assumed_parameters());
  std::size_t i = 0;
  while (!ekf.started()) benchmark::DoNotOptimize(ekf.step(record.alpha[i++]));
  for (auto _ : state) {
    benchmark::DoNotOptimize(ekf.step(record.alpha[i]));
    if (++i == record.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AdaptiveEkfStep);

// The tracking estimator with its defaults (alpha_P memory 2 damped periods: 1257 samples of the default
// scenario; change detector on), amortised over whole records: each iteration starts a fresh filter, so
// the start-up fit and the re-read of its window are in the cost per sample. Counter memory_samples: N.
void BM_AdaptiveTrackingStep(benchmark::State& state) {
  accelid::Scenario s = accelid::default_scenario();
  s.alpha_p_step = 10.0;  // one change per record: the detector's path is in the cost too
  const accelid::SimulatedRecord record = accelid::simulate(s, kSeed);
  double memory = 0.0;
  for (auto _ : state) {
    accelid::AdaptiveEkf ekf(s.assumed_parameters());
    for (const double value : record.alpha) benchmark::DoNotOptimize(ekf.step(value));
    memory = ekf.memory_samples();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(record.size()));
  state.counters["memory_samples"] = memory;
}
BENCHMARK(BM_AdaptiveTrackingStep)->Unit(benchmark::kMillisecond);

// A record whose w0 jumps by 8 % mid-way, defaults: the start-up check, the refit after the sustained
// mismatch and the second start-up are in the cost per sample.
void BM_AdaptiveReacquisition(benchmark::State& state) {
  accelid::Scenario s = accelid::default_scenario();
  s.omega0_step = 0.08;
  const accelid::SimulatedRecord record = accelid::simulate(s, kSeed);
  long reacquisitions = 0;
  for (auto _ : state) {
    accelid::AdaptiveEkf ekf(s.assumed_parameters());
    for (const double value : record.alpha) benchmark::DoNotOptimize(ekf.step(value));
    reacquisitions = ekf.reacquisitions();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(record.size()));
  state.counters["reacquisitions"] = static_cast<double>(reacquisitions);
}
BENCHMARK(BM_AdaptiveReacquisition)->Unit(benchmark::kMillisecond);

// The one-off work at the end of the start-up: search + Levenberg-Marquardt on the window, per call.
void BM_AdaptiveStartupFit(benchmark::State& state) {
  const auto& record = default_record();
  accelid::AdaptiveEkf ekf(record.scenario.assumed_parameters());
  const std::span<const double> window(record.alpha.data(), ekf.startup_samples());
  for (auto _ : state) benchmark::DoNotOptimize(ekf.initialise_from(window));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(window.size()));
}
BENCHMARK(BM_AdaptiveStartupFit)->Unit(benchmark::kMillisecond);

// A whole record through the real-time filter, start-up included: the average per-sample cost.
void BM_AdaptiveEkfRecord(benchmark::State& state) {
  const auto& record = default_record();
  for (auto _ : state) {
    accelid::AdaptiveEkf ekf(record.scenario.assumed_parameters());
    for (const double alpha : record.alpha) benchmark::DoNotOptimize(ekf.step(alpha));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(record.size()));
}
BENCHMARK(BM_AdaptiveEkfRecord)->Unit(benchmark::kMillisecond);

void BM_AdaptiveSmoother(benchmark::State& state) {
  const auto& record = default_record();
  const accelid::AdaptiveSmoother smoother(record.scenario.assumed_parameters());
  for (auto _ : state) benchmark::DoNotOptimize(smoother.run(record.alpha));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(record.size()));
}
BENCHMARK(BM_AdaptiveSmoother)->Unit(benchmark::kMillisecond);

// The batch fit of the whole record (the smoother's reference).
void BM_AdaptiveBatchFit(benchmark::State& state) {
  const auto& record = default_record();
  accelid::AdaptiveFitter fitter(record.scenario.assumed_parameters());
  for (auto _ : state) benchmark::DoNotOptimize(fitter.fit(record.alpha));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(record.size()));
}
BENCHMARK(BM_AdaptiveBatchFit)->Unit(benchmark::kMillisecond);

}  // namespace
