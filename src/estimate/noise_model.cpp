#include "accelid/estimate/noise_model.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace accelid {

std::string_view to_string(NoiseModelKind kind) noexcept {
  switch (kind) {
    case NoiseModelKind::kWhite: return "white";
    case NoiseModelKind::kAr1: return "ar1";
    case NoiseModelKind::kAuto: return "auto";
  }
  return "auto";
}

NoiseModelKind parse_noise_model(std::string_view text) {
  if (text == "white") return NoiseModelKind::kWhite;
  if (text == "ar1") return NoiseModelKind::kAr1;
  if (text == "auto") return NoiseModelKind::kAuto;
  throw std::invalid_argument("noise_model = '" + std::string(text) +
                              "' is not a noise model: must be white, ar1 or auto");
}

NoiseModel::NoiseModel(NoiseModelKind kind, double alarm_rate, int period_samples) : kind_(kind) {
  assert(alarm_rate > 0.0 && alarm_rate < 0.5 && period_samples >= 1);
  // Lags up to two periods and a window of four (within the engine's caps): the noise is stationary, and a
  // correlation time of a third of a period needs several of them in the window to be measured.
  if (kind != NoiseModelKind::kWhite) engine_ = WhitenessTest(alarm_rate, 2 * period_samples);
}

void NoiseModel::reset() noexcept {
  engine_.reset();
  whitener_.reset();
  model_ = NoiseParameters{};
  std_factor_ = 1.0;
  active_ = false;
  primed_ = false;
  seed_hold_ = false;
}

void NoiseModel::prime(const NoiseParameters& model) noexcept {
  if (kind_ == NoiseModelKind::kWhite || !(model.phi > 0.0)) return;
  model_ = model;
  std_factor_ = std::sqrt(model.mean_square * model.variance_ratio);
  active_ = true;
  primed_ = true;
  seed_hold_ = true;
}

NoiseParameters NoiseModel::from_moments(double r1, double f, double mean_square) noexcept {
  NoiseParameters m;
  if (!(r1 > 0.0) || !(f > 1.0) || !(mean_square > 0.0)) return m;  // NaN too: white
  // f = 1 + 2 lambda phi / (1 - phi) and r_1 = lambda phi; lambda <= 1 needs phi >= r_1.
  const double r = std::min(r1, 0.999999);
  double phi = 1.0 - 2.0 * r / (f - 1.0);
  phi = std::clamp(phi, r, 1.0 - 1e-9);
  m.phi = phi;
  m.lambda = std::min(1.0, r / phi);
  m.variance_ratio = f;
  const double g0 = (1.0 - m.lambda) * (1.0 + phi * phi) + m.lambda * (1.0 - phi * phi);
  const double rho = -phi * (1.0 - m.lambda) / g0;  // in (-1/2, 0]
  m.theta = rho < 0.0 ? (1.0 - std::sqrt(std::max(0.0, 1.0 - 4.0 * rho * rho))) / (2.0 * rho) : 0.0;
  m.mean_square = mean_square;
  m.scale = 1.0 / std::sqrt(mean_square * g0 / (1.0 + m.theta * m.theta));
  return m;
}

namespace {

// f of the engine's lags in use plus the AR(1) tail beyond the longest lag whose r_k is still positive: the
// trapezoid stops there, and in a young window (lags up to n / 4) that tail is most of f. The tail's decay is
// that of the last two positive lags, r_K phi_t / (1 - phi_t), phi_t = (r_K / r_{K'})^{1 / (K - K')}, added
// while r_K is significant.
// `span` gets the lags the estimate spans: the last positive lag, plus the tail's 2 / (1 - phi_t) when added.
double long_run_ratio_with_tail(const WhitenessTest& engine, double f, double& span) noexcept {
  const int h = engine.lags_in_use();
  const std::vector<int>& lags = engine.lags();
  int last = -1;
  for (int j = 0; j < h; ++j) {
    if (!(engine.autocorrelation(j) > 0.0)) break;
    last = j;
  }
  span = last >= 0 ? lags[static_cast<std::size_t>(last)] : 1.0;
  if (last < 1) return f;
  const double r_k = engine.autocorrelation(last);
  const double r_previous = engine.autocorrelation(last - 1);
  // Only a tail that is still clearly there (3 standard errors of a white r_k, 1 / sqrt(n)).
  if (!(r_k < r_previous) || !(r_k > 3.0 / std::sqrt(static_cast<double>(engine.count())))) return f;
  const double phi_t =
      std::pow(r_k / r_previous,
               1.0 / (lags[static_cast<std::size_t>(last)] - lags[static_cast<std::size_t>(last - 1)]));
  span += 2.0 / (1.0 - phi_t);
  return f + 2.0 * r_k * phi_t / (1.0 - phi_t);
}

// See push(): correlation that an AR(1) plus white noise can have, and measure within the window.
bool plausible(const WhitenessTest& engine, const NoiseParameters& model) noexcept {
  // 3 standard errors of an r_k of correlated values, at most sqrt(f / n) (Bartlett's formula).
  const double limit = -3.0 * std::sqrt(model.variance_ratio / static_cast<double>(engine.count()));
  const int h = engine.lags_in_use();
  for (int j = 0; j < h; ++j) {
    if (engine.autocorrelation(j) < limit) return false;
  }
  return model.phi > 0.0 && 1.0 / (1.0 - model.phi) <= 0.25 * engine.window();
}

}  // namespace

double NoiseModel::push(double u) noexcept {
  if (kind_ == NoiseModelKind::kWhite || std::isnan(u)) return u;
  // Clamped as the whiteness test clamps (an infinite value would poison the filter's state).
  u = std::clamp(u, -WhitenessTest::kClamp, WhitenessTest::kClamp);
  const bool alarm = engine_.push(u);
  const bool tested = engine_.count() >= WhitenessTest::kMinCount;
  const bool was_active = active_;
  // auto, once on, stays on while the engine tests: its Ljung-Box statistic on a coloured record dips below the
  // threshold now and then, and a row there with the white std would be `ok` (the monitor's tests had the
  // whitened values) and sqrt(s^2 f) too confident.
  // A primed model (prime()) is in use before the engine tests, and counts as on once it does.
  if (primed_ && !tested) return whitener_.push(u, model_);
  active_ = kind_ == NoiseModelKind::kAr1 ? tested : tested && (alarm || was_active);
  if (!active_) primed_ = seed_hold_ = false;
  // A primed model came from a significant test on a whole window of samples: a young engine window that
  // finds no positive correlation (its r_1 of a few dozen values, of errors whose slow noise the window's fit
  // took) is no evidence against it, so it is kept until the engine holds a quarter of its window.
  if (seed_hold_ && 4 * engine_.count() >= engine_.window()) seed_hold_ = false;
  if (active_) {
    double span = 1.0;
    const double f = long_run_ratio_with_tail(engine_, engine_.long_run_ratio(), span);
    const NoiseParameters identified = from_moments(engine_.lag1(), f, engine_.mean_square());
    // auto takes the correlation for AR(1) noise only where it looks like it: no significantly negative
    // autocorrelation (a periodic residual of a model error has them near half a period), and a correlation
    // time 1 / (1 - phi) within a quarter of the window (a level error or a drift looks like an AR(1) slower
    // than the window can measure). An implausible window while the model is on keeps the last plausible
    // model (correlation beyond it still alarms the tests on the values it whitens); before, the rows stay
    // with the whiteness test. A window that finds no positive correlation at all (r_1 <= 0 or f <= 1, the
    // white model) switches it off again.
    if (kind_ != NoiseModelKind::kAuto || plausible(engine_, identified)) {
      model_ = identified;
      // f's own sampling error (header "The std"): relative variance 4 L / n for a sum over L lags of a
      // window of n values; the factor uses f's upper kFactorConfidence bound.
      const double relative_variance = 4.0 * span / static_cast<double>(engine_.count());
      std_factor_ = std::sqrt(model_.mean_square * model_.variance_ratio *
                              (1.0 + kFactorConfidence * std::sqrt(relative_variance)));
      primed_ = false;
    } else if (!was_active || (identified.phi == 0.0 && !seed_hold_) ||
               (primed_ && 4 * engine_.count() >= engine_.window())) {
      // A primed model the engine has not found plausible within a quarter of its window is not kept.
      active_ = false;
      primed_ = seed_hold_ = false;
    }
  }
  return whitener_.push(u, parameters());
}

}  // namespace accelid
