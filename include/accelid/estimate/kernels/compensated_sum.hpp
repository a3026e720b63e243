// accelid/estimate/kernels/compensated_sum.hpp: a running sum that carries its own rounding error, for the sum of the
// sliding LSQ window (sliding_lsq.hpp, direct form), which slides by one addition and one subtraction per sample.
//
// Why compensated: a plain running sum keeps the rounding of every value that ever passed through it. A sample of
// size Y rounds the sum by up to u Y on the way in and again on the way out (u = 2^-53, the unit roundoff), and
// that error stays after the sample has left; a spike of 1e12 among samples of size 1e3 leaves ~1e-4 behind.
// Here every addition is an error-free transformation (TwoSum: s + e == a + b exactly, Knuth), the errors e are
// summed separately, and value() returns sum + compensation. That is Ogita, Rump & Oishi's Sum2, except that
// add_difference() adds a - b as two TwoSums (a + (-b) first, then into the sum); the same proof bounds it. After
// n TwoSums since construction or clear(), on terms p_i (the differences count as two terms each),
//     |value() - sum p_i| <= u |sum p_i| + gamma_n^2 sum |p_i|,    gamma_n = n u / (1 - n u):
// as accurate as a sum in twice the working precision, rounded once, plus a term that keeps the magnitudes of
// every term since the last clear. A spike Y that has left therefore still counts 2 gamma_n^2 Y until the owner
// recomputes the sum (SlidingLsq: n <= K + 2 max(K, 4096), so ~4e-24 Y for K <= 4096: 4e-12 for Y = 1e12).
// Cost: 7 floating-point operations per add() and 14 per add_difference(), instead of 1.
// -ffast-math would break it (it may simplify the error terms to zero); the project never enables it.
//
// References: D. E. Knuth, The Art of Computer Programming, vol. 2, 3rd ed., 4.2.2 (TwoSum); T. Ogita,
// S. M. Rump, S. Oishi, "Accurate sum and dot product", SIAM J. Sci. Comput. 26(6), 2005, Algorithm 4.4 (Sum2)
// and Proposition 4.5 (its bound, the one above with n - 1 for n).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace accelid {

/// a + b as the rounded sum and its exact rounding error: sum + error == a + b exactly (finite inputs, no
/// overflow). Branch-free, valid for any order of magnitudes (Knuth's TwoSum, 6 operations).
struct TwoSum {
  double sum;
  double error;
};
inline TwoSum two_sum(double a, double b) noexcept {
  const double sum = a + b;
  const double b_part = sum - a;
  const double a_part = sum - b_part;
  return {sum, (a - a_part) + (b - b_part)};
}

/// A sum of many terms accurate to about one rounding of the result (Sum2-type, see the file comment).
class CompensatedSum {
 public:
  /// Adds x.
  void add(double x) noexcept {
    const TwoSum t = two_sum(sum_, x);
    sum_ = t.sum;
    compensation_ += t.error;
  }
  /// Adds a - b (both as terms of the sum: the difference is not rounded first).
  void add_difference(double a, double b) noexcept {
    const TwoSum difference =
        two_sum(a, -b);  // independent of the running sum: overlaps with the previous add
    const TwoSum t = two_sum(sum_, difference.sum);
    sum_ = t.sum;
    compensation_ += difference.error + t.error;
  }
  /// The sum of all terms since construction or clear().
  double value() const noexcept { return sum_ + compensation_; }
  /// False once the running sum has overflowed (or a non-finite term was added): value() is then Inf or NaN
  /// and stays so; recompute from the terms.
  bool finite() const noexcept { return std::isfinite(sum_); }
  void clear() noexcept {
    sum_ = 0.0;
    compensation_ = 0.0;
  }

 private:
  double sum_ = 0.0;
  double compensation_ = 0.0;
};

/// The compensated sum of `size` contiguous values.
inline CompensatedSum compensated_sum(const double* x, Eigen::Index size) noexcept {
  CompensatedSum sum;
  for (Eigen::Index i = 0; i < size; ++i) sum.add(x[i]);
  return sum;
}

}  // namespace accelid
