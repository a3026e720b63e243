// bench/adaline_bench.cpp: ADALINE inference and training cost per sample, against three bare dot products.
//
// Sizes: K = 64 .. 4096 in powers of two plus 1257 (2 periods of the default element at 10 Hz, MODEL.md 4.2);
// the same lengths as the LS benchmarks, so the rows compare directly. items_per_second is samples/s.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "accelid/estimate/adaline.hpp"
#include "accelid/model/parameters.hpp"

namespace {

using accelid::Adaline;
using accelid::AdalineWeights;

void window_lengths(benchmark::internal::Benchmark* b) {
  for (const int k : {64, 128, 256, 512, 1024, 1257, 2048, 4096}) b->Arg(k);
}

/// A noisy oscillation around 100", the default element sampled at 10 Hz.
std::vector<double> signal(std::size_t n) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> s(n);
  for (std::size_t i = 0; i < n; ++i) {
    s[i] = 100.0 + 1800.0 * std::sin(0.1 * 0.1 * static_cast<double>(i) + 0.7) + noise(rng);
  }
  return s;
}

/// One call of Adaline::step: the ring-buffer write, O(1) norm update and three dot products.
void BM_AdalineInference(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  Adaline adaline({.nominal = {}, .window = k});
  const std::vector<double> input = signal(8192);
  for (const double x : input) adaline.step(x);  // past the warm-up
  std::size_t i = 0;
  for (auto _ : state) {
    const accelid::Estimate e = adaline.step(input[i]);
    benchmark::DoNotOptimize(e);
    i = (i + 1) & 8191;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_AdalineInference)->Apply(window_lengths);

/// One Widrow-Hoff training step on a window: three outputs, x^T x and the update (21) of all neurons.
void BM_AdalineTrainStep(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  AdalineWeights weights = accelid::initial_weights(accelid::OscillatorParameters{}, k,
                                                    accelid::WeightInit::kLeastSquares);
  const std::vector<double> input = signal(static_cast<std::size_t>(k));
  const Eigen::Map<const Eigen::VectorXd> x(input.data(), k);
  const accelid::Vector3 reference(100.0, 0.0, 0.0);
  for (auto _ : state) {
    const accelid::Vector3 error = reference - weights * x;
    accelid::widrow_hoff_update(weights, x, x.squaredNorm(), error, accelid::kAllNeurons, 1e-6, 1e-9);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_AdalineTrainStep)->Apply(window_lengths);

/// The floor for inference: three Eigen dot products of length K on contiguous rows.
void BM_ThreeDots(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  const AdalineWeights weights = AdalineWeights::Random(3, k);
  const Eigen::VectorXd x = Eigen::VectorXd::Random(k);
  for (auto _ : state) {
    double p = weights.row(0).dot(x);
    double c = weights.row(1).dot(x);
    double s = weights.row(2).dot(x);
    benchmark::DoNotOptimize(p);
    benchmark::DoNotOptimize(c);
    benchmark::DoNotOptimize(s);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_ThreeDots)->Apply(window_lengths);

}  // namespace
