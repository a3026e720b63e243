// bench/campaign_bench.cpp: what the root of an MPI campaign pays per run (docs/campaigns.md, scaling model).
//
// BM_RootDecodeAndReduce: one iteration = 256 runs delivered to run_monte_carlo as the MPI root receives them
// (the binary RunResult of a real run of the default scenario through kalman, lsq and adaptive, 6001 samples),
// decoded and reduced in run order; nothing is simulated or estimated. items_per_second = runs the root can
// absorb per second. BM_RunTextEncode / BM_RunTextDecode: one checkpoint line written and read.
#include <benchmark/benchmark.h>

#include "accelid/evaluate/campaign.hpp"
#include "accelid/evaluate/monte_carlo.hpp"

namespace {

using accelid::Method;

const accelid::MethodFactory& factory() {
  static const accelid::MethodFactory f(accelid::default_scenario(),
                                        {Method::kKalman, Method::kLsq, Method::kAdaptive});
  return f;
}

/// One real run's result (run 1: no curves kept), captured once.
const accelid::RunResult& sample_run() {
  static const accelid::RunResult run = [] {
    struct Capture final : accelid::RunExecutor {
      accelid::RunResult captured;
      bool is_root() const noexcept override { return true; }
      std::vector<int> share_from_root(std::vector<int> v) override { return v; }
      void execute(const std::vector<int>& todo, int, const accelid::RunCompute& compute,
                   const accelid::RunFinished& finished) override {
        for (const int r : todo) {
          accelid::RunResult result = compute(r);
          captured = result;
          finished(r, std::move(result));
        }
      }
    } capture;
    accelid::MonteCarloOptions o;
    o.runs = 1;
    o.keep_curves = false;
    accelid::run_monte_carlo(factory(), o, {}, {.executor = &capture});
    return capture.captured;
  }();
  return run;
}

/// Hands the root the same encoded run for every run index, as MPI_Recv would.
class ReplayExecutor final : public accelid::RunExecutor {
 public:
  explicit ReplayExecutor(std::string message) : message_(std::move(message)) {}
  bool is_root() const noexcept override { return true; }
  std::vector<int> share_from_root(std::vector<int> v) override { return v; }
  void execute(const std::vector<int>& todo, int, const accelid::RunCompute&,
               const accelid::RunFinished& finished) override {
    for (const int r : todo) finished(r, accelid::decode_run_binary(message_));
  }

 private:
  std::string message_;
};

void BM_RootDecodeAndReduce(benchmark::State& state) {
  ReplayExecutor replay(accelid::encode_run_binary(sample_run()));
  accelid::MonteCarloOptions o;
  o.runs = 256;
  o.keep_curves = false;
  for (auto _ : state) {
    const accelid::MonteCarloResult result =
        accelid::run_monte_carlo(factory(), o, {}, {.executor = &replay});
    benchmark::DoNotOptimize(result.methods.front().alpha_p.sum);
  }
  state.SetItemsProcessed(state.iterations() * o.runs);
  state.counters["bytes_per_run"] = static_cast<double>(accelid::encode_run_binary(sample_run()).size());
}
BENCHMARK(BM_RootDecodeAndReduce)->Unit(benchmark::kMillisecond);

void BM_RunTextEncode(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(accelid::encode_run_text(sample_run()));
  state.counters["bytes_per_run"] = static_cast<double>(accelid::encode_run_text(sample_run()).size());
}
BENCHMARK(BM_RunTextEncode)->Unit(benchmark::kMicrosecond);

void BM_RunTextDecode(benchmark::State& state) {
  const std::string text = accelid::encode_run_text(sample_run());
  for (auto _ : state) benchmark::DoNotOptimize(accelid::decode_run_text(text));
}
BENCHMARK(BM_RunTextDecode)->Unit(benchmark::kMicrosecond);

}  // namespace
