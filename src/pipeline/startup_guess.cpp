#include "accelid/pipeline/startup_guess.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "accelid/io/csv_writer.hpp"

namespace accelid {
namespace {

constexpr std::size_t kFirstPrefix = 256;

std::string number(double v, int digits = 4) { return format_significant(v, digits); }

}  // namespace

StartupGuess::StartupGuess(std::optional<double> omega0, std::optional<double> xi,
                           std::optional<double> startup_s, std::string method)
    : omega0_(omega0), xi_(xi), startup_s_(startup_s), method_(std::move(method)) {}

bool StartupGuess::observe(std::span<const double> alpha, double dt, bool at_end) {
  observed_ = true;
  if (decided_) return true;
  if (next_ == 0) {
    next_ = kFirstPrefix;
    if (startup_s_ && *startup_s_ > 0.0 && std::isfinite(*startup_s_))
      next_ = std::max<std::size_t>(16, static_cast<std::size_t>(std::llround(*startup_s_ / dt)));
  }
  if (!at_end && alpha.size() < next_) return false;
  found_ = spectral_guess(alpha, dt);
  if (found_.ok() || at_end || alpha.size() >= kMaxPrefix) {
    decided_ = true;
    return true;
  }
  next_ *= 2;
  return false;
}

std::pair<double, double> StartupGuess::first_guess(RunChecks& checks, double radians_per_unit) {
  if (!observed_ && omega0_) return {*omega0_, xi_ ? *xi_ : 0.01 * *omega0_};  // rows not held (--follow)
  const SpectralGuess& g = found_;
  const std::string where = "in the first " + std::to_string(g.samples) + " samples";
  // The pendulum's frequency falls with the amplitude A: the small-amplitude w0 is the rate times
  // 2 K(sin(A / 2)) / pi (the period of equation (1) is 4 K / w0).
  double omega0 = g.omega0;
  const double amplitude_rad = g.amplitude * radians_per_unit;
  if (g.ok() && amplitude_rad > 0.0 && amplitude_rad < 0.95 * std::numbers::pi)
    omega0 *= 2.0 * std::comp_ellint_1(std::sin(0.5 * amplitude_rad)) / std::numbers::pi;
  double xi_found = std::isfinite(g.xi) ? g.xi : 0.0;
  const bool report = !reported_;
  reported_ = true;
  if (g.ok()) {
    if (report && g.amplitude < 5.0 * g.noise_std) {
      checks.explain("the oscillation's amplitude " + number(g.amplitude) + " is only " +
                     number(g.amplitude / g.noise_std, 2) + " times the noise std " + number(g.noise_std) +
                     ": too weak to identify w0 and xi (with w0 and xi known, use --method kalman or lsq)");
    }
    // The data decide the start whenever they have an estimate: the start-up window (startup_periods periods
    // of the first guess) and the fit's search are then the same whatever --omega0 was, so the final w0 is
    // too. On a record with model error, starts a few samples apart end up apart by more than their std.
    const double xi_start = xi_ ? *xi_ : xi_found;
    start_omega0_ = omega0;
    if (!omega0_) {
      if (report) {
        checks.note("start-up: first guess from the data: w0 = " + number(omega0, 6) +
                    " rad/s, xi = " + number(xi_start, 4) + " 1/s (" + describe(g) + ")");
      }
      return {omega0, xi_start};
    }
    const double ratio = omega0 / *omega0_;
    if (ratio > kFarRatio || ratio < 1.0 / kFarRatio) {
      if (report) {
        checks.warn("first-guess",
                    "the dominant frequency of the data " + where + " gives w0 ~ " + number(omega0, 5) +
                        " rad/s, " + number(ratio, 3) + " times the first guess --omega0 " +
                        number(*omega0_, 5) + "; the start-up uses the data's (give --omega0 " +
                        number(omega0, 4) + ", or leave --omega0 out)");
        checks.explain("the data's dominant frequency (w0 ~ " + number(omega0, 5) + " rad/s) is " +
                       number(ratio, 3) + " times the first guess --omega0 " + number(*omega0_, 5));
      }
      return {omega0, xi_start};
    }
    if (report) {
      checks.note("start-up: first guess from the data: w0 = " + number(omega0, 6) +
                  " rad/s, xi = " + number(xi_start, 4) + " 1/s; the first guess --omega0 " +
                  number(*omega0_, 6) + " rad/s agrees (the data's is " + number(ratio, 4) + " times it)");
    }
    return {omega0, xi_start};
  }
  const std::string reason = g.status == Status::kRankDeficient ? "no oscillation found " + where +
          " (the largest spectral peak is " + number(g.peak_ratio, 3) + " times the noise power, noise std " +
          number(g.noise_std) + "): check the column (--signal-col) and whether the element swings"
      : g.samples < 16 ? "the record is too short (" + std::to_string(g.samples) + " samples) for a start-up"
                       : "the record holds fewer than 4 periods of its dominant swing " + where +
          " (too few to tell its rate): too short for the start-up; give --startup-s shorter, or a longer "
          "record";
  if (!omega0_) {
    throw std::invalid_argument("--method " + method_ + " without --omega0: " + reason +
                                "; give --omega0 and --xi (first guesses)");
  }
  if (report) checks.explain(reason);
  // The damping is not known from the data: 1 % of w0, which the start-up fit searches from.
  return {*omega0_, xi_ ? *xi_ : 0.01 * *omega0_};
}

double StartupGuess::window_periods(double periods) const noexcept {
  if (!(start_omega0_ > 0.0 && found_.ok() && found_.rate > 0.0)) return periods;
  return periods * start_omega0_ / found_.rate;
}

}  // namespace accelid
