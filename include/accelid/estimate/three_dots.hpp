// accelid/estimate/three_dots.hpp: (w0 . x, w1 . x, w2 . x) in one pass over x, the inner loop of the direct
// sliding LSQ (three coefficient rows, sliding_lsq.hpp) and of the ADALINE (three neurons, adaline.hpp).
//
// Why one pass: three separate dot products read the window x three times and each runs one dependency chain of
// additions; here every block of 4 samples of x is loaded once and feeds all three rows, with 4 independent
// partial sums per row. What remains is the bound of the hardware: 4 loads and 3 multiply-adds per sample, about
// twice one plain dot product of the same length (README "Performance": BM_LsqDirect against BM_EigenDot).
// Rounding: the partial sums are added at the end (a different association than a sequential sum; both are
// accurate to K eps relative to sum |w_i x_i|).
#pragma once

#include <Eigen/Core>

#include "accelid/types.hpp"

namespace accelid {

/// (w0 . x, w1 . x, w2 . x) over `size` contiguous values each. Allocation-free.
inline Vector3 three_dots(const double* w0, const double* w1, const double* w2, const double* x,
                          Eigen::Index size) noexcept {
  using Block = Eigen::Array<double, 4, 1>;
  using ConstBlock = Eigen::Map<const Block>;
  Block s0 = Block::Zero(), s1 = Block::Zero(), s2 = Block::Zero();
  Eigen::Index i = 0;
  for (; i + 4 <= size; i += 4) {
    const Block xi = ConstBlock(x + i);
    s0 += ConstBlock(w0 + i) * xi;
    s1 += ConstBlock(w1 + i) * xi;
    s2 += ConstBlock(w2 + i) * xi;
  }
  Vector3 out(s0.sum(), s1.sum(), s2.sum());
  for (; i < size; ++i) {
    out(0) += w0[i] * x[i];
    out(1) += w1[i] * x[i];
    out(2) += w2[i] * x[i];
  }
  return out;
}

}  // namespace accelid
