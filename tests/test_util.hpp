// tests/test_util.hpp: helpers shared by the tests (seeds, relative matrix comparison).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "accelid/types.hpp"

namespace accelid::test {

/// The seed for a randomised test: `fallback` unless ACCELID_SEED is set. Print it with SCOPED_TRACE.
inline std::uint64_t test_seed(std::uint64_t fallback) {
  if (const char* env = std::getenv("ACCELID_SEED")) return std::strtoull(env, nullptr, 10);
  return fallback;
}

/// max |a - b| / max(max |b|, tiny): relative difference of two arrays, for EXPECT_LE.
template <typename A, typename B>
double relative_difference(const A& a, const B& b) {
  const double scale = std::max(b.cwiseAbs().maxCoeff(), 1e-300);
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

/// Wilson-Hilferty approximation of the chi-square quantile with k dof at the standard-normal quantile z
/// (accurate to ~1e-3 relative for k >= 10), for Monte Carlo bounds.
inline double chi_square_quantile(double k, double z) {
  const double c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + z * std::sqrt(c), 3);
}
/// Two-sided 99.9 % bounds: z = +/- 3.29.
inline constexpr double kZ = 3.29;

/// True in the sanitizer build (the `asan` preset: Debug, ASan + UBSan, many times slower than Release).
#if defined(__SANITIZE_ADDRESS__) || defined(ACCELID_TEST_REDUCED_RUNS)
inline constexpr bool kSanitizerBuild = true;
#else
inline constexpr bool kSanitizerBuild = false;
#endif

/// The run count of a Monte Carlo test: `runs`, or `reduced` in the sanitizer build, which is there for the
/// memory and UB checks of the same code paths. Bounds derived from the run count stay valid either way.
constexpr int monte_carlo_runs(int runs, int reduced) { return kSanitizerBuild ? reduced : runs; }

/// The largest share of flagged rows a consistency monitor at alarm rate `a` can show by chance over `rows`
/// rows: alarms come in runs of up to its whiteness window `window`, so Var(share) <= a (2 window - 1) / rows
/// (consistency_monitor.hpp), and Chebyshev at 1 %: share <= a + sqrt(Var / 0.01).
inline double chance_flag_share_bound(double a, int window, int rows) {
  return a + std::sqrt(a * (2.0 * window - 1.0) / rows / 0.01);
}

/// The ramp check of a windowed estimator's consistency test: `make()` gives a fresh estimator (alarm rate
/// 1e-4, whiteness window `whiteness_window`), stepped over `samples` values `clean(n) + slope t + h sin(7.85 w0
/// t)` plus unit white noise (seed `seed`), t = n dt. With h = 0 (a ramp the window follows) the flagged share is
/// at most chance; with a 1" harmonic far from the model's frequency most rows are flagged.
template <typename Make, typename Clean>
void expect_ramp_passes_and_harmonic_is_flagged(Make make, Clean clean, double dt, double omega0,
                                                double slope, int samples, int whiteness_window,
                                                std::uint64_t seed) {
  for (const double harmonic : {0.0, 1.0}) {
    auto estimator = make();
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    int tested = 0, flagged = 0;
    for (int n = 0; n < samples; ++n) {
      const double t = static_cast<double>(n) * dt;
      const double y = clean(n) + slope * t + harmonic * std::sin(7.85 * omega0 * t) + noise(rng);
      const Estimate e = estimator.step(y);
      if (e.status == Status::kWarmup) continue;
      ++tested;
      flagged += e.status == Status::kModelMismatch;
    }
    const double share = static_cast<double>(flagged) / tested;
    std::printf("harmonic %g: flagged %d of %d rows\n", harmonic, flagged, tested);
    if (harmonic == 0.0) {
      // Expected share 1e-4 (the alarm rate), alarms in runs of up to the whiteness window.
      EXPECT_LE(share, chance_flag_share_bound(1e-4, whiteness_window, tested));
    } else {
      EXPECT_GT(share, 0.5);
    }
  }
}

/// Monte Carlo honesty of alpha_p_std over runs: the share of tested rows (ok or model_mismatch) that are ok,
/// the share of ok rows beyond 3 std, and var(z) = mean z^2 of the ok rows, z = (alpha_P - truth) / std, with
/// its bound 2 sd_r / sqrt(R) from the R runs' own mean z^2 (one run's rows are strongly correlated, so the runs
/// set the bound); the share beyond 3 std likewise has the bound 2 sd_r / sqrt(R) of the runs' own shares.
/// row() per output, end_run() after each run.
class HonestyTally {
 public:
  void row(const Estimate& e, double truth) {
    if (e.status != Status::kOk && e.status != Status::kModelMismatch) return;
    ++tested_;
    if (e.status != Status::kOk) return;
    ++ok_;
    ++run_ok_;
    const double z = (e.alpha_p - truth) / e.alpha_p_std;
    run_z2_ += z * z;
    const bool outside = std::abs(z) > 3.0;
    beyond_ += outside;
    run_beyond_ += outside;
  }
  void end_run() {
    const double m = run_ok_ > 0 ? run_z2_ / static_cast<double>(run_ok_) : 0.0;
    sum_ += m;
    sum_sq_ += m * m;
    const double b = run_ok_ > 0 ? static_cast<double>(run_beyond_) / static_cast<double>(run_ok_) : 0.0;
    beyond_sum_ += b;
    beyond_sum_sq_ += b * b;
    ++runs_;
    run_z2_ = 0.0;
    run_ok_ = 0;
    run_beyond_ = 0;
  }
  double ok_share() const { return static_cast<double>(ok_) / static_cast<double>(tested_); }
  double beyond() const { return ok_ > 0 ? static_cast<double>(beyond_) / static_cast<double>(ok_) : 0.0; }
  double z_var() const { return sum_ / runs_; }
  double z_var_bound() const { return runs_bound(sum_, sum_sq_); }
  double beyond_bound() const { return runs_bound(beyond_sum_, beyond_sum_sq_); }

 private:
  // 2 sd / sqrt(R) of R per-run values with sum `sum` and sum of squares `sum_sq`.
  double runs_bound(double sum, double sum_sq) const {
    const double mean = sum / runs_;
    const double sd = std::sqrt(std::max(0.0, (sum_sq - runs_ * mean * mean) / (runs_ - 1)));
    return 2.0 * sd / std::sqrt(static_cast<double>(runs_));
  }

  long tested_ = 0, ok_ = 0, beyond_ = 0, run_ok_ = 0, run_beyond_ = 0;
  int runs_ = 0;
  double run_z2_ = 0.0, sum_ = 0.0, sum_sq_ = 0.0, beyond_sum_ = 0.0, beyond_sum_sq_ = 0.0;
};

}  // namespace accelid::test

#define ACCELID_SEED_TRACE(seed) SCOPED_TRACE("seed = " + std::to_string(seed) + " (override: ACCELID_SEED)")
