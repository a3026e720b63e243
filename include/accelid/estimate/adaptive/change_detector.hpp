// accelid/estimate/adaptive/change_detector.hpp: the adaptive estimator's detector of a change of alpha_P, a
// two-sided CUSUM on its normalised innovations that knows how correlated they are.
//
// The test (Page 1954; F. Gustafsson, "Adaptive Filtering and Change Detection", Wiley 2000, ch. 3). With v
// the innovation normalised to unit variance and clipped at the outlier gate,
//     g+ = max(0, g+ + w - k),   g- = max(0, g- - w - k),   alarm at g+ > h or g- > h,   w = v / sqrt(f),
// drift k (change_drift), threshold h (change_threshold). For white v (f = 1) the mean time between false
// alarms is ~e^{2k(h + 1.166)} / (2 k^2) (Siegmund's approximation; 1e22 samples at k = 0.5, h = 50), and a
// change of delta stds per sample is signalled after ~h / (delta - k) samples.
//
// The noise model. The CUSUM's false-alarm rate rests on the increments being independent. Coloured sensor
// noise makes the innovations correlated: with AR(1) noise of a 5 s correlation time at 10 Hz a run of m
// innovations has ~50 times the variance m of white ones, so the sums climb past h on noise alone (about one
// false alarm per 2500 samples measured on the records), and each false alarm restarts the alpha_P
// memory. f is the innovations' long-run variance ratio, 1 + 2 sum_k r_k (whiteness_test.hpp: estimated from
// the consistency monitor's lagged sums while its whiteness test finds correlation, 1 otherwise). Dividing by
// sqrt(f) gives increments whose sums over many samples have the variance of white ones, so the white-noise
// false-alarm rate holds again; the price is sensitivity, a change must be sqrt(f) times larger to be seen,
// which is what the noise allows: a level change is indistinguishable from a slow noise excursion of the same
// size. On white data f = 1 and the detector is the plain CUSUM.
//
// The size of an alarmed change, shift(): the mean of v (not w) since the alarming sum left 0.
// push() is O(1), noexcept, allocation-free.
#pragma once

namespace accelid::adaptive {

class ChangeDetector {
 public:
  ChangeDetector() = default;
  /// threshold h > 0, drift k > 0, clip > 0 (the owner validates them).
  ChangeDetector(double threshold, double drift, double clip) noexcept
      : threshold_(threshold), drift_(drift), clip_(clip) {}

  /// One normalised innovation v and the long-run variance ratio f >= 1 of the innovations (1: white).
  /// Returns true on an alarm (the sums restart at 0).
  bool push(double v, double variance_ratio) noexcept;
  /// Mean normalised innovation since the alarming sum left 0 (the missed level in innovation stds); valid
  /// after push() returned true.
  double shift() const noexcept { return shift_; }
  void reset() noexcept;

  double up() const noexcept { return up_; }
  double down() const noexcept { return down_; }

 private:
  double threshold_ = 50.0, drift_ = 0.5, clip_ = 10.0;
  double up_ = 0.0, down_ = 0.0;
  double run_up_ = 0.0, run_sum_up_ = 0.0, run_down_ = 0.0, run_sum_down_ = 0.0;  // since each sum left 0
  double shift_ = 0.0;
};

}  // namespace accelid::adaptive
