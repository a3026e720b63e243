// bench/evaluate_bench.cpp: the Monte Carlo driver on 1 and 2 threads (the speed-up of the thread pool).
//
// One iteration = 8 runs of the default scenario (600 s at 10 Hz, 6001 samples) through the Kalman filter
// and the sliding LSQ (K = 1258), simulation included. Real time is measured (UseRealTime), because the work
// happens on the pool's threads; the speed-up of 2 threads is the ratio of the two rows' times (ideally 2 on
// two idle cores; less when the cores are shared). items_per_second counts runs. The results are identical
// for both rows (tests/evaluate_monte_carlo_test.cpp), only the time differs.
#include <benchmark/benchmark.h>

#include "accelid/evaluate/heap_tuning.hpp"
#include "accelid/evaluate/monte_carlo.hpp"

namespace {

/// The allocator setting of the `accelid` CLI (evaluate/heap_tuning.hpp): freed memory stays in each thread's heap,
/// so the runs do not page-fault (which serialises two threads in the kernel). Without it the 2-thread row is ~8 %
/// slower. It is set at start-up, so it holds for every benchmark of accelid_bench, as the CLI's setting holds for
/// every command.
[[maybe_unused]] const bool kAllocatorAsInTheCli = accelid::keep_freed_memory_in_heaps();

void BM_MonteCarloThreads(benchmark::State& state) {
  const accelid::MethodFactory factory(accelid::default_scenario(),
                                       {accelid::Method::kKalman, accelid::Method::kLsq});
  accelid::MonteCarloOptions options;
  options.runs = 8;
  options.threads = static_cast<int>(state.range(0));
  options.keep_curves = false;
  for (auto _ : state) {
    const accelid::MonteCarloResult result = accelid::run_monte_carlo(factory, options);
    benchmark::DoNotOptimize(result.methods.front().alpha_p.sum);
  }
  state.SetItemsProcessed(state.iterations() * options.runs);
  state.counters["threads"] = static_cast<double>(options.threads);
}
BENCHMARK(BM_MonteCarloThreads)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
