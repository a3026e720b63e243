// bench/instructions.cpp: `accelid_instructions WORKLOAD [SAMPLES]`, one per-sample workload of the benchmarks,
// set up and warmed up uninstrumented, then SAMPLES steps between CALLGRIND_START_INSTRUMENTATION and
// CALLGRIND_STOP_INSTRUMENTATION. Under `valgrind --tool=callgrind --instr-atstart=no` the Ir total of the run is
// then the instructions of exactly those steps (plus the loop: a few instructions, shown by WORKLOAD `empty`).
// scripts/callgrind runs it and prints Ir / SAMPLES. Instruction counts do not depend on the load of the machine,
// so they are the stable half of the performance table. Without valgrind it just runs the loop.
//
// Why a separate program and not the benchmark under callgrind: Google Benchmark's own loop, timers and repeated
// runs would be counted too, and the iteration count would depend on the timing.
#include <benchmark/benchmark.h>

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_STOP_INSTRUMENTATION
#define CALLGRIND_DUMP_STATS_AT(label) static_cast<void>(label)
#endif

#include <Eigen/Core>
#include <algorithm>
#include <charconv>
#include <chrono>
#include <limits>
#include <memory>
#include <numeric>
#include <cstdio>
#include <cstring>
#include <functional>
#include <utility>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/estimate/registry.hpp"
#include "accelid/simulate/simulator.hpp"
#include "bench_util.hpp"
#include "peers.hpp"
#include "worst_step_record.hpp"

namespace {

using accelid::bench::kSignalLength;

constexpr int kWindow = 1257;  // 2 periods of the default element at 10 Hz, the K

/// Runs step(sample) `samples` times over `input`, pass after pass from index `first`, calling restart() at the
/// end of each pass; instrumented.
template <typename Step, typename Restart>
void count(const std::vector<double>& input, long samples, Step&& step, Restart&& restart,
           std::size_t first = 0) {
  std::size_t i = first;
  CALLGRIND_START_INSTRUMENTATION;
  for (long n = 0; n < samples; ++n) {
    step(input[i]);
    if (++i == input.size()) {
      i = first;
      restart();
    }
  }
  CALLGRIND_STOP_INSTRUMENTATION;
}

template <typename Step>
void count(const std::vector<double>& input, long samples, Step&& step) {
  count(input, samples, std::forward<Step>(step), [] {});
}

/// An estimator over `input` after one uncounted pass; restarted at each pass when `restart` (the Kalman
/// filters on the default record, as in bench/kalman_bench.cpp).
template <typename Estimator>
void count_estimator(Estimator& estimator, const std::vector<double>& input, long samples, bool restart) {
  for (const double x : input) benchmark::DoNotOptimize(estimator.step(x));  // warm-up, not counted
  if (restart) estimator.reset();
  count(
      input, samples, [&](double x) { benchmark::DoNotOptimize(estimator.step(x)); },
      [&] {
        if (restart) estimator.reset();
      });
}

template <typename Peer>
void count_peer(long samples) {
  const std::vector<double> input = accelid::bench::default_record();
  Peer peer(accelid::bench::ode_kalman_problem(input[0]));
  const double difference = accelid::bench::max_alpha_p_difference(peer, input);  // warm-up, not counted
  std::fprintf(stderr, "accelid_instructions: largest alpha_P difference from accelid's filter %.3g\n",
               difference);
  count(
      input, samples, [&](double x) { benchmark::DoNotOptimize(peer.step(x)); }, [&] { peer.reset(); }, 1);
}

void kalman(accelid::StateModel model, long samples) {
  accelid::KalmanFilter filter(accelid::OscillatorParameters{}, accelid::bench::kalman_options(model));
  count_estimator(filter, accelid::bench::default_record(), samples, true);
}

void lsq(accelid::LsqForm form, long samples) {
  accelid::SlidingLsq lsq(accelid::OscillatorParameters{}, {.window = kWindow, .form = form});
  count_estimator(lsq, accelid::bench::noisy_oscillation(kSignalLength), samples, false);
}

void adaline_inference(long samples) {
  accelid::Adaline adaline({.nominal = {}, .window = kWindow});
  count_estimator(adaline, accelid::bench::noisy_oscillation(kSignalLength), samples, false);
}

// One Widrow-Hoff update of all three neurons on a full window (the training inner loop, BM_AdalineTrainStep).
void adaline_training_update(long samples) {
  accelid::AdalineWeights weights =
      accelid::initial_weights(accelid::OscillatorParameters{}, kWindow, accelid::WeightInit::kLeastSquares);
  const std::vector<double> window = accelid::bench::noisy_oscillation(kWindow);
  const Eigen::Map<const Eigen::VectorXd> x(window.data(), kWindow);
  const accelid::Vector3 reference(100.0, 0.0, 0.0);
  count(std::vector<double>(1, 0.0), samples, [&](double) {
    const accelid::Vector3 error = reference - weights * x;
    accelid::widrow_hoff_update(weights, x, x.squaredNorm(), error, accelid::kAllNeurons, 1e-6, 1e-9);
    benchmark::ClobberMemory();
  });
}

// The floor of ADALINE inference: three dot products of length K (BM_ThreeDots).
void three_dots(long samples) {
  const accelid::AdalineWeights weights = accelid::AdalineWeights::Random(3, kWindow);
  const Eigen::VectorXd x = Eigen::VectorXd::Random(kWindow);
  count(std::vector<double>(1, 0.0), samples, [&](double) {
    benchmark::DoNotOptimize(weights.row(0).dot(x));
    benchmark::DoNotOptimize(weights.row(1).dot(x));
    benchmark::DoNotOptimize(weights.row(2).dot(x));
  });
}

// The adaptive EKF in its steady state (start-up fit done), on the default scenario with wrong first guesses
// (as BM_AdaptiveEkfStep).
void adaptive(long samples) {
  accelid::Scenario scenario = accelid::default_scenario();
  scenario.assumed_omega0 = 1.1 * scenario.omega0;
  scenario.assumed_xi = 0.5 * scenario.xi;
  const accelid::SimulatedRecord record = accelid::simulate(scenario, 20260701);
  accelid::AdaptiveEkf ekf(scenario.assumed_parameters());
  std::size_t i = 0;
  while (!ekf.started()) benchmark::DoNotOptimize(ekf.step(record.alpha[i++]));
  count(
      record.alpha, samples, [&](double x) { benchmark::DoNotOptimize(ekf.step(x)); }, [] {}, i);
}

const std::map<std::string, std::function<void(long)>, std::less<>>& workloads() {
  using accelid::LsqForm;
  using accelid::StateModel;
  static const std::map<std::string, std::function<void(long)>, std::less<>> table{
      {"empty",
       [](long n) {
         count(accelid::bench::noisy_oscillation(kSignalLength), n,
               [](double x) { benchmark::DoNotOptimize(x); });
       }},
      {"kalman-ode", [](long n) { kalman(StateModel::kOde, n); }},
      {"kalman-precession", [](long n) { kalman(StateModel::kPrecession, n); }},
      {"generic-ekf", count_peer<accelid::bench::GenericEkfPeer>},
#ifdef ACCELID_HAVE_OPENCV
      {"opencv", count_peer<accelid::bench::OpenCvKalmanPeer>},
#endif
      {"lsq-recursive", [](long n) { lsq(LsqForm::kRecursive, n); }},
      {"lsq-direct", [](long n) { lsq(LsqForm::kDirect, n); }},
      {"adaline", adaline_inference},
      {"adaline-train", adaline_training_update},
      {"three-dots", three_dots},
      {"adaptive", adaptive},
  };
  return table;
}

// The worst step (scripts/callgrind-worst-step): the record of BM_WorstStep, a fresh estimator of the
// registry's defaults. `rank`: the `count` slowest calls by time (the fastest of 3 passes, uninstrumented),
// printed as "slowest: K ...". `count`: only the listed calls instrumented, each dumped on its own
// (CALLGRIND_DUMP_STATS_AT "step K"), so each callgrind dump holds the instructions of one step().
std::unique_ptr<accelid::Estimator> worst_step_estimator(accelid::Method method) {
  return accelid::make_estimator(method, accelid::bench::worst_step_record().scenario.assumed_parameters(),
                                 accelid::EstimatorSettings{});
}

int worst_step_rank(accelid::Method method, std::size_t count) {
  const std::vector<double>& alpha = accelid::bench::worst_step_record().alpha;
  std::vector<double> fastest(alpha.size(), std::numeric_limits<double>::infinity());
  for (int pass = 0; pass < 3; ++pass) {
    const auto estimator = worst_step_estimator(method);
    for (std::size_t k = 0; k < alpha.size(); ++k) {
      const auto begin = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(estimator->step(alpha[k]));
      const auto end = std::chrono::steady_clock::now();
      fastest[k] = std::min(fastest[k], std::chrono::duration<double>(end - begin).count());
    }
  }
  std::vector<std::size_t> order(alpha.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  count = std::min(count, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(count), order.end(),
                    [&](std::size_t a, std::size_t b) { return fastest[a] > fastest[b]; });
  std::printf("slowest:");
  for (std::size_t i = 0; i < count; ++i) std::printf(" %zu", order[i]);
  std::printf("\n");
  return 0;
}

int worst_step_count(accelid::Method method, std::vector<std::size_t> steps) {
  const std::vector<double>& alpha = accelid::bench::worst_step_record().alpha;
  std::sort(steps.begin(), steps.end());
  const auto estimator = worst_step_estimator(method);
  std::size_t next = 0;
  for (std::size_t k = 0; k < alpha.size(); ++k) {
    if (next < steps.size() && steps[next] == k) {
      CALLGRIND_START_INSTRUMENTATION;
      benchmark::DoNotOptimize(estimator->step(alpha[k]));
      CALLGRIND_STOP_INSTRUMENTATION;
      const std::string label = "step " + std::to_string(k);
      CALLGRIND_DUMP_STATS_AT(label.c_str());
      while (next < steps.size() && steps[next] == k) ++next;
    } else {
      benchmark::DoNotOptimize(estimator->step(alpha[k]));
    }
  }
  return 0;
}

int worst_step_main(int argc, char** argv) {
  if (argc != 4) return 2;
  const accelid::Method method = accelid::parse_method(argv[2]);
  const std::string_view mode(argv[1]);
  std::vector<std::size_t> numbers;
  for (std::string_view text(argv[3]); !text.empty();) {
    const std::size_t comma = std::min(text.find(','), text.size());
    std::size_t value = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + comma, value);
    if (error != std::errc() || end != text.data() + comma) return 2;
    numbers.push_back(value);
    text.remove_prefix(std::min(comma + 1, text.size()));
  }
  if (numbers.empty()) return 2;
  if (mode == "worst-step-rank") return worst_step_rank(method, numbers.front());
  return worst_step_count(method, numbers);
}

int usage() {
  std::fprintf(stderr,
               "usage: accelid_instructions WORKLOAD [SAMPLES]   (run under scripts/callgrind)\nworkloads:");
  for (const auto& [name, run] : workloads()) std::fprintf(stderr, " %s", name.c_str());
  std::fprintf(
      stderr,
      "\n       accelid_instructions worst-step-rank METHOD N    (the N slowest steps of BM_WorstStep's "
      "record)\n       accelid_instructions worst-step METHOD K,K,..  (those steps instrumented, one "
      "dump each; scripts/callgrind-worst-step)\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 &&
      (std::string_view(argv[1]) == "worst-step-rank" || std::string_view(argv[1]) == "worst-step")) {
    const int status = worst_step_main(argc, argv);
    return status == 2 ? usage() : status;
  }
  if (argc < 2 || argc > 3) return usage();
  const auto workload = workloads().find(std::string_view(argv[1]));
  if (workload == workloads().end()) return usage();
  long samples = 20000;
  if (argc == 3) {
    const std::string_view text(argv[2]);
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), samples);
    if (error != std::errc() || end != text.data() + text.size() || samples <= 0) return usage();
  }
  workload->second(samples);
  std::printf("%s %ld\n", workload->first.c_str(), samples);
  return 0;
}
