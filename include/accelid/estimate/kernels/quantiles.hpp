// accelid/estimate/kernels/quantiles.hpp: the upper quantiles of the consistency tests' laws (chi-square, F).
//
// Why a header of its own: Boost.Math's root finders include <iostream> for their optional instrumentation, and
// with libstdc++ every translation unit that includes it constructs iostream's objects at start-up, which the
// core must not have (ctest core.symbols). quantiles.cpp is the one place that includes Boost.Math's
// distributions, with <iostream>'s include guard set; the tests' thresholds come from here.
#pragma once

namespace accelid {

/// Q with P(X > Q) = a for X ~ chi^2(dof). Preconditions (asserted): dof > 0, 0 < a < 1. Computed at
/// construction, not per sample (a root search).
double chi_squared_upper_quantile(double dof, double a) noexcept;

/// Q with P(X > Q) = a for X ~ F(dof1, dof2). Preconditions (asserted): dof1, dof2 > 0, 0 < a < 1.
double fisher_f_upper_quantile(double dof1, double dof2, double a) noexcept;

}  // namespace accelid
