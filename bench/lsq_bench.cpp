// bench/lsq_bench.cpp: sliding-window LSQ cost per sample, direct (O(K)) against recursive (O(1)), the
// gap path (one QR per output), and one bare Eigen dot product as the reference.
//
// Sizes: K = 64 .. 4096 in powers of two plus 1257 (2 periods of the default element at 10 Hz, docs/theory.md 4.2),
// from bench_util.hpp as for bench/adaline_bench.cpp, so the rows compare directly. items_per_second is samples/s.
// BM_LsqRecursiveSoak runs the 1e7-sample comparison of the two forms once and reports the largest
// relative difference as the counter max_rel_diff (the test suite asserts it, in optimised builds, at 1e-12).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/estimate/kernels/window_dots.hpp"
#include "accelid/model/parameters.hpp"
#include "bench_util.hpp"

namespace {

using accelid::LsqForm;
using accelid::SlidingLsq;

using accelid::bench::kSignalLength;

using accelid::bench::window_lengths;

/// One SlidingLsq::step in the direct form: ring-buffer write and the window's sliding sum, then two dot products of
/// length K in one pass and a 3 x 3 map (sliding_lsq.hpp).
void BM_LsqDirect(benchmark::State& state) {
  SlidingLsq lsq(accelid::OscillatorParameters{}, {.window = static_cast<int>(state.range(0))});
  accelid::bench::run_steady_state_steps(state, lsq, accelid::bench::noisy_oscillation(kSignalLength));
}
BENCHMARK(BM_LsqDirect)->Apply(window_lengths);

/// One step in the recursive form: O(1) sliding sums, plus one O(K) re-anchor every N = K samples.
void BM_LsqRecursive(benchmark::State& state) {
  SlidingLsq lsq(accelid::OscillatorParameters{},
                 {.window = static_cast<int>(state.range(0)), .form = LsqForm::kRecursive});
  accelid::bench::run_steady_state_steps(state, lsq, accelid::bench::noisy_oscillation(kSignalLength));
}
BENCHMARK(BM_LsqRecursive)->Apply(window_lengths);

/// One step while a gap is inside the window: the masked pivoted QR of the K x 3 window (the worst case).
void BM_LsqGapWindow(benchmark::State& state) {
  SlidingLsq lsq(accelid::OscillatorParameters{}, {.window = static_cast<int>(state.range(0))});
  std::vector<double> input = accelid::bench::noisy_oscillation(kSignalLength);
  for (std::size_t i = 0; i < input.size(); i += 32) input[i] = accelid::kNaN;  // always a gap in view
  accelid::bench::run_steady_state_steps(state, lsq, input);
}
BENCHMARK(BM_LsqGapWindow)->Apply(window_lengths);

/// The reference of the direct form's target (<= 2x this): one Eigen dot product of length K on contiguous memory.
/// The direct form reads three streams where this reads two: the window, and two basis vectors (the third row of
/// the basis is the constant, whose projection, the window's sum, slides in O(1); estimate/kernels/window_dots.hpp).
void BM_EigenDot(benchmark::State& state) {
  const auto k = static_cast<Eigen::Index>(state.range(0));
  const Eigen::VectorXd a = Eigen::VectorXd::Random(k);
  const Eigen::VectorXd x = Eigen::VectorXd::Random(k);
  for (auto _ : state) {
    double d = a.dot(x);
    benchmark::DoNotOptimize(d);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_EigenDot)->Apply(window_lengths);

/// The direct form's O(K) part alone: two_dots (kernels/window_dots.hpp) of length K, with the window aligned to the SIMD
/// packet (offset 0) and one double off it (offset 1), as the sliding window is on every other step. Against
/// BM_EigenDot of the same K: how much of BM_LsqDirect is the pass itself and how much the fixed work per output.
void BM_TwoDots(benchmark::State& state) {
  const auto k = static_cast<Eigen::Index>(state.range(0));
  const Eigen::VectorXd c = Eigen::VectorXd::Random(k);
  const Eigen::VectorXd s = Eigen::VectorXd::Random(k);
  const Eigen::VectorXd x = Eigen::VectorXd::Random(k + 1);
  const double* window = x.data() + state.range(1);
  for (auto _ : state) {
    const accelid::Vector2 d = accelid::two_dots(c.data(), s.data(), window, k);
    benchmark::DoNotOptimize(d);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_TwoDots)->ArgsProduct({{64, 1256}, {0, 1}});

/// Windows below the benchmark range, even and odd K. While the pass read the newest sample back from memory, an
/// even K read it, just stored, in one vector load with its neighbour, which the store cannot forward (a flat ~16 ns
/// up to K ~ 48; an odd K read it alone, in the scalar tail). It now enters from its register (sliding_lsq.cpp,
/// direct_dots): even and odd K cost the same.
void BM_LsqDirectShort(benchmark::State& state) {
  SlidingLsq lsq(accelid::OscillatorParameters{}, {.window = static_cast<int>(state.range(0))});
  accelid::bench::run_steady_state_steps(state, lsq, accelid::bench::noisy_oscillation(kSignalLength));
}
BENCHMARK(BM_LsqDirectShort)->Arg(8)->Arg(9)->Arg(16)->Arg(17)->Arg(32)->Arg(33);

/// Soak: 1e7 samples through both forms (K = 1257), the largest relative difference of their outputs.
void BM_LsqRecursiveSoak(benchmark::State& state) {
  constexpr long long kSamples = 10'000'000;
  const accelid::OscillatorParameters p{};
  double worst = 0.0;
  for (auto _ : state) {
    SlidingLsq direct(p, {.window = 1257});
    SlidingLsq recursive(p, {.window = 1257, .form = LsqForm::kRecursive});
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0.0, 1.0);
    for (long long n = 0; n < kSamples; ++n) {
      const double t = 0.1 * static_cast<double>(n % 3000);  // released again every 300 s
      const double y = 100.0 + 1800.0 * std::exp(-0.005 * t) * std::sin(0.0999 * t + 0.7) + noise(rng);
      const accelid::Estimate d = direct.step(y), r = recursive.step(y);
      if (d.status != accelid::Status::kOk) continue;
      const double scale = std::max({std::abs(d.alpha_p), std::abs(d.alpha_c), std::abs(d.alpha_s)});
      const double diff = std::max({std::abs(r.alpha_p - d.alpha_p), std::abs(r.alpha_c - d.alpha_c),
                                    std::abs(r.alpha_s - d.alpha_s)});
      worst = std::max(worst, diff / scale);
    }
  }
  state.counters["max_rel_diff"] = worst;
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kSamples);
}
BENCHMARK(BM_LsqRecursiveSoak)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
