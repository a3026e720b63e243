#include "accelid/estimate/kernels/quantiles.hpp"

#include <cassert>
#include <istream>
#include <ostream>

// <iostream>'s include guard keeps iostream's static objects out of the core (header); what Boost.Math uses of
// it (<istream>, <ostream>) is included above.
#if defined(__GLIBCXX__) && !defined(_GLIBCXX_IOSTREAM)
#define _GLIBCXX_IOSTREAM 1
#endif
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/fisher_f.hpp>

namespace accelid {

// Valid arguments (the preconditions): Boost.Math's default policy does not throw for them.
double chi_squared_upper_quantile(double dof, double a) noexcept {
  assert(dof > 0.0 && a > 0.0 && a < 1.0);
  return boost::math::quantile(boost::math::complement(boost::math::chi_squared(dof), a));
}

double fisher_f_upper_quantile(double dof1, double dof2, double a) noexcept {
  assert(dof1 > 0.0 && dof2 > 0.0 && a > 0.0 && a < 1.0);
  return boost::math::quantile(boost::math::complement(boost::math::fisher_f(dof1, dof2), a));
}

}  // namespace accelid
