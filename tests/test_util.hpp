// tests/test_util.hpp: helpers shared by the tests (seeds, relative matrix comparison).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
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

}  // namespace accelid::test

#define ACCELID_SEED_TRACE(seed) SCOPED_TRACE("seed = " + std::to_string(seed) + " (override: ACCELID_SEED)")
