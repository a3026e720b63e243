// accelid/estimate/kernels/window_dots.hpp: two or three inner products with one signal window in one pass over it, the
// inner loops of the ADALINE (three neurons, adaline.hpp) and of the sliding LSQ (sliding_lsq.hpp).
//
//   three_dots(w0, w1, w2, x)   = (w0 . x, w1 . x, w2 . x): three arbitrary weight rows (ADALINE).
//   two_dots(w0, w1, x)         = (w0 . x, w1 . x): the direct LSQ output, whose third projection (the sum of
//                                 the window, for the constant row of the basis) slides in O(1) instead.
//   sum_and_two_dots(c, s, x)   = (sum x, c . x, s . x): the LSQ re-anchor, all three projections from scratch.
//
// Why one pass: separate dot products read the window x once each and each runs one dependency chain of
// additions; here every block of samples of x is loaded once and feeds all sums. Block widths (in SIMD packets of
// doubles: 2 with SSE2, 4 AVX, 8 AVX-512): the accumulators per sum must hide the latency of the additions, and
// all accumulators plus the loaded block must fit the 16 vector registers of SSE2 and AVX (AVX-512 has 32; the
// release build targets SSE2). three_dots and sum_and_two_dots use blocks of 2 packets (3 x 2 accumulators;
// wider blocks spilled and ran slower: BM_ThreeDots); two_dots uses 4 (2 x 4 accumulators), which also
// made its speed independent of where the linker places the loop (docs/performance.md). The hardware bound per
// sample: 4 loads and 3 multiply-adds for three_dots, 3 loads and 2 multiply-adds for two_dots, against 2 loads
// and 1 multiply-add of one plain dot product; two_dots runs at its loads' bound (BM_TwoDots against one dot product).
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

/// Samples per block of two_dots: four SIMD packets, four independent accumulators per sum.
inline constexpr int kTwoDotsBlock = 4 * Eigen::internal::packet_traits<double>::size;

}  // namespace detail

/// (w0 . x, w1 . x, w2 . x) over `size` contiguous values each. Allocation-free.
inline Vector3 three_dots(const double* w0, const double* w1, const double* w2, const double* x,
                          Eigen::Index size) noexcept {
  return detail::one_pass_dots<false>(w0, w1, w2, x, size);
}

/// (w0 . x, w1 . x) over `size` contiguous values each. Allocation-free.
inline Vector2 two_dots(const double* w0, const double* w1, const double* x, Eigen::Index size) noexcept {
  using Block = Eigen::Array<double, detail::kTwoDotsBlock, 1>;
  using ConstBlock = Eigen::Map<const Block>;
  Block s0 = Block::Zero(), s1 = Block::Zero();
  Eigen::Index i = 0;
  for (; i + detail::kTwoDotsBlock <= size; i += detail::kTwoDotsBlock) {
    const Block xi = ConstBlock(x + i);
    s0 += ConstBlock(w0 + i) * xi;
    s1 += ConstBlock(w1 + i) * xi;
  }
  Vector2 out(s0.sum(), s1.sum());
  for (; i < size; ++i) {
    out(0) += w0[i] * x[i];
    out(1) += w1[i] * x[i];
  }
  return out;
}

/// (sum x, c . x, s . x) over `size` contiguous values each. Allocation-free.
inline Vector3 sum_and_two_dots(const double* c, const double* s, const double* x,
                                Eigen::Index size) noexcept {
  return detail::one_pass_dots<true>(nullptr, c, s, x, size);
}

}  // namespace accelid
