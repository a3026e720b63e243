// accelid/estimate/adaptive/parameter_hold.hpp: when the swing no longer tells anything about w0, xi and d,
// the adaptive filter holds them (adaptive_ekf.hpp, "Parameter hold").
//
// Purpose. The information a swing of amplitude A carries about the parameters is proportional to
// (A / sigma)^2: about w0 (its phase), n A^2 / (2 sigma^2) per n samples. Once the swing has decayed into the
// noise, an EKF linearised about its own estimate of the oscillation takes the noise that estimate has been
// fitted to for information: w0, xi and d wander with `ok` rows and saturated variances (measured: the default
// element, 1e5 s, w0 0.3 rad/s instead of 0.1). So below `hold_amplitude` sigma the parameters are held:
// the filter becomes a Schmidt (consider) filter for them, its gain rows for w0, xi and d are set to 0. The
// Joseph form holds for any gain, so the covariance stays the error covariance of what is computed: the
// parameters' std grows with their random walks (honestly: nothing is learnt), a, a' and alpha_P still use
// the parameters' uncertainty, and alpha_P goes on. The drift d becomes a first-order Gauss-Markov process
// of time constant tau while held (d' = -d / tau + white), so a d fitted to noise does not integrate into
// w0 for the rest of the record; its variance tends to q tau / 2 instead of growing without bound.
// Hysteresis: held below hold_amplitude sigma, resumed above resume_factor times that, so an amplitude that
// hovers at the threshold does not flicker; a new release (amplitude >> sigma) resumes the parameters from
// the held values (never from the first guesses).
//
// Why the amplitude and not the filter's own P: the model's swing is deterministic, so its predicted
// amplitude is known precisely even when it is far below the noise; P says nothing about whether the data
// still carry the oscillation. The estimated amplitude against sigma does.
//
// References: S. F. Schmidt, "Application of state-space methods to navigation problems", Advances in Control
// Systems 3, 1966 (the consider filter); D. Simon, "Optimal State Estimation", Wiley 2006, 7.5 (consider
// states) and 7.2 (coloured process noise, Gauss-Markov states).
//
// Real-time guarantees: noexcept, no allocation, a few comparisons per sample.
#pragma once

#include <cmath>
#include <cstdint>

namespace accelid::adaptive {

class ParameterHold {
 public:
  /// Hold below `hold_amplitude` noise std (0: never hold); resume above resume_factor times that.
  explicit ParameterHold(double hold_amplitude = 3.0, double resume_factor = 2.0) noexcept
      : hold_amplitude_(hold_amplitude), resume_amplitude_(hold_amplitude * resume_factor) {}

  /// One accepted sample: the estimated swing amplitude and the noise std (same units). Returns held().
  bool update(double amplitude, double noise_std) noexcept {
    ++samples_;
    if (!(hold_amplitude_ > 0.0) || !std::isfinite(amplitude) || !(noise_std > 0.0)) return held_;
    if (!held_ && amplitude < hold_amplitude_ * noise_std) {
      held_ = true;
      held_since_ = samples_;
      ++holds_;
    } else if (held_ && amplitude > resume_amplitude_ * noise_std) {
      held_ = false;
    }
    return held_;
  }
  /// The parameters are held now.
  bool held() const noexcept { return held_; }
  /// Times a hold began since the last reset.
  std::int64_t holds() const noexcept { return holds_; }
  /// Accepted samples (update() calls) since the reset at which the current or last hold began (0: none).
  std::int64_t held_since() const noexcept { return held_since_; }
  void reset() noexcept {
    held_ = false;
    samples_ = held_since_ = holds_ = 0;
  }

 private:
  double hold_amplitude_;
  double resume_amplitude_;
  bool held_ = false;
  std::int64_t samples_ = 0;
  std::int64_t held_since_ = 0;
  std::int64_t holds_ = 0;
};

}  // namespace accelid::adaptive
