// Campaign pieces (evaluate/campaign.hpp, checkpoint.hpp): exact encodings of a run, a reduction that does not
// depend on who computed a run or in which order it arrived, checkpoints that resume to the same result.
#include "accelid/evaluate/campaign.hpp"
#include "accelid/evaluate/checkpoint.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unistd.h>

#include "accelid/evaluate/monte_carlo.hpp"

namespace accelid {
namespace {

namespace fs = std::filesystem;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same_stats(const ErrorStats& a, const ErrorStats& b) {
  EXPECT_EQ(a.count, b.count);
  EXPECT_EQ(a.missing, b.missing);
  EXPECT_TRUE(same_bits(a.sum, b.sum));
  EXPECT_TRUE(same_bits(a.sum_squares, b.sum_squares));
  EXPECT_TRUE(same_bits(a.max_abs, b.max_abs));
}

void expect_same_curve(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_TRUE(same_bits(a[i], b[i])) << "sample " << i;
}

/// Every number of two results but the timings (cost per sample, wall time) bit for bit.
void expect_same_result(const MonteCarloResult& a, const MonteCarloResult& b) {
  ASSERT_EQ(a.methods.size(), b.methods.size());
  for (std::size_t m = 0; m < a.methods.size(); ++m) {
    const MethodMetrics &x = a.methods[m], &y = b.methods[m];
    SCOPED_TRACE(std::string(to_string(x.method)));
    for (const auto field : {&MethodMetrics::alpha_p, &MethodMetrics::alpha_p_second_half,
                             &MethodMetrics::alpha_c, &MethodMetrics::alpha_s, &MethodMetrics::omega0}) {
      expect_same_stats(x.*field, y.*field);
    }
    EXPECT_TRUE(same_bits(x.settling_start, y.settling_start));
    EXPECT_TRUE(same_bits(x.settling_step, y.settling_step));
    EXPECT_TRUE(same_bits(x.mean_nis, y.mean_nis));
    expect_same_curve(x.run0_alpha_p, y.run0_alpha_p);
    expect_same_curve(x.ensemble_rmse, y.ensemble_rmse);
    expect_same_curve(x.ensemble_bias, y.ensemble_bias);
  }
  expect_same_curve(a.t, b.t);
  expect_same_curve(a.run0_alpha, b.run0_alpha);
  expect_same_curve(a.run0_alpha_p_true, b.run0_alpha_p_true);
}

RunResult awkward_run() {
  RunResult run;
  MethodRunResult m;
  m.alpha_p.add_error(0.1);
  m.alpha_p.add_error(-1e-300);
  m.alpha_p.add_error(kNaN);
  m.alpha_c.add_error(std::numeric_limits<double>::denorm_min());
  m.nis_sum = 1.0 / 3.0;
  m.nis_count = 7;
  m.step_ns = 12345.678;
  m.alpha_p_error = {kNaN,
                     -0.0,
                     0.0,
                     std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::max(),
                     std::numeric_limits<double>::denorm_min(),
                     1.0 / 7.0,
                     -3.25e-200};
  m.alpha_p_estimate = {100.0, std::nextafter(100.0, 200.0)};
  run.methods = {m, MethodRunResult{}};
  return run;
}

void expect_same_run(const RunResult& a, const RunResult& b) {
  ASSERT_EQ(a.methods.size(), b.methods.size());
  for (std::size_t k = 0; k < a.methods.size(); ++k) {
    const MethodRunResult &x = a.methods[k], &y = b.methods[k];
    for (const auto f : {&MethodRunResult::alpha_p, &MethodRunResult::alpha_p_second_half,
                         &MethodRunResult::alpha_c, &MethodRunResult::alpha_s, &MethodRunResult::omega0}) {
      expect_same_stats(x.*f, y.*f);
    }
    EXPECT_TRUE(same_bits(x.nis_sum, y.nis_sum));
    EXPECT_EQ(x.nis_count, y.nis_count);
    EXPECT_TRUE(same_bits(x.step_ns, y.step_ns));
    expect_same_curve(x.alpha_p_error, y.alpha_p_error);
    expect_same_curve(x.alpha_p_estimate, y.alpha_p_estimate);
  }
}

TEST(EvaluateCampaign, EncodingsRoundTripEveryDoubleExactly) {
  const RunResult run = awkward_run();
  expect_same_run(run, decode_run_binary(encode_run_binary(run)));
  const std::string text = encode_run_text(run);
  EXPECT_EQ(text.find('\n'), std::string::npos);
  expect_same_run(run, decode_run_text(text));
  // A cut anywhere in the text or the bytes is an error, never a shorter run.
  EXPECT_THROW(decode_run_text(text.substr(0, text.size() / 2)), std::runtime_error);
  EXPECT_THROW(decode_run_text(text + " 1"), std::runtime_error);
  const std::string bytes = encode_run_binary(run);
  EXPECT_THROW(decode_run_binary(std::string_view(bytes).substr(0, bytes.size() - 3)), std::runtime_error);
}

Scenario small_scenario() {
  Scenario s;
  s.dt = 0.5;
  s.duration = 150;
  s.amplitude_deg = 0.05;
  return s;
}

/// Delivers the runs in reverse order, as a slow rank would: the reduction must not care.
class ReverseExecutor final : public RunExecutor {
 public:
  bool is_root() const noexcept override { return true; }
  std::vector<int> share_from_root(std::vector<int> v) override { return v; }
  void execute(const std::vector<int>& todo, int, const RunCompute& compute,
               const RunFinished& finished) override {
    for (auto it = todo.rbegin(); it != todo.rend(); ++it) finished(*it, compute(*it));
  }
};

TEST(EvaluateCampaign, ResultDoesNotDependOnTheOrderRunsArriveIn) {
  const MethodFactory factory(small_scenario(), {Method::kKalman, Method::kLsq});
  MonteCarloOptions o;
  o.runs = 5;
  o.threads = 1;
  const MonteCarloResult in_order = run_monte_carlo(factory, o);
  ReverseExecutor reverse;
  const MonteCarloResult reversed = run_monte_carlo(factory, o, {}, {.executor = &reverse});
  expect_same_result(in_order, reversed);
}

fs::path fresh_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("accelid-campaign-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  fs::remove(p);
  return p;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

/// Records which runs were computed.
class CountingExecutor final : public RunExecutor {
 public:
  std::vector<int> computed;
  bool is_root() const noexcept override { return true; }
  std::vector<int> share_from_root(std::vector<int> v) override { return v; }
  void execute(const std::vector<int>& todo, int, const RunCompute& compute,
               const RunFinished& finished) override {
    for (const int r : todo) {
      computed.push_back(r);
      finished(r, compute(r));
    }
  }
};

struct Campaign {
  EvaluationSetup setup{small_scenario(), MethodOptions{}};
  std::vector<Method> methods{Method::kKalman, Method::kLsq};
  MonteCarloOptions options = [] {
    MonteCarloOptions o;
    o.runs = 6;
    o.threads = 2;
    return o;
  }();
  std::vector<CampaignSetting> settings() const {
    return campaign_settings(setup, methods, options, nullptr);
  }
  MonteCarloResult run(RunStore* store, RunExecutor* executor = nullptr) const {
    const MethodFactory factory(setup.scenario, methods, setup.methods);
    return run_monte_carlo(factory, options, {}, {.executor = executor, .store = store});
  }
};

/// Header plus the first `runs` run lines of a complete checkpoint, and `extra` characters of the next one.
std::string cut_after_runs(const std::string& text, int runs, std::size_t extra) {
  std::size_t at = text.find("end-of-header\n") + std::string("end-of-header\n").size();
  for (int k = 0; k < runs; ++k) at = text.find('\n', at) + 1;
  return text.substr(0, at + extra);
}

TEST(EvaluateCampaign, ResumedCheckpointGivesTheUninterruptedResult) {
  const Campaign c;
  const MonteCarloResult uninterrupted = c.run(nullptr);
  const fs::path path = fresh_path("resume.ckpt");
  {
    Checkpoint full(path, c.settings());
    EXPECT_EQ(full.runs_read(), 0u);
    expect_same_result(uninterrupted, c.run(&full));
  }
  const std::string complete = read_text(path);
  // Killed after 2 runs were written, in the middle of the third line: that line is dropped and its run redone.
  write_text(path, cut_after_runs(complete, 2, 100));
  CountingExecutor counting;
  {
    Checkpoint resumed(path, c.settings());
    EXPECT_EQ(resumed.runs_read(), 2u);
    EXPECT_TRUE(resumed.dropped_truncated_line());
    expect_same_result(uninterrupted, c.run(&resumed, &counting));
  }
  EXPECT_EQ(counting.computed.size(), 4u);
  // The finished checkpoint holds every run once: opened again, nothing is left to compute.
  CountingExecutor none;
  Checkpoint again(path, c.settings());
  EXPECT_EQ(again.runs_read(), 6u);
  EXPECT_FALSE(again.dropped_truncated_line());
  expect_same_result(uninterrupted, c.run(&again, &none));
  EXPECT_TRUE(none.computed.empty());
}

TEST(EvaluateCampaign, CheckpointOfOtherOptionsIsRefusedNamingTheDifference) {
  const Campaign c;
  const fs::path path = fresh_path("other.ckpt");
  { Checkpoint(path, c.settings()); }
  Campaign other = c;
  other.setup.scenario.sigma = 2.0;
  try {
    Checkpoint refused(path, other.settings());
    FAIL() << "a checkpoint of sigma = 1 was accepted for sigma = 2";
  } catch (const CheckpointMismatch& e) {
    EXPECT_NE(std::string(e.what()).find("scenario.sigma = 1 there, 2 here"), std::string::npos) << e.what();
  }
  other = c;
  other.methods = {Method::kKalman};
  EXPECT_THROW(Checkpoint(path, other.settings()), CheckpointMismatch);
  other = c;
  other.options.base_seed = 5;
  EXPECT_THROW(Checkpoint(path, other.settings()), CheckpointMismatch);
  // Thread count and settling threshold change no per-run result: the same checkpoint.
  other = c;
  other.options.threads = 1;
  other.options.settling_threshold = 0.5;
  EXPECT_NO_THROW(Checkpoint(path, other.settings()));
}

TEST(EvaluateCampaign, MalformedCheckpointLineIsNamed) {
  const Campaign c;
  const fs::path path = fresh_path("bad.ckpt");
  {
    Checkpoint full(path, c.settings());
    c.run(&full);
  }
  const std::string complete = read_text(path);
  const std::size_t header_lines = c.settings().size() + 2;
  // The second run line damaged (a number replaced by text), the rest intact: refused, not skipped.
  std::string damaged = cut_after_runs(complete, 1, 0);
  const std::string rest = complete.substr(damaged.size());
  damaged += "run 0 1 methods 2 x" + rest.substr(rest.find('\n'));
  write_text(path, damaged);
  try {
    Checkpoint bad(path, c.settings());
    FAIL() << "a damaged line was accepted";
  } catch (const CheckpointFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("line " + std::to_string(header_lines + 2)), std::string::npos)
        << e.what();
  }
  write_text(path, "not a checkpoint\n");
  EXPECT_THROW(Checkpoint(path, c.settings()), CheckpointFormatError);
}

}  // namespace
}  // namespace accelid
