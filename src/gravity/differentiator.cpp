#include "accelid/gravity/differentiator.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>

namespace accelid {

void DifferentiatorOptions::validate() const {
  if (degree < 2)
    throw std::invalid_argument("differentiator degree: must be >= 2 (got " + std::to_string(degree) + ")");
  if (degree > 10)
    throw std::invalid_argument("differentiator degree: must be <= 10 (got " + std::to_string(degree) + ")");
  if (half_width < 1 || 2 * half_width + 1 <= degree) {
    throw std::invalid_argument("differentiator half_width: 2 half_width + 1 must exceed the degree (got " +
                                std::to_string(half_width) + " for degree " + std::to_string(degree) + ")");
  }
}

namespace {

/// The weights that map the window's samples to (x', x'') at `centre` (index into the window), times in tau.
Eigen::MatrixXd fit_rows(std::span<const double> tau, int degree) {
  const int n = static_cast<int>(tau.size());
  Eigen::MatrixXd v(n, degree + 1);
  for (int j = 0; j < n; ++j) {
    double p = 1.0;
    for (int k = 0; k <= degree; ++k, p *= tau[j]) v(j, k) = p;
  }
  // Rows 1 and 2 of the least-squares solution operator (V^T V)^-1 V^T, through QR: solve for the identity.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(v);
  const Eigen::MatrixXd solution = qr.solve(Eigen::MatrixXd::Identity(n, n));
  return solution.middleRows(1, 2);
}

}  // namespace

TrackDerivatives differentiate(std::span<const double> t, std::span<const double> x,
                               const DifferentiatorOptions& options) {
  options.validate();
  const std::size_t n = t.size();
  const std::size_t width = 2 * static_cast<std::size_t>(options.half_width) + 1;
  if (x.size() != n) throw std::invalid_argument("differentiate: t and x differ in length");
  if (n < width) {
    throw std::invalid_argument("differentiate: " + std::to_string(n) + " samples, the fit needs " +
                                std::to_string(width));
  }
  TrackDerivatives out{std::vector<double>(n), std::vector<double>(n)};
  std::vector<double> tau(width);
  const std::size_t m = static_cast<std::size_t>(options.half_width);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t first = std::min(i >= m ? i - m : 0, n - width);
    const double scale = 0.5 * (t[first + width - 1] - t[first]);
    assert(scale > 0.0);
    for (std::size_t j = 0; j < width; ++j) tau[j] = (t[first + j] - t[i]) / scale;
    const Eigen::MatrixXd rows = fit_rows(tau, options.degree);
    double c1 = 0.0, c2 = 0.0;
    for (std::size_t j = 0; j < width; ++j) {
      c1 += rows(0, static_cast<Eigen::Index>(j)) * x[first + j];
      c2 += rows(1, static_cast<Eigen::Index>(j)) * x[first + j];
    }
    out.first[i] = c1 / scale;
    out.second[i] = 2.0 * c2 / (scale * scale);
  }
  return out;
}

namespace {

double central_gain(const DifferentiatorOptions& options, int row) {
  options.validate();
  const int width = 2 * options.half_width + 1;
  std::vector<double> tau(static_cast<std::size_t>(width));
  const double scale = options.half_width;  // dt = 1
  for (int j = 0; j < width; ++j) tau[static_cast<std::size_t>(j)] = (j - options.half_width) / scale;
  const Eigen::MatrixXd rows = fit_rows(tau, options.degree);
  const double factor = row == 0 ? 1.0 / scale : 2.0 / (scale * scale);
  return rows.row(row).norm() * factor;
}

}  // namespace

double second_derivative_noise_gain(const DifferentiatorOptions& options) { return central_gain(options, 1); }
double first_derivative_noise_gain(const DifferentiatorOptions& options) { return central_gain(options, 0); }

}  // namespace accelid
