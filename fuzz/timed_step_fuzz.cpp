// Fuzzes the timed steps, AdaptiveEkf::step(alpha, dt) and KalmanFilter::step(alpha, dt) (the Python
// step(alpha, dt) and run(alpha, t) call them): any dt (0, denormals, negative, NaN, Inf, 1e300, a random
// double) and any signal must give a row with a status; no abort, no UB, no step that runs unbounded.
// Layout: byte 0 picks the element (w0 in [0.05, 2] rad/s), then records of 2 bytes: the dt kind and the
// signal kind, each kind that needs a value followed by 8 bytes (a raw double).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"

namespace {

struct Bytes {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t at = 0;
  bool empty() const { return at >= size; }
  std::uint8_t byte() { return at < size ? data[at++] : 0; }
  double raw() {
    double v = 0.0;
    std::uint8_t b[8] = {};
    for (auto& x : b) x = byte();
    std::memcpy(&v, b, sizeof v);
    return v;
  }
};

double dt_of(Bytes& in, double nominal) {
  switch (in.byte() % 12) {
    case 0: return nominal;
    case 1: return 0.0;
    case 2: return std::numeric_limits<double>::denorm_min();
    case 3: return std::numeric_limits<double>::quiet_NaN();
    case 4: return -nominal;
    case 5: return 1e300;
    case 6: return std::numeric_limits<double>::infinity();
    case 7: return in.raw();
    case 8: return nominal * (1.0 + (in.byte() - 128.0) / 512.0);  // jitter
    case 9: return nominal * (1.0 + in.byte() * 8.0);  // a gap the filters bridge
    case 10: return 3e8;
    default: return 1e-300;
  }
}

double alpha_of(Bytes& in, double t, double w0) {
  switch (in.byte() % 6) {
    case 0:
      return 100.0 + 1800.0 * std::exp(-0.005 * t) * std::sin(w0 * t + 0.7) + (in.byte() - 128.0) / 64.0;
    case 1: return std::numeric_limits<double>::quiet_NaN();
    case 2: return in.raw();
    case 3: return 1e300;
    case 4: return -std::numeric_limits<double>::infinity();
    default: return 100.0 + (in.byte() - 128.0) / 32.0;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  Bytes in{data, size};
  const double w0 = 0.05 + 1.95 * in.byte() / 255.0;
  accelid::OscillatorParameters p;
  p.omega0 = w0;
  p.xi = 0.005;
  p.dt = 1.0;  // a short start-up (startup_periods 0.5: 31 samples at the lowest w0)
  accelid::AdaptiveEkf::Options options;
  options.startup_periods = 0.5;
  accelid::AdaptiveEkf adaptive(p, options);
  accelid::KalmanFilterOptions kalman_options;
  kalman_options.sigma = 1.0;
  kalman_options.q_r = 1e-4;
  accelid::KalmanFilter kalman(p, kalman_options);
  double t = 0.0;
  for (int i = 0; i < 4096 && !in.empty(); ++i) {
    const double dt = dt_of(in, p.dt);
    if (dt > 0.0 && std::isfinite(dt)) t += dt;
    const double alpha = alpha_of(in, t, w0);
    const accelid::Estimate a = adaptive.step(alpha, dt);
    const accelid::Estimate k = kalman.step(alpha, dt);
    if (static_cast<int>(a.status) >= accelid::kStatusCount ||
        static_cast<int>(k.status) >= accelid::kStatusCount)
      __builtin_trap();
  }
  return 0;
}
