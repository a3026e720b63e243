// tests/test_util.hpp: helpers shared by the tests (seeds, relative matrix comparison).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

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

}  // namespace accelid::test

#define ACCELID_SEED_TRACE(seed) SCOPED_TRACE("seed = " + std::to_string(seed) + " (override: ACCELID_SEED)")
