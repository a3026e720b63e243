// accelid/estimate/kernels/spectral_guess.hpp: a first guess of the oscillation from the data alone (no w0
// given), for the start-up of the methods that identify w0 and xi themselves.
//
// Purpose. The start-up fit of the adaptive estimator (adaptive_fit.hpp) searches rates within 0.4-1.6 of a
// first guess over a window of a few periods of that guess: a guess 2x off either way puts the swing outside
// the search, or the window holds too little of it. A periodogram needs no guess: its peak is the dominant
// frequency of whatever the window holds, and a window of several periods pins it to a fraction of a bin.
//
// Method.
//  1. The finite samples of the span, gaps (NaN) filled with the mean, a least-squares line removed (a
//     level, and a slow drift or the ramp of a hand that releases the element).
//  2. Hann window, zero-padded to a power of two >= 4 n, FFT (Eigen's FFT module); power |X_k|^2.
//  3. The peak among the bins of at least `min_periods` periods in the window (lower bins hold the leakage
//     of the trend and cannot give a rate to better than one period's worth), refined by a parabola through
//     the logarithms of the three bins around it (exact for a Gaussian peak, within ~1 % of a bin for the
//     Hann window's). A lower bin with more power than the peak (a slower swing, or the leakage of a curved
//     trend) means the window is too short to tell (kWarmup).
//  4. Significance: the peak power over the median power of the searched bins, / ln 2 (for noise alone the
//     bins are exponential, so the median is ln 2 times the mean): a peak above `min_peak_ratio` is an
//     oscillation (the largest of m exponential bins exceeds ln(m) + 10 with probability e^-10).
//  5. Amplitude: 2 |X_peak| / sum(w) (a sinusoid's, for the Hann window); damping xi: the log ratio of the
//     amplitudes at the found rate in the first and the second half (Hann-windowed single-bin DFTs) over the
//     time between their centres, clipped to [0, rate / 2]; w0^2 = rate^2 + xi^2 (the stable equilibrium's
//     relation; the start-up fit corrects for the pendulum's amplitude).
//  6. Noise: the robust std of the third differences, 1.4826 median |d3| / sqrt(20) (the oscillation is
//     removed to (w dt)^3 of its amplitude).
// Cost: one FFT of 4-8 n points, O(n log n); it allocates (a one-off before a start-up, not per sample).
//
// References: S. M. Kay, "Modern Spectral Estimation", Prentice Hall 1988, ch. 4 (periodogram) and 13
// (sinusoid frequency estimation); M. Gasior, J. L. Gonzalez, "Improving FFT frequency measurement
// resolution by parabolic and Gaussian spectrum interpolation", AIP Conf. Proc. 732 (2004) 276-285.
#pragma once

#include <cstddef>
#include <span>
#include <string>

#include "accelid/types.hpp"

namespace accelid {

struct SpectralGuessOptions {
  double min_periods = 4.0;  ///< fewest periods of the peak in the window for a trusted rate; >= 1
  double min_peak_ratio = 0.0;  ///< peak power / mean noise power for an oscillation; 0: ln(bins) + 10; >= 0

  /// Throws std::invalid_argument naming the field and its valid range.
  void validate() const;
};

/// What the data show. Rates in rad/s, amplitude and noise in the span's units.
struct SpectralGuess {
  /// kOk: an oscillation of at least min_periods periods; kWarmup: fewer than 16 finite samples, or the peak
  /// has fewer than min_periods periods in the window (a longer window may tell); kRankDeficient: no peak
  /// above the noise (no oscillation).
  Status status = Status::kWarmup;
  double rate = kNaN;  ///< the dominant angular rate (the damped rate of an oscillation), rad/s
  double omega0 = kNaN;  ///< sqrt(rate^2 + xi^2), rad/s
  double xi = kNaN;  ///< damping from the amplitude decay, 1/s
  double amplitude = kNaN;  ///< mean amplitude of the oscillation over the window
  double noise_std = kNaN;  ///< robust sensor-noise std from third differences
  double peak_ratio = kNaN;  ///< peak power / mean noise power of the searched bins
  double periods = kNaN;  ///< periods of `rate` in the window
  long samples = 0;  ///< finite samples used

  bool ok() const noexcept { return status == Status::kOk; }
};

/// The dominant oscillation of `alpha` (NaN = gap) sampled every `dt` s (the method of the header).
SpectralGuess spectral_guess(std::span<const double> alpha, double dt,
                             const SpectralGuessOptions& options = {});

/// A one-line account of `g` for messages: "dominant rate 10.9 rad/s (w0 10.9, xi 0.3 1/s), amplitude ...".
std::string describe(const SpectralGuess& g);

}  // namespace accelid
