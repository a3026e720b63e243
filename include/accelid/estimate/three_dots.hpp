// accelid/estimate/three_dots.hpp: three inner products with one signal window in one pass over it, the inner
// loops of the ADALINE (three neurons, adaline.hpp) and of the direct sliding LSQ (sliding_lsq.hpp).
//
//   three_dots(w0, w1, w2, x)   = (w0 . x, w1 . x, w2 . x): three arbitrary weight rows (ADALINE).
//   sum_and_two_dots(c, s, x)   = (sum x, c . x, s . x): the least-squares case, where one row of the basis is
//                                 the constant 1 (alpha_P), so only two weight rows are read.
//
// Why one pass: three separate dot products read the window x three times and each runs one dependency chain of
// additions; here every block of samples of x is loaded once and feeds all three sums. Why that block is two SIMD
// packets wide (2 x 2 doubles with SSE2, 2 x 8 with AVX-512): two independent accumulators per sum hide the
// latency of the additions, and the 3 x 2 accumulators plus the loads still fit the register file (wider
// blocks spill and ran 1.8x slower in our measurements). What remains is the hardware bound: per sample, 4 loads
// and 3 multiply-adds for three_dots, 3 loads, 2 multiply-adds and 1 addition for sum_and_two_dots, against 2
// loads and 1 multiply-add of one plain dot product (README "Performance": BM_LsqDirect against BM_EigenDot).
// Rounding: the partial sums are added at the end (a different association than a sequential sum; both are
// accurate to K eps relative to sum |w_i x_i|).
#pragma once

#include <Eigen/Core>

#include "accelid/types.hpp"

namespace accelid {

namespace detail {

/// Samples per block of the one-pass loops: two SIMD packets of doubles for the instruction set compiled for
/// (Eigen's packet width: 1 without vectorisation, 2 SSE2, 4 AVX, 8 AVX-512).
inline constexpr int kThreeDotsBlock = 2 * Eigen::internal::packet_traits<double>::size;

/// The one-pass loop of both: row 0 is w0, or the constant 1 when kConstantRow0 (w0 is then not read).
template <bool kConstantRow0>
inline Vector3 one_pass_dots(const double* w0, const double* w1, const double* w2, const double* x,
                             Eigen::Index size) noexcept {
  using Block = Eigen::Array<double, kThreeDotsBlock, 1>;
  using ConstBlock = Eigen::Map<const Block>;
  Block s0 = Block::Zero(), s1 = Block::Zero(), s2 = Block::Zero();
  Eigen::Index i = 0;
  for (; i + kThreeDotsBlock <= size; i += kThreeDotsBlock) {
    const Block xi = ConstBlock(x + i);
    if constexpr (kConstantRow0) {
      s0 += xi;
    } else {
      s0 += ConstBlock(w0 + i) * xi;
    }
    s1 += ConstBlock(w1 + i) * xi;
    s2 += ConstBlock(w2 + i) * xi;
  }
  Vector3 out(s0.sum(), s1.sum(), s2.sum());
  for (; i < size; ++i) {
    if constexpr (kConstantRow0) {
      out(0) += x[i];
    } else {
      out(0) += w0[i] * x[i];
    }
    out(1) += w1[i] * x[i];
    out(2) += w2[i] * x[i];
  }
  return out;
}

}  // namespace detail

/// (w0 . x, w1 . x, w2 . x) over `size` contiguous values each. Allocation-free.
inline Vector3 three_dots(const double* w0, const double* w1, const double* w2, const double* x,
                          Eigen::Index size) noexcept {
  return detail::one_pass_dots<false>(w0, w1, w2, x, size);
}

/// (sum x, c . x, s . x) over `size` contiguous values each. Allocation-free.
inline Vector3 sum_and_two_dots(const double* c, const double* s, const double* x, Eigen::Index size) noexcept {
  return detail::one_pass_dots<true>(nullptr, c, s, x, size);
}

}  // namespace accelid
