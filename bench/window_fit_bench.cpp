// Benchmarks of the sliding window fit (window_fit.hpp) on the default scenario (docs/theory.md 5.3: dt = 0.1 s,
// 600 s, A = 0.5 deg, sigma = 1"); BM_WindowFitStep at a 1257-sample window (2 periods of w0 = 0.1 rad/s at 10 Hz),
// BM_WindowFitRecord with the default window (2 damped periods of the first guess).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>

#include "accelid/estimate/window_fit/window_fit.hpp"
#include "accelid/simulate/simulator.hpp"

namespace {

constexpr std::uint64_t kSeed = 20260701;

// Steady-state cost of the tracking step: the window is full, the fit acquired and the deferred replay caught
// up before the timed loop, which then steps a record long enough (3000 s) that the timed samples rarely reach
// its end; there (a jump back to the record's start) the fit is reset and re-acquired outside the timing.
// Counter window: K.
void catch_up(accelid::WindowFit& fit, const accelid::SimulatedRecord& record, std::size_t& i) {
  fit.reset();
  i = 0;
  while (
      i < record.size() &&
      (i < static_cast<std::size_t>(fit.window()) + 1 || fit.lag() > 0 || !std::isfinite(fit.theta()(0)))) {
    benchmark::DoNotOptimize(fit.step(record.alpha[i++]));
  }
}

void BM_WindowFitStep(benchmark::State& state) {
  accelid::Scenario s = accelid::default_scenario();
  s.duration = 3000.0;
  const accelid::SimulatedRecord record = accelid::simulate(s, kSeed);
  accelid::WindowFit fit(s.assumed_parameters(),
                         {.window = 1257, .iterations = static_cast<int>(state.range(0))});
  std::size_t i = 0;
  catch_up(fit, record, i);
  if (i >= record.size()) {
    state.SkipWithError("the window fit acquired no fit on the record");
    return;
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(fit.step(record.alpha[i]));
    if (++i == record.size()) {
      state.PauseTiming();
      catch_up(fit, record, i);
      if (i >= record.size()) i = 0;  // (the same record acquired before: not reached)
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["window"] = fit.window();
}
BENCHMARK(BM_WindowFitStep)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

// Whole records with the defaults, a fresh estimator per record: the acquisition is in the cost per sample.
void BM_WindowFitRecord(benchmark::State& state) {
  const accelid::Scenario s = accelid::default_scenario();
  const accelid::SimulatedRecord record = accelid::simulate(s, kSeed);
  for (auto _ : state) {
    accelid::WindowFit fit(s.assumed_parameters(), {});
    for (const double value : record.alpha) benchmark::DoNotOptimize(fit.step(value));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(record.size()));
}
BENCHMARK(BM_WindowFitRecord)->Unit(benchmark::kMillisecond);

}  // namespace
