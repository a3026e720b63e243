// CSV throughput: BM_CsvWrite (estimate-like rows), BM_CsvRead (t, alpha rows). items/s = rows/s.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/io/signal_reader.hpp"

namespace {

std::string make_signal_csv(int rows) {
  std::ostringstream text;
  text.precision(17);
  text << "t,alpha\n";
  for (int i = 0; i < rows; ++i) text << i * 0.1 << "," << 1800.0 * std::sin(0.1 * i * 0.1) + 100.0 << "\n";
  return text.str();
}

void BM_CsvRead(benchmark::State& state) {
  const int rows = static_cast<int>(state.range(0));
  const std::string text = make_signal_csv(rows);
  for (auto _ : state) {
    std::istringstream in(text);
    accelid::SignalReader reader(in, "bench", accelid::SignalColumns{}, std::nullopt);
    accelid::SignalSample sample;
    double sum = 0.0;
    while (reader.next(sample)) sum += sample.alpha;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * rows);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_CsvRead)->Arg(100000);

void BM_CsvWrite(benchmark::State& state) {
  const int rows = static_cast<int>(state.range(0));
  std::FILE* sink = std::fopen("/dev/null", "wb");
  for (auto _ : state) {
    accelid::CsvWriter writer(sink);
    for (int i = 0; i < rows; ++i) {
      const double t = i * 0.1;
      writer.add(t).add(100.0 + 1e-3 * std::sin(t)).add(773.676984701032 + t).add(609.2616716004729 - t);
      writer.add(0.028262704637268956).add(0.5 + 1e-6 * i).add("ok");
      writer.end_row();
    }
    writer.flush();
  }
  std::fclose(sink);
  state.SetItemsProcessed(state.iterations() * rows);
}
BENCHMARK(BM_CsvWrite)->Arg(100000);

}  // namespace
