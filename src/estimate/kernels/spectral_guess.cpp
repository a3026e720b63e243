#include "accelid/estimate/kernels/spectral_guess.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <unsupported/Eigen/FFT>
#include <vector>

namespace accelid {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

double hann(std::size_t k, std::size_t n) {
  return 0.5 - 0.5 * std::cos(kTwoPi * (static_cast<double>(k) + 0.5) / static_cast<double>(n));
}

// Amplitude at `rate` (rad per sample) of x[begin, end), Hann-windowed: 2 |sum w x e^{-i rate k}| / sum w.
double amplitude_at(const std::vector<double>& x, std::size_t begin, std::size_t end, double rate) {
  const std::size_t n = end - begin;
  std::complex<double> sum = 0.0;
  double weight = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double w = hann(k, n);
    sum += w * x[begin + k] * std::polar(1.0, -rate * static_cast<double>(k));
    weight += w;
  }
  return 2.0 * std::abs(sum) / weight;
}

}  // namespace

void SpectralGuessOptions::validate() const {
  if (!(min_periods >= 1.0 && std::isfinite(min_periods)))
    throw std::invalid_argument("min_periods = " + std::to_string(min_periods) + " is out of range: >= 1");
  if (!(min_peak_ratio >= 0.0 && std::isfinite(min_peak_ratio)))
    throw std::invalid_argument("min_peak_ratio = " + std::to_string(min_peak_ratio) +
                                " is out of range: >= 0");
}

SpectralGuess spectral_guess(std::span<const double> alpha, double dt, const SpectralGuessOptions& options) {
  options.validate();
  SpectralGuess g;
  const std::size_t n = alpha.size();
  double mean = 0.0;
  long finite = 0;
  for (double a : alpha) {
    if (std::isfinite(a)) {
      mean += a;
      ++finite;
    }
  }
  g.samples = finite;
  if (finite < 16 || !(dt > 0.0)) return g;
  mean /= static_cast<double>(finite);
  // Detrend: the least-squares line through the finite samples (gaps filled with it).
  double st = 0.0, stt = 0.0, sx = 0.0, stx = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(alpha[k])) continue;
    const double t = static_cast<double>(k), x = alpha[k] - mean;
    st += t;
    stt += t * t;
    sx += x;
    stx += t * x;
  }
  const double m = static_cast<double>(finite);
  const double denominator = m * stt - st * st;
  const double slope = denominator > 0.0 ? (m * stx - st * sx) / denominator : 0.0;
  const double offset = (sx - slope * st) / m;
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k)
    x[k] = std::isfinite(alpha[k]) ? alpha[k] - mean - offset - slope * static_cast<double>(k) : 0.0;

  // Noise from third differences of consecutive finite samples.
  std::vector<double> d3;
  for (std::size_t k = 3; k < n; ++k) {
    if (std::isfinite(alpha[k]) && std::isfinite(alpha[k - 1]) && std::isfinite(alpha[k - 2]) &&
        std::isfinite(alpha[k - 3]))
      d3.push_back(std::abs(alpha[k] - 3.0 * alpha[k - 1] + 3.0 * alpha[k - 2] - alpha[k - 3]));
  }
  if (!d3.empty()) {
    auto mid = d3.begin() + static_cast<std::ptrdiff_t>(d3.size() / 2);
    std::nth_element(d3.begin(), mid, d3.end());
    g.noise_std = 1.482602218505602 * *mid / std::sqrt(20.0);
  }

  std::size_t size = 1;
  while (size < 4 * n) size <<= 1;
  std::vector<double> windowed(size, 0.0);
  double weight = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double w = hann(k, n);
    windowed[k] = w * x[k];
    weight += w;
  }
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spectrum;
  fft.fwd(spectrum, windowed);
  const std::size_t half = size / 2;
  // Bin k is k n / size periods in the window.
  const double bins_per_period = static_cast<double>(size) / static_cast<double>(n);
  const auto first = static_cast<std::size_t>(std::ceil(options.min_periods * bins_per_period));
  if (first + 2 >= half) return g;
  std::vector<double> power(half);
  for (std::size_t k = 0; k < half; ++k) power[k] = std::norm(spectrum[k]);
  std::size_t peak = first;
  for (std::size_t k = first; k + 1 < half; ++k)
    if (power[k] > power[peak]) peak = k;
  // The searched bins' noise: the median / ln 2 (exponential bins), robust to the peak itself.
  std::vector<double> searched(power.begin() + static_cast<std::ptrdiff_t>(first), power.end() - 1);
  auto mid = searched.begin() + static_cast<std::ptrdiff_t>(searched.size() / 2);
  std::nth_element(searched.begin(), mid, searched.end());
  const double noise_power = std::max(*mid / std::numbers::ln2, 1e-300);
  g.peak_ratio = power[peak] / noise_power;
  const double threshold = options.min_peak_ratio > 0.0
      ? options.min_peak_ratio
      : std::log(static_cast<double>(searched.size()) / bins_per_period) + 10.0;
  // A slower component (a swing with fewer than min_periods periods in the window, or what the line left
  // of a curved trend) that outweighs the peak: the window is too short to tell.
  const bool edge =
      *std::max_element(power.begin() + 1, power.begin() + static_cast<std::ptrdiff_t>(first)) > power[peak];
  double delta = 0.0;
  if (power[peak - 1] > 0.0 && power[peak + 1] > 0.0 && power[peak] > 0.0) {
    const double l0 = std::log(power[peak - 1]), l1 = std::log(power[peak]), l2 = std::log(power[peak + 1]);
    const double curvature = l0 - 2.0 * l1 + l2;
    if (curvature < 0.0) delta = std::clamp(0.5 * (l0 - l2) / curvature, -0.5, 0.5);
  }
  const double rate_per_sample = kTwoPi * (static_cast<double>(peak) + delta) / static_cast<double>(size);
  g.rate = rate_per_sample / dt;
  g.periods = rate_per_sample * static_cast<double>(n) / kTwoPi;
  g.amplitude = 2.0 * std::sqrt(power[peak]) / weight;
  const std::size_t halfway = n / 2;
  const double a1 = amplitude_at(x, 0, halfway, rate_per_sample);
  const double a2 = amplitude_at(x, halfway, n, rate_per_sample);
  const double separation = static_cast<double>(halfway) * dt;  // between the halves' centres
  g.xi = a1 > 0.0 && a2 > 0.0 ? std::clamp(std::log(a1 / a2) / separation, 0.0, 0.5 * g.rate) : 0.0;
  g.omega0 = std::hypot(g.rate, g.xi);
  if (g.peak_ratio < threshold) {
    g.status = Status::kRankDeficient;
  } else if (edge || g.periods < options.min_periods) {
    g.status = Status::kWarmup;
  } else {
    g.status = Status::kOk;
  }
  return g;
}

std::string describe(const SpectralGuess& g) {
  std::ostringstream s;
  s.precision(4);
  s << "dominant rate " << g.rate << " rad/s (w0 " << g.omega0 << " rad/s, xi " << g.xi << " 1/s), amplitude "
    << g.amplitude << ", noise std " << g.noise_std << ", peak " << g.peak_ratio << "x the noise power, "
    << g.periods << " periods in " << g.samples << " samples";
  return s.str();
}

}  // namespace accelid
