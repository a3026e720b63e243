// bench/kalman_bench.cpp: cost of one KalmanFilter::step, per state model (items_per_second = samples/s).
//
// The default scenario's record (bench_util.hpp), stable equilibrium, closed-form Phi, random walks on R and on
// the oscillation switched on (so the Q path is exercised) and the gate on (its test is on every sample).
// Arg 0: every sample finite; Arg 1: every 8th sample a gap (predict only), as in a record with dropouts.
// The counter ok_fraction is the share of samples that took the full update.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/model/parameters.hpp"
#include "bench_util.hpp"

namespace {

using accelid::KalmanFilter;
using accelid::StateModel;

void run_steps(benchmark::State& state, StateModel model) {
  KalmanFilter filter(accelid::OscillatorParameters{}, accelid::bench::kalman_options(model));
  const std::vector<double> input = accelid::bench::default_record(state.range(0) != 0 ? 8 : 0);
  // One untimed pass: the share of samples that took the full update (kOk), shown as a counter so that a
  // signal the model does not explain (rejected by the gate: the cheap path) cannot go unnoticed.
  std::int64_t ok = 0;
  for (const double x : input) ok += filter.step(x).status == accelid::Status::kOk ? 1 : 0;
  filter.reset();
  std::size_t i = 0;
  for (auto _ : state) {
    const accelid::Estimate e = filter.step(input[i]);
    benchmark::DoNotOptimize(e);
    if (++i == input.size()) {  // the next pass is a new release
      i = 0;
      filter.reset();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["ok_fraction"] = static_cast<double>(ok) / static_cast<double>(input.size());
}

/// Approach 2: x = [alpha, alpha', R], C = [1 0 0].
void BM_KalmanOde(benchmark::State& state) { run_steps(state, StateModel::kOde); }
BENCHMARK(BM_KalmanOde)->Arg(0)->Arg(1);

/// Approach 1: x = [alpha_ZM, R, beta~], C = [1 1 0] (run in the internal coordinates, same cost).
void BM_KalmanPrecession(benchmark::State& state) { run_steps(state, StateModel::kPrecession); }
BENCHMARK(BM_KalmanPrecession)->Arg(0)->Arg(1);

}  // namespace

namespace {

/// The timed step, step(alpha, dt), on steps that jitter by 3 % of dt: Phi(dt) and Q(dt) are computed per sample
/// (kalman_filter.hpp, "Time steps"), the price of using a jittered record's actual sample times.
void BM_KalmanOdeTimed(benchmark::State& state) {
  KalmanFilter filter(accelid::OscillatorParameters{}, accelid::bench::kalman_options(StateModel::kOde));
  const std::vector<double> input = accelid::bench::default_record(0);
  std::vector<double> steps(input.size());
  std::uint64_t z = 12345;
  for (double& h : steps) {  // a cheap deterministic +/- 3 % spread (the cost does not depend on its shape)
    z = z * 6364136223846793005ULL + 1442695040888963407ULL;
    h = 0.1 * (1.0 + 0.06 * (static_cast<double>(z >> 11) * 0x1.0p-53 - 0.5));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const accelid::Estimate e = filter.step(input[i], steps[i]);
    benchmark::DoNotOptimize(e);
    if (++i == input.size()) {
      i = 0;
      filter.reset();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_KalmanOdeTimed);

}  // namespace
