// accelid/estimate/noise_model.hpp: the noise model of the consistency monitor, white or white plus AR(1),
// identified online from an estimator's normalised innovations (docs/consistency.md, "The noise model").
//
// Why. Every estimator's alpha_p_std counts each sample as independent. Coloured sensor noise (AR(1) of a few
// seconds' correlation time besides the white noise) makes a run of m innovations vary like f m instead of m,
// so the std is sqrt(f) too small; the whiteness test (whiteness_test.hpp) sees it, and without a model every
// such row is `model_mismatch`.
//
// The model. The normalised innovations u_i (unit variance, white under the estimator's model, whose sigma is
// the white part's) are taken as white noise plus an AR(1) part of share lambda of their variance s^2:
//     u_i = w_i + a_i,   a_i = phi a_{i-1} + e_i,   r_k = lambda phi^k (k >= 1),
//     f = 1 + 2 sum_{k >= 1} r_k = 1 + 2 lambda phi / (1 - phi)   (the long-run variance ratio).
// Identification, per sample, from the lagged sums of the last N innovations (the whiteness test's engine on
// the raw u, same lags and window): s^2 = C_0 / N (above 1 by the AR(1) part's variance when sigma is the white
// part's), r_1 and the long-run ratio f (1 + 2 sum r_k over the lag set, truncated
// at the first r_k <= 0, whiteness_test.hpp) give in closed form
//     phi = 1 - 2 r_1 / (f - 1),   lambda = r_1 / phi,
// (clamped to 0 < phi < 1, lambda <= 1). Moment matching of r_1 and f rather than a likelihood: f is what the
// std needs, and r_1 is the best-determined correlation.
//
// What the estimators do with it. alpha_P is a (weighted) mean of the data over the estimator's memory, and a
// mean of n correlated samples varies like f / n rather than 1 / n once n is several correlation times: the
// monitor's std_factor() = sqrt(s^2 f) multiplies the alpha_p_std of the rows it tests (an effective sample
// size n / f, and the variance the std assumed corrected to s^2; for an AR(1) alone f = (1 + phi) / (1 - phi)).
// The estimates themselves are unchanged.
//
// The std. f is identified from a window of up to four periods, and with a correlation time of tens of seconds
// that window holds few correlation times: f's sampling error is large (a sum of the r_k over L lags of n
// values has relative variance ~4 L / n, the truncated long-run-variance estimator's), and a row whose f came
// out low is over-confident. So the factor uses f's upper kFactorConfidence-sigma bound,
//     std_factor() = sqrt(s^2 f (1 + kFactorConfidence sqrt(4 L / n))),
// L the lags the estimate spans (the last positive lag, plus the AR(1) tail's 2 / (1 - phi_t) when added):
// about the inflation E[f / f_hat] ~ 1 + var(f_hat) / f^2 that makes the mean z^2 1, and it shrinks as the
// window fills. Measured in docs/tracking.md ("Coloured noise").
//
// Prewhitening. The white-plus-AR(1) sum is an ARMA(1, 1): m_i = u_i - phi u_{i-1} is an MA(1) with lag-0 and
// lag-1 covariances g0 = (1 - lambda)(1 + phi^2) + lambda (1 - phi^2), g1 = -phi (1 - lambda), so
// m_i = eps_i + theta eps_{i-1} with theta / (1 + theta^2) = rho = g1 / g0 (the invertible root
// theta = (1 - sqrt(1 - 4 rho^2)) / (2 rho)) and var(eps) = s^2 g0 / (1 + theta^2). The whitened value
//     v_i = eps_i / sd(eps),   eps_i = u_i - phi u_{i-1} - theta eps_{i-1},
// is white N(0, 1) under the model. The monitor's NIS and whiteness tests run on v, so correlation the model
// accounts for is no mismatch, and correlation beyond it still is; the adaptive estimator's change detector is
// fed its own whitened innovations (Whitener). With phi = theta = 0 (white), v_i = u_i exactly.
//
// When the model is in use. kWhite: never (the estimators as without a model). kAr1: as soon as the engine
// tests (64 values). kAuto: from the first row where the engine's Ljung-Box test on the raw u (lags up to two
// periods, a window of up to four, at the whiteness test's rate) finds correlation that raises their long-run
// variance and the correlation is one an AR(1) can have (noise_model.cpp: no significantly negative r_k, a
// correlation time within a quarter of the window; a model error's periodic or level residual is not taken
// for noise). Once on it stays on until the window finds no positive correlation at all (r_1 <= 0 or
// f <= 1): the Ljung-Box statistic of a coloured record dips below its threshold now and then, and an
// identification window that looks implausible keeps the last plausible model. Either way a row with the white std would be `ok` (the monitor's tests were fed whitened values) and
// sqrt(s^2 f) too confident; correlation beyond the model in use still alarms the tests on the values it
// whitens. A white record thus keeps its outputs bit for bit except after a (rare) row where that test alarms
// with a plausible AR(1), until its window's r_1 or f falls back.
//
// A window estimator (window_noise_variance.hpp, "The first window") may prime() the model with an
// identification from its first complete window: in use from then on, and the last plausible model once the
// engine tests; a young engine window that finds no positive correlation does not switch it off before the
// engine holds a quarter of its window (its few dozen errors are no evidence against a whole window's test).
//
// push() is O(|K|) (the engine, about 12 lags), noexcept, allocation-free.
#pragma once

#include <cstdint>
#include <string_view>

#include "accelid/estimate/whiteness_test.hpp"

namespace accelid {

/// The noise model of every estimator's consistency monitor (option noise_model).
enum class NoiseModelKind : std::uint8_t {
  kWhite,  ///< independent samples (the std as without a model)
  kAr1,  ///< white plus AR(1), identified from the innovations, always in use
  kAuto,  ///< white plus AR(1) while the innovations' correlation is significant, else white
};

/// "white", "ar1", "auto".
std::string_view to_string(NoiseModelKind kind) noexcept;
/// Parses "white" | "ar1" | "auto"; throws std::invalid_argument naming noise_model otherwise.
NoiseModelKind parse_noise_model(std::string_view text);

/// The parameters of the white-plus-AR(1) model (phi = lambda = 0: white).
struct NoiseParameters {
  double phi = 0.0;  ///< AR(1) coefficient per sample
  double lambda = 0.0;  ///< the AR(1) part's share of the innovations' variance
  double theta = 0.0;  ///< MA(1) coefficient of the prewhitening (0 when white)
  double scale = 1.0;  ///< 1 / sd(eps) of the prewhitening
  double variance_ratio = 1.0;  ///< f, the long-run variance ratio
  double mean_square = 1.0;  ///< s^2, the innovations' variance relative to the estimator's
};

/// The ARMA(1, 1) prewhitening filter of a stream of normalised innovations (header "Prewhitening").
class Whitener {
 public:
  /// One value u; returns the whitened v (v = u exactly while `model` is white).
  double push(double u, const NoiseParameters& model) noexcept {
    const double eps = u - model.phi * previous_u_ - model.theta * previous_eps_;
    previous_u_ = u;
    previous_eps_ = eps;
    return eps * model.scale;
  }
  void reset() noexcept { previous_u_ = previous_eps_ = 0.0; }

 private:
  double previous_u_ = 0.0;
  double previous_eps_ = 0.0;
};

class NoiseModel {
 public:
  /// z of the upper confidence bound of f that the std uses (header "The std").
  static constexpr double kFactorConfidence = 1.0;

  /// White, never in use.
  NoiseModel() = default;
  /// alarm_rate in (0, 0.5) (the significance of the auto switch), period_samples >= 1 (the longest lag).
  NoiseModel(NoiseModelKind kind, double alarm_rate, int period_samples);

  /// One raw normalised innovation u (NaN: skipped). Returns the whitened v (u itself while white).
  double push(double u) noexcept;
  void reset() noexcept;

  NoiseModelKind kind() const noexcept { return kind_; }
  /// The AR(1) model is in use for the latest value.
  bool active() const noexcept { return active_; }
  /// The model in use (white while !active()).
  const NoiseParameters& parameters() const noexcept { return active_ ? model_ : white_; }
  /// sqrt(s^2 f) while active, 1 otherwise: the factor on alpha_p_std.
  double std_factor() const noexcept { return active_ ? std_factor_ : 1.0; }
  /// The identified model whether in use or not (for tests and summaries).
  const NoiseParameters& identified() const noexcept { return model_; }
  /// The engine on the raw innovations.
  const WhitenessTest& engine() const noexcept { return engine_; }

  /// An identification made elsewhere (a window estimator's first window, window_noise_variance.hpp) puts the
  /// model in use before the engine tests: kept while the engine holds fewer than kMinCount values, then
  /// treated as the last plausible model (header "When the model is in use"). No effect while white.
  void prime(const NoiseParameters& model) noexcept;

  /// Closed form (header "The model"): the white-plus-AR(1) parameters with lag-1 autocorrelation r1 and long-run
  /// variance ratio f, and their prewhitening.
  static NoiseParameters from_moments(double r1, double f, double mean_square = 1.0) noexcept;

 private:
  WhitenessTest engine_;
  Whitener whitener_;
  NoiseParameters model_{};
  NoiseParameters white_{};
  double std_factor_ = 1.0;
  NoiseModelKind kind_ = NoiseModelKind::kWhite;
  bool active_ = false;
  bool primed_ = false;
  bool seed_hold_ = false;  // a primed model is not switched off before the engine holds a quarter window
};

}  // namespace accelid
