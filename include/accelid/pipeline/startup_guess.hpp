// accelid/pipeline/startup_guess.hpp: the data's own first guess for the methods that identify w0 and xi
// (`accelid estimate --method adaptive` and `--method window-fit`).
//
// Before the estimator is built (PipelineOptions::prefix), the first rows are held and their periodogram is
// taken (estimate/kernels/spectral_guess.hpp) on a prefix that doubles from --startup-s (or 256 samples)
// until it holds at least 4 periods of a significant peak, at most kMaxPrefix samples. Once the data show
// an oscillation, the start is theirs: the first guess is the data's w0 (and xi, unless --xi is given),
// whatever --omega0 says, so that the start-up window (startup_periods periods of the first guess), the
// fit's frequency search and hence the final w0 do not depend on --omega0; the window holds startup_periods
// periods of the swing the data show (window_periods()), which at large amplitudes is slower than w0.
// --omega0 is checked against it:
//  - without --omega0, or within kFarRatio of the data's: a note in the summary;
//  - farther off: a warning giving both numbers.
// Only when the data show no oscillation (or too few periods of it) is --omega0 the first guess.
// A live stream (--follow) with --omega0 is not held: its rows are estimated as they arrive, from the given
// guess. What was found goes into the summary; when nothing was (no oscillation, a record too short, the noise), the
// reason goes to RunChecks::explain, so a run without estimates says why and which flag helps.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>

#include "accelid/estimate/kernels/spectral_guess.hpp"
#include "accelid/pipeline/run_checks.hpp"

namespace accelid {

class StartupGuess {
 public:
  /// Prefix lengths double up to this many samples.
  static constexpr std::size_t kMaxPrefix = std::size_t{1} << 16;
  /// A given --omega0 farther than this ratio from the data's (either way) is warned about.
  static constexpr double kFarRatio = 1.25;

  /// `method` names the method in the error without a guess ("adaptive", "window-fit").
  StartupGuess(std::optional<double> omega0, std::optional<double> xi, std::optional<double> startup_s,
               std::string method = "adaptive");
  /// The PipelineOptions::prefix hook: true once the guess is decided.
  bool observe(std::span<const double> alpha, double dt, bool at_end);
  /// The first guess (w0, xi) to build the estimator with; throws std::invalid_argument when there is none
  /// (no --omega0 and no oscillation in the data). Reports to `checks` once (note, warning, reasons).
  /// `radians_per_unit`: the signal's scale, for the amplitude correction of the pendulum's frequency.
  std::pair<double, double> first_guess(RunChecks& checks, double radians_per_unit);
  /// The start-up window in periods of the first guess's w0 that holds `periods` periods of the swing the data
  /// show (after first_guess()): a large swing is slower than w0 (equation (1)'s period 4 K / w0), and a window
  /// of 2 periods of w0 then holds too little of it. `periods` itself without a start from the data.
  double window_periods(double periods) const noexcept;
  const SpectralGuess& found() const noexcept { return found_; }

 private:
  std::optional<double> omega0_, xi_, startup_s_;
  std::string method_;
  std::size_t next_ = 0;
  bool decided_ = false, reported_ = false, observed_ = false;
  SpectralGuess found_;
  double start_omega0_ = 0.0;  // the data's w0 first_guess() gave (0: none)
};

}  // namespace accelid
