// bench/bench_util.hpp: what the benchmarks (and bench/instructions.cpp) share, so that every row of the
// performance table measures the same problem: the window lengths, the test signal and the Kalman options.
#pragma once

#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/simulate/simulator.hpp"
#include "accelid/types.hpp"

namespace accelid::bench {

/// Length of the looped input of the per-sample benchmarks: a power of two, so the index wraps with a mask.
inline constexpr std::size_t kSignalLength = 8192;

/// K = 64 .. 4096 in powers of two plus 1257 (2 periods of the default element at 10 Hz, docs/theory.md 4.2). The
/// LSQ, ADALINE and dot-product benchmarks use the same lengths, so their rows compare directly.
inline constexpr std::array<int, 8> kWindowLengths{64, 128, 256, 512, 1024, 1257, 2048, 4096};

inline void window_lengths(benchmark::internal::Benchmark* b) {
  for (const int k : kWindowLengths) b->Arg(k);
}

/// The default element at 10 Hz (w0 = 0.1 rad/s, xi = 0.005 1/s, docs/theory.md 4.2): a 1800" oscillation at the
/// damped frequency around alpha_P = 100", white noise of 1" (seed 1), and every `gap_every`-th sample NaN
/// (0 = no gaps), as in a record with dropouts.
inline std::vector<double> noisy_oscillation(std::size_t n, std::size_t gap_every = 0) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double w = std::sqrt(0.1 * 0.1 - 0.005 * 0.005);
  std::vector<double> s(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 0.1 * static_cast<double>(i);
    s[i] = 100.0 + 1800.0 * std::sin(w * t + 0.7) + noise(rng);
    if (gap_every > 0 && i % gap_every == gap_every - 1) s[i] = kNaN;
  }
  return s;
}

/// The measured angle of the default scenario (docs/theory.md 5.3: the default element at 10 Hz, 600 s, released at
/// A = 0.5 deg, alpha_P = 100", sigma = 1"), seed 20260701, with every `gap_every`-th sample NaN (0 = none).
/// The filters' benchmarks feed it pass after pass and restart the filter at each pass (a new release): a
/// signal that the filter's model explains, so every sample takes the full update (a signal the model does
/// not explain would be rejected by the NIS gate, the cheap path, and flatter the numbers).
inline std::vector<double> default_record(std::size_t gap_every = 0) {
  std::vector<double> alpha = simulate(default_scenario(), 20260701).alpha;
  if (gap_every > 0) {
    for (std::size_t i = gap_every - 1; i < alpha.size(); i += gap_every) alpha[i] = kNaN;
  }
  return alpha;
}

/// The Kalman problem of every Kalman row (ours and the peers'): the default element, closed-form Phi, random
/// walks on R and on the oscillation switched on (so the Q path is exercised) and the NIS gate on.
inline KalmanFilterOptions kalman_options(StateModel model) {
  return {.model = model, .sigma = 1.0, .q_r = 1e-4, .q_osc = 1e-6, .gate_chi2 = 30.0};
}

/// Steps `estimator` through `input` once (past any warm-up), then times one step per iteration, cycling
/// through `input` (its size a power of two, e.g. kSignalLength). Items = samples.
template <typename Estimator>
void run_steady_state_steps(benchmark::State& state, Estimator& estimator, const std::vector<double>& input) {
  for (const double x : input) estimator.step(x);
  const std::size_t mask = input.size() - 1;
  std::size_t i = 0;
  for (auto _ : state) {
    const Estimate e = estimator.step(input[i]);
    benchmark::DoNotOptimize(e);
    i = (i + 1) & mask;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

}  // namespace accelid::bench
