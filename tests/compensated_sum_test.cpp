// Tests of compensated_sum.hpp: TwoSum is error-free and the running sum meets its rounding bound, checked
// against exact integer arithmetic in __int128 (integer-valued doubles, or dyadic ones scaled to integers).
#include "accelid/estimate/kernels/compensated_sum.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <iostream>
#include <limits>
#include <random>

#include "test_util.hpp"

namespace accelid {
namespace {

constexpr double kUnitRoundoff = std::numeric_limits<double>::epsilon() / 2.0;

__extension__ using Exact = __int128;  // GCC and Clang; exact for every sum in these tests

// Integer-valued doubles of every magnitude 2^0..2^61 and both signs. Each is exactly an integer, so it
// converts to __int128 without loss, and so are the rounded sum and the rounding error of two of them.
double random_integer_value(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> bits(0, 61);
  const std::uint64_t magnitude = rng() >> (63 - bits(rng));
  const double value = static_cast<double>(magnitude);
  return (rng() & 1U) != 0 ? -value : value;
}

Exact exact(double integer_value) { return static_cast<Exact>(integer_value); }

double as_double(Exact x) { return static_cast<double>(x); }

TEST(CompensatedSum, TwoSumIsErrorFree) {
  const std::uint64_t seed = accelid::test::test_seed(2026);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  int inexact_sums = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    const double a = random_integer_value(rng);
    const double b = random_integer_value(rng);
    const TwoSum t = two_sum(a, b);
    ASSERT_EQ(t.sum, as_double(exact(a) + exact(b)));  // the correctly rounded sum
    ASSERT_TRUE(exact(t.sum) + exact(t.error) == exact(a) + exact(b)) << "a = " << a << ", b = " << b;
    if (t.error != 0.0) ++inexact_sums;
  }
  // The draw exercises rounding: a sum above 2^53 of operands of different size is inexact (about a fifth).
  EXPECT_GT(inexact_sums, 20000);
}

// Dyadic values m 2^(e - 52), m < 2^53, e in [min_exponent, max_exponent]: with min_exponent >= -10 every
// value, every sum and every rounding error of them is a multiple of 2^-62, so kScale = 2^62 turns them into
// integers that __int128 holds exactly (|values| < 2^41, so scaled sums of 30,000 stay below 2^118).
constexpr int kScaleExponent = 62;

double random_dyadic(std::mt19937_64& rng, int min_exponent, int max_exponent) {
  std::uniform_int_distribution<int> exponent(min_exponent, max_exponent);
  const double value = std::ldexp(static_cast<double>(rng() >> 11), exponent(rng) - 52);
  return (rng() & 1U) != 0 ? -value : value;
}

Exact scaled(double dyadic) { return static_cast<Exact>(std::ldexp(dyadic, kScaleExponent)); }

// A window of K terms slides over a stream with spikes up to 2^41 between values of 2^-10..2^11, as the LSQ
// window's sum does. Bound (derivation): every TwoSum is error-free, so sum_ + (sum of the m errors e_i) == S
// exactly; each |e_i| <= u |its TwoSum's result| <= u (1 + gamma_m) P, P = sum of |terms| so far (a partial
// result is a sum of terms plus errors already made); the compensation sums the errors with error <=
// gamma_{m-1} sum |e_i|; the final addition rounds once more:
//     |value - S| <= u |S| + (1 + u) gamma_{m-1} m u (1 + gamma_m) P.
// The errors are not integers here, so the compensation itself rounds. A plain running sum misses that bound by
// orders of magnitude on the same data.
TEST(CompensatedSum, SlidingSumStaysWithinOneRoundingOfTheExactWindowSum) {
  const std::uint64_t seed = accelid::test::test_seed(77);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  constexpr int kWindow = 1000;
  constexpr int kSamples = 30000;
  std::deque<double> window;
  CompensatedSum sum;
  double plain = 0.0;
  Exact exact_sum = 0;  // in units of 2^-62
  double magnitudes = 0.0;  // P
  long long terms = 0;  // m >= number of TwoSums
  double worst_ratio = 0.0;
  bool plain_exceeded_bound = false;
  for (int n = 0; n < kSamples; ++n) {
    const double y = n % 97 == 0 ? random_dyadic(rng, 20, 40) : random_dyadic(rng, -10, 10);
    window.push_back(y);
    exact_sum += scaled(y);
    magnitudes += std::abs(y);
    if (static_cast<int>(window.size()) > kWindow) {
      const double y_old = window.front();
      window.pop_front();
      exact_sum -= scaled(y_old);
      magnitudes += std::abs(y_old);
      sum.add_difference(y, y_old);
      plain += y - y_old;
      terms += 2;
    } else {
      sum.add(y);
      plain += y;
      terms += 1;
    }
    const double m = static_cast<double>(terms);
    const auto gamma = [](double k) { return k * kUnitRoundoff / (1.0 - k * kUnitRoundoff); };
    const double s = std::ldexp(as_double(exact_sum), -kScaleExponent);
    const double bound = kUnitRoundoff * std::abs(s) +
        (1.0 + kUnitRoundoff) * gamma(m - 1.0) * m * kUnitRoundoff * (1.0 + gamma(m)) * magnitudes;
    // value() and the plain sum are multiples of 2^-62 too, so their errors are exact.
    const double error = std::abs(std::ldexp(as_double(scaled(sum.value()) - exact_sum), -kScaleExponent));
    ASSERT_LE(error, bound) << "n = " << n;
    worst_ratio = std::max(worst_ratio, error / std::max(bound, 1e-300));
    const double plain_error = std::abs(std::ldexp(as_double(scaled(plain) - exact_sum), -kScaleExponent));
    if (plain_error > bound) plain_exceeded_bound = true;
  }
  std::cout << "worst error / bound = " << worst_ratio << " over " << kSamples << " samples\n";
  EXPECT_TRUE(plain_exceeded_bound) << "the data did not challenge a plain running sum";
  EXPECT_TRUE(sum.finite());
}

TEST(CompensatedSum, OverflowIsReportedAndClearStartsAgain) {
  CompensatedSum sum;
  const double huge = std::numeric_limits<double>::max();
  sum.add(huge);
  EXPECT_TRUE(sum.finite());
  sum.add(huge);
  EXPECT_FALSE(sum.finite());
  EXPECT_FALSE(std::isfinite(sum.value()));
  sum.clear();
  sum.add(1.5);
  sum.add_difference(2.0, 0.25);
  EXPECT_TRUE(sum.finite());
  EXPECT_EQ(sum.value(), 3.25);
}

TEST(CompensatedSum, BufferSumRecoversWhatAPlainSumLoses) {
  const double values[] = {1e16, 1.0, -1e16, 3.0,
                           0.5};  // a plain left-to-right sum gives 3.5, the truth is 4.5
  const CompensatedSum sum = compensated_sum(values, 5);
  EXPECT_EQ(sum.value(), 4.5);
}

}  // namespace
}  // namespace accelid
