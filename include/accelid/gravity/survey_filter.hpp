// accelid/gravity/survey_filter.hpp: the low-pass filters of a gravity survey and the resolution they give.
//
// A filter of length L seconds at step dt has n = 2 round(L / (2 dt)) + 1 taps w_k, k = -(n-1)/2 .. (n-1)/2,
// normalised to sum w_k = 1 (DC gain 1) and symmetric (w_k = w_-k):
//   blackman:L   w_k ~ 0.42 + 0.5 cos(2 pi k / (n-1)) + 0.08 cos(4 pi k / (n-1))   (Blackman window; Harris
//                1978, Proc. IEEE 66(1), 51-83; the usual marine/airborne choice, e.g. 240 s)
//   gaussian:L   w_k ~ exp(-(k dt)^2 / (2 s^2)), s = L / 6 (truncated at +-3 s)
//   none         a single tap 1
// Recorded files are filtered zero-phase: y_i = sum_k w_k x_{i+k}, the window centred on i (a symmetric FIR
// has a real frequency response: no phase shift, no delay). Live data (--follow) can only use the past: the
// causal filter y_i = sum_k w_k x_{i-(n-1)/2+k} is the same output delayed by (n-1)/2 dt = L/2 (CausalFir's
// delay()); its time stamp is the newest sample's.
// Gaps (NaN) are left out and the remaining weights renormalised; a row whose window was not complete (a gap,
// or the record's edge) is flagged so that the caller can say so.
// Resolution (the survey convention, e.g. shipgrav, DGP): half-wavelength = L x median speed / 2.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace accelid {

struct SurveyFilter {
  enum class Kind { kNone, kBlackman, kGaussian };
  Kind kind = Kind::kBlackman;
  double length_s = 240.0;  ///< L, s (> 0 unless kNone)
  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// "blackman:S", "gaussian:S", "none"; throws std::invalid_argument naming `what` and the accepted forms.
SurveyFilter parse_survey_filter(std::string_view text, std::string_view what = "--filter");
std::string to_string(const SurveyFilter& filter);

/// The taps at step `dt` (> 0): odd count, symmetric, sum 1.
std::vector<double> filter_taps(const SurveyFilter& filter, double dt);
/// The lowest frequency (Hz) at which |H(f)| of `taps` at step `dt` falls to `level` (e.g. 0.5 for -6 dB),
/// found on a fine grid and refined by bisection; NaN if it never does below the Nyquist frequency.
double filter_cutoff_hz(std::span<const double> taps, double dt, double level);

/// The same for the filter in series with another system whose |H| is tabulated (`frequency` increasing, Hz,
/// `magnitude` >= 0; e.g. an estimator's response from `accelid response`): the lowest frequency where
/// |H_filter(f)| x |H_other(f)| falls to `level`, |H_other| interpolated linearly between the table's points
/// (its first value below the table, its last above). Throws std::invalid_argument on a bad table.
double filter_cutoff_hz(std::span<const double> taps, double dt, double level,
                        std::span<const double> frequency, std::span<const double> magnitude);

struct FilteredSeries {
  std::vector<double> value;  ///< NaN where less than half of the window's weight had data
  std::vector<char> complete;  ///< 1 where the whole window had data
};
/// Zero-phase filtering of `x` (NaN = gap) with the centred window.
FilteredSeries filter_zero_phase(std::span<const double> taps, std::span<const double> x);

/// The causal form for live data: push() one sample, returns the filtered value of the sample (n-1)/2 steps
/// back (NaN until the window is full or while a gap is in it). No allocation after construction.
class CausalFir {
 public:
  explicit CausalFir(std::vector<double> taps);
  double push(double x) noexcept;
  /// (n-1)/2 samples: multiply by dt for the delay in seconds.
  std::size_t delay_samples() const noexcept { return (taps_.size() - 1) / 2; }
  void reset() noexcept;

 private:
  std::vector<double> taps_;
  std::vector<double> ring_;
  std::size_t next_ = 0, filled_ = 0;
};

}  // namespace accelid
