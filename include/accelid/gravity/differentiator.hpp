// accelid/gravity/differentiator.hpp: first and second time derivatives of a sampled track (heights,
// latitude, longitude) by local polynomial least squares (Savitzky & Golay 1964, Anal. Chem. 36(8), 1627;
// for irregular time stamps, the same fit in the actual times).
//
// At sample i a polynomial of degree p is fitted (Householder QR, no normal equations) to the 2m+1 samples
// i-m .. i+m (near the ends, the 2m+1 samples nearest to i), in tau = (t_j - t_i) / s with s the window's
// half span; the derivatives are those of the fit at tau = 0:
//     x'(t_i) = c_1 / s,   x''(t_i) = 2 c_2 / s^2.
// Exact (to rounding) on every polynomial of degree <= p, at the ends too; both derivatives come from the one
// fit (the second derivative is not the first one differentiated again, nor its stencil applied twice).
// Noise gain: at a uniform step dt, x''(t_i) = sum_k d_k x_{i+k} / dt^2 with fixed weights d_k, so white noise
// of standard deviation sigma gives sigma'' = sigma sqrt(sum d_k^2) / dt^2 (second_derivative_noise_gain(),
// which returns sqrt(sum d_k^2); first_derivative_noise_gain() likewise with 1/dt). Its frequency response is
// -omega^2 up to about the polynomial's resolution, 1 / (2 m dt), and falls beyond: the high-frequency noise
// that remains is removed by the survey filter (survey_filter.hpp), which is much longer.
#pragma once

#include <span>
#include <vector>

namespace accelid {

struct DifferentiatorOptions {
  int degree = 4;  ///< polynomial degree p (>= 2): exact on polynomials up to this degree
  int half_width = 3;  ///< m: the fit uses 2m+1 samples; must give 2m+1 > degree
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

struct TrackDerivatives {
  std::vector<double> first;  ///< x'(t_i)
  std::vector<double> second;  ///< x''(t_i)
};

/// Derivatives of x(t) at every sample. `t` strictly increasing, same length as `x` (>= 2m+1), no NaN (asserted
/// by the caller's checks; a NaN gives NaN in the windows that hold it).
TrackDerivatives differentiate(std::span<const double> t, std::span<const double> x,
                               const DifferentiatorOptions& options = {});

/// sqrt(sum d_k^2) of the central weights at a uniform step (the noise gain above, per dt^2 / dt).
double second_derivative_noise_gain(const DifferentiatorOptions& options = {});
double first_derivative_noise_gain(const DifferentiatorOptions& options = {});

}  // namespace accelid
