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
// false alarm per 2800 samples on constant-alpha_P records), and each false alarm restarts the alpha_P memory.
// f is the innovations' long-run variance ratio, 1 + 2 sum_k r_k: the sum of n of them has variance ~n f.
// Dividing by sqrt(f) gives increments whose sums have (at most) the variance of white ones, so the
// white-noise false-alarm rate holds again (it scales the reference k and the threshold h by sqrt(f) in
// units of v); the price is sensitivity, a change must be sqrt(f) times larger to be seen, which is what the
// noise allows: a level change is indistinguishable from a slow noise excursion of the same size. Scaling,
// not prewhitening: a prewhitened step shrinks to (1 - phi) of its size after its first sample.
//
// Where f comes from, push(v): identified by the detector itself from the v it is fed, by overlapping batch
// means, f_B = E[S_B^2 / B] / E[v^2] with S_B the sum of the last B = kBlock consumed values (f_B <= f for
// positive correlation, and a CUSUM run shorter than B sees at most f_B). The identification must not see a
// change: the innovations of a change not yet signalled are a slow excursion, and an f raised by them would
// hide the next change. So a value counts only after a delay: it waits in a queue of kDelay values, longer
// (up to kQueue) while either sum is above h / 2; an alarm discards the queue (the change's transient before
// the alarm) and the next kHoldoff values (the filter's settling after it). f is used only where significant:
// the lower confidence bound f_B / (1 + z sqrt(4 B / (3 n))) (the overlapping batch-means variance, n values
// counted, z = kSignificance), floored at 1 and clamped at kMaxRatio; on white innovations it stays 1, the
// plain CUSUM. The sums start only after the first 8 B values, which are counted at once (the start-up fit
// before them has assumed a constant level): with f = 1 there they would alarm on coloured noise.
// push(v, f) takes f from the caller instead.
//
// The size of an alarmed change, shift(): the mean of v (not w) since the alarming sum left 0.
// push() is O(1), noexcept, allocation-free (fixed arrays).
#pragma once

#include <array>

namespace accelid::adaptive {

class ChangeDetector {
 public:
  /// B, the batch-means block: long enough for the CUSUM runs that matter (h / k = 100 samples at the defaults).
  static constexpr int kBlock = 128;
  /// Values wait this many samples before they count (a change is signalled within it or is too small to
  /// matter), and at most kQueue while a sum is above h / 2.
  static constexpr int kDelay = 128;
  static constexpr int kQueue = 512;
  /// Values discarded after an alarm (the filter settling on the new level; 0.2 of the default memory).
  static constexpr int kHoldoff = 256;
  /// Values counted at most (the identification's memory, exponential beyond).
  static constexpr int kMemory = 8192;
  /// z of the lower confidence bound on f, and the largest f used.
  static constexpr double kSignificance = 3.0;
  static constexpr double kMaxRatio = 100.0;

  ChangeDetector() = default;
  /// threshold h > 0, drift k > 0, clip > 0 (the owner validates them).
  ChangeDetector(double threshold, double drift, double clip) noexcept
      : threshold_(threshold), drift_(drift), clip_(clip) {}

  /// One normalised innovation v, with the long-run variance ratio the detector identifies itself (above).
  /// Returns true on an alarm (the sums restart at 0).
  bool push(double v) noexcept { return push_identified(v, true); }
  /// The same, the identification updated in any case, its f applied only when `apply` (else f = 1).
  bool push_identified(double v, bool apply) noexcept;
  /// One normalised innovation v and the long-run variance ratio f >= 1 of the innovations (1: white), from the
  /// caller (the detector's own identification is not updated).
  bool push(double v, double variance_ratio) noexcept;
  /// Mean normalised innovation since the alarming sum left 0 (the missed level in innovation stds); valid
  /// after push() returned true.
  double shift() const noexcept { return shift_; }
  /// Everything back to the state after construction, the identification too.
  void reset() noexcept;

  double up() const noexcept { return up_; }
  double down() const noexcept { return down_; }
  /// The f push(v) uses now (1 until the identification finds significant correlation).
  double variance_ratio() const noexcept { return ratio_; }
  /// The identified f_B itself (NaN before B values counted), and the number of values counted.
  double identified_ratio() const noexcept;
  long counted() const noexcept { return counted_; }

 private:
  void identify(double v, bool alarm) noexcept;
  void count(double v) noexcept;

  double threshold_ = 50.0, drift_ = 0.5, clip_ = 10.0;
  double up_ = 0.0, down_ = 0.0;
  double run_up_ = 0.0, run_sum_up_ = 0.0, run_down_ = 0.0, run_sum_down_ = 0.0;  // since each sum left 0
  double shift_ = 0.0;
  // The identification: the queue of values not yet counted, the last B counted and their sum, the running
  // means of S_B^2 / B and of v^2, and the f in use.
  std::array<double, kQueue> queue_{};
  int queue_head_ = 0, queue_size_ = 0, holdoff_ = 0;
  std::array<double, kBlock> block_{};
  int block_head_ = 0;
  double block_sum_ = 0.0;
  long counted_ = 0;
  double mean_block_square_ = 0.0, mean_square_ = 0.0;
  double ratio_ = 1.0;
};

}  // namespace accelid::adaptive
