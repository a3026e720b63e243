// bench/generic_ekf_peer_bench.cpp: BM_GenericEkfPeer, the same problem as BM_KalmanOde/0 through the generic
// EKF of bench/generic_ekf_peer.hpp (a mherb/kalman-style library). items_per_second = samples/s.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "bench_util.hpp"
#include "peers.hpp"

namespace {

void BM_GenericEkfPeer(benchmark::State& state) {
  const std::vector<double> input = accelid::bench::default_record();
  accelid::bench::GenericEkfPeer peer(accelid::bench::ode_kalman_problem(input[0]));
  // One untimed pass side by side with our filter: same problem, same answer (the counter alpha_p_diff).
  const double difference = accelid::bench::max_alpha_p_difference(peer, input);
  accelid::bench::run_peer(state, peer, input);
  state.counters["alpha_p_diff"] = difference;
}
BENCHMARK(BM_GenericEkfPeer);

}  // namespace
