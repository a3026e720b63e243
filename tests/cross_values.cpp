// accelid_cross_values: one deterministic record through every estimator of the registry, every row printed
// with 17 significant digits. scripts/cross-test runs it on the build machine and under qemu for a cross
// build, and compares the outputs with a relative tolerance: the same answer on every target.
//
// The record (no simulator: this links only accelid::core): alpha = alpha_P(t) + the linear damped
// oscillation + noise, 10 Hz, w0 0.1 rad/s, xi 0.005 1/s; alpha_P steps by 30" at 400 s, a 20-sample gap at
// 250 s and an 8-sample burst of outliers at 520 s, so the adaptive estimator's start-up, gating and
// re-acquisition run. The noise is an Irwin-Hall sum of 12 uniforms from a 64-bit LCG: integer arithmetic, so
// it is bit for bit the same on every target.
//
//   accelid_cross_values [samples]     (default 8000); prints "method row status v1 v2 ..." lines.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <vector>

#include "accelid/estimate/registry.hpp"
#include "accelid/model/parameters.hpp"

namespace {

class Noise {
 public:
  double next() noexcept {  // ~N(0, 1): sum of 12 U(0, 1) minus 6
    double sum = 0.0;
    for (int k = 0; k < 12; ++k) {
      state_ = state_ * 6364136223846793005ULL + 1442695040888963407ULL;
      sum += static_cast<double>(state_ >> 11) * 0x1.0p-53;
    }
    return sum - 6.0;
  }

 private:
  std::uint64_t state_ = 20261223ULL;
};

std::vector<double> make_record(std::size_t n, const accelid::OscillatorParameters& p) {
  std::vector<double> alpha(n);
  Noise noise;
  const double w = p.damped_rate();
  const double amplitude = 1800.0;  // ", 0.5 degree
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * p.dt;
    const double alpha_p = t < 400.0 ? 100.0 : 130.0;
    const double sample = alpha_p + amplitude * std::exp(-p.xi * t) * std::sin(w * t + 0.7) + noise.next();
    if (t >= 250.0 && t < 252.0) {
      alpha[i] = std::numeric_limits<double>::quiet_NaN();
    } else if (t >= 520.0 && t < 520.8) {
      alpha[i] = sample + 400.0;
    } else {
      alpha[i] = sample;
    }
  }
  return alpha;
}

}  // namespace

int main(int argc, char** argv) {
  const auto n = static_cast<std::size_t>(argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 8000UL);
  const accelid::OscillatorParameters params{};  // w0 0.1 rad/s, xi 0.005 1/s, dt 0.1 s
  const std::vector<double> alpha = make_record(n, params);
  accelid::EstimatorSettings settings;
  settings.kalman.sigma = 1.0;
  settings.lsq.sigma = 1.0;
  for (const accelid::Method method : accelid::all_methods()) {
    const std::unique_ptr<accelid::Estimator> estimator = accelid::make_estimator(method, params, settings);
    const auto name = accelid::to_string(method);
    for (std::size_t i = 0; i < n; ++i) {
      const accelid::Estimate e = estimator->step(alpha[i]);
      std::printf("%.*s %zu %s %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", static_cast<int>(name.size()),
                  name.data(), i, accelid::to_string(e.status).data(), e.alpha_p, e.alpha_c, e.alpha_s,
                  e.alpha_p_std, e.nis, e.omega0, e.xi);
    }
  }
  return 0;
}
