// bench/kalman_bench.cpp: cost of one KalmanFilter::step, per state model (items_per_second = samples/s).
//
// The default element at 10 Hz (MODEL.md 4.2), stable equilibrium, closed-form Phi, random walks on R and on
// the oscillation switched on (so the Q path is exercised) and the gate on (its test is on every sample).
// Arg 0: every sample finite; Arg 1: every 8th sample a gap (predict only), as in a record with dropouts.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "accelid/estimate/kalman_filter.hpp"
#include "accelid/model/parameters.hpp"

namespace {

using accelid::KalmanFilter;
using accelid::StateModel;

constexpr std::size_t kSignalLength = 8192;  // a power of two: the index wraps with a mask

/// A noisy oscillation around 100" (the default element at 10 Hz), with every 8th sample NaN if asked.
std::vector<double> signal(bool with_gaps) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double w = std::sqrt(0.1 * 0.1 - 0.005 * 0.005);
  std::vector<double> s(kSignalLength);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double t = 0.1 * static_cast<double>(i);
    s[i] = 100.0 + 1800.0 * std::sin(w * t + 0.7) + noise(rng);
    if (with_gaps && i % 8 == 7) s[i] = accelid::kNaN;
  }
  return s;
}

void run_steps(benchmark::State& state, StateModel model) {
  KalmanFilter filter(accelid::OscillatorParameters{},
                      {.model = model, .sigma = 1.0, .q_r = 1e-4, .q_osc = 1e-6, .gate_chi2 = 30.0});
  const std::vector<double> input = signal(state.range(0) != 0);
  for (const double x : input) filter.step(x);  // past the prior-dominated start
  std::size_t i = 0;
  for (auto _ : state) {
    const accelid::Estimate e = filter.step(input[i]);
    benchmark::DoNotOptimize(e);
    i = (i + 1) & (kSignalLength - 1);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

/// Approach 2: x = [alpha, alpha', R], C = [1 0 0].
void BM_KalmanOde(benchmark::State& state) { run_steps(state, StateModel::kOde); }
BENCHMARK(BM_KalmanOde)->Arg(0)->Arg(1);

/// Approach 1: x = [alpha_ZM, R, beta~], C = [1 1 0] (run in the internal coordinates, same cost).
void BM_KalmanPrecession(benchmark::State& state) { run_steps(state, StateModel::kPrecession); }
BENCHMARK(BM_KalmanPrecession)->Arg(0)->Arg(1);

}  // namespace
