#include "accelid/estimate/adaptive/covariance_kernels.hpp"

namespace accelid::adaptive {
namespace {

constexpr int kN = kStateSize;
// Column-major element (i, j) of a kN x kN matrix's storage.
constexpr int at(int i, int j) { return i + kN * j; }

}  // namespace

void predict_covariance(const Jacobian& transition, const Covariance& covariance,
                        const Covariance& process_noise, Covariance& predicted) noexcept {
  // M = F P, then M F^T, through the structure of F.
  const double* f = transition.data();
  const double* p = covariance.data();
  const double f_drift = f[at(kOmega0, kDrift)];
  double m[kN * kN];
  for (int j = 0; j < kN; ++j) {
    for (int i = 0; i < kN; ++i) m[at(i, j)] = p[at(i, j)];
    for (int i = 0; i < 2; ++i) {
      double sum = 0.0;
      for (int k = 0; k < kN; ++k) sum += f[at(i, k)] * p[at(k, j)];
      m[at(i, j)] = sum;
    }
    m[at(kOmega0, j)] += f_drift * p[at(kDrift, j)];
  }
  double* out = predicted.data();
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) out[at(i, j)] = m[at(i, j)];
    for (int j = 0; j < 2; ++j) {
      double sum = 0.0;
      for (int k = 0; k < kN; ++k) sum += m[at(i, k)] * f[at(j, k)];
      out[at(i, j)] = sum;
    }
    out[at(i, kOmega0)] += f_drift * m[at(i, kDrift)];
  }
  const double* q = process_noise.data();
  for (int j = 0; j < kN; ++j) {
    for (int i = 0; i <= j; ++i) {
      const double value = 0.5 * (out[at(i, j)] + out[at(j, i)]) + q[at(i, j)];
      out[at(i, j)] = value;
      out[at(j, i)] = value;
    }
  }
}

void joseph_update(const State& gain, double r, Covariance& covariance) noexcept {
  // A = (I - K H) P = P - K (H P), then A (I - K H)^T = A - (A H^T) K^T. Exactly symmetric as computed
  // (mirrored); rounding may leave a smallest eigenvalue a few ulps below 0 once P is nearly singular
  // (harmless: S >= sigma^2; a negative diagonal is reported by the filter).
  double* p = covariance.data();
  const double* k = gain.data();
  double left[kN * kN];
  for (int j = 0; j < kN; ++j) {
    const double hp = p[at(kAngle, j)] + p[at(kOffset, j)];  // (H P)_j
    for (int i = 0; i < kN; ++i) left[at(i, j)] = p[at(i, j)] - k[i] * hp;
  }
  for (int i = 0; i < kN; ++i) {
    const double left_ht = left[at(i, kAngle)] + left[at(i, kOffset)];  // (A H^T)_i
    for (int j = 0; j < kN; ++j) p[at(i, j)] = left[at(i, j)] - left_ht * k[j] + r * k[i] * k[j];
  }
  for (int j = 0; j < kN; ++j) {
    for (int i = 0; i < j; ++i) {
      const double value = 0.5 * (p[at(i, j)] + p[at(j, i)]);
      p[at(i, j)] = value;
      p[at(j, i)] = value;
    }
  }
}

}  // namespace accelid::adaptive
