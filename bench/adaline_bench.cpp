// bench/adaline_bench.cpp: ADALINE inference and training cost per sample, against three bare dot products.
//
// Sizes: K = 64 .. 4096 in powers of two plus 1257 (2 periods of the default element at 10 Hz, docs/theory.md 4.2);
// from bench_util.hpp as for the LS benchmarks, so the rows compare directly. items_per_second is samples/s.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/model/parameters.hpp"
#include "bench_util.hpp"

namespace {

using accelid::Adaline;
using accelid::AdalineWeights;

using accelid::bench::kSignalLength;
using accelid::bench::window_lengths;

/// One call of Adaline::step: the ring-buffer write, O(1) norm update and the three dot products (one pass).
void BM_AdalineInference(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  Adaline adaline({.nominal = {}, .window = k});
  const std::vector<double> input = accelid::bench::noisy_oscillation(kSignalLength);
  accelid::bench::run_steady_state_steps(state, adaline, input);
}
BENCHMARK(BM_AdalineInference)->Apply(window_lengths);

/// One Widrow-Hoff training step on a window: three outputs, x^T x and the update (21) of all neurons.
void BM_AdalineTrainStep(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  AdalineWeights weights =
      accelid::initial_weights(accelid::OscillatorParameters{}, k, accelid::WeightInit::kLeastSquares);
  const std::vector<double> input = accelid::bench::noisy_oscillation(static_cast<std::size_t>(k));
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

/// The reference of the inference target (<= 1.5x this): three Eigen dot products of length K on contiguous rows.
/// Inference itself runs the three in one pass (estimate/kernels/window_dots.hpp), so it comes out below this.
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
