// bench/opencv_peer_bench.cpp: BM_OpenCVKalman, the same problem as BM_KalmanOde/0 (Phi, Q, C, R and the start
// taken from our filter, bench/kalman_problem.hpp) through cv::KalmanFilter, predict() + correct() per sample.
// Compiled only when CMake finds OpenCV's core and video modules (bench/CMakeLists.txt).
// items_per_second = samples/s.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "bench_util.hpp"
#include "peers.hpp"

namespace {

void BM_OpenCVKalman(benchmark::State& state) {
  const std::vector<double> input = accelid::bench::default_record();
  accelid::bench::OpenCvKalmanPeer peer(accelid::bench::ode_kalman_problem(input[0]));
  // One untimed pass side by side with our filter: same problem, same answer (the counter alpha_p_diff).
  const double difference = accelid::bench::max_alpha_p_difference(peer, input);
  accelid::bench::run_peer(state, peer, input);
  state.counters["alpha_p_diff"] = difference;
}
BENCHMARK(BM_OpenCVKalman);

}  // namespace
