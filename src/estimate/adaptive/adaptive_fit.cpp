#include "accelid/estimate/adaptive/adaptive_fit.hpp"
#include "accelid/estimate/adaptive/adaptive_options_table.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace accelid {
namespace {

using adaptive::kAngle;
using adaptive::kDrift;
using adaptive::kOffset;
using adaptive::kOmega0;
using adaptive::kRate;
using adaptive::kStateSize;
using adaptive::kXi;

constexpr double kInf = std::numeric_limits<double>::infinity();
using adaptive::kMadToStd;
// Six parameters need at least seven samples for one residual degree of freedom.
constexpr long kMinimumSamples = kStateSize + 1;
// Starting LM damping relative to the column scaling D (More 1978 starts near the Gauss-Newton step).
constexpr double kInitialDamping = 1e-3;
// Beyond this damping the step is zero to machine precision: LM has stalled at a minimum.
constexpr double kMaximumDamping = 1e16;
// Largest std(w0) / w0 for which a fit counts as having identified the oscillation: 1 %, below the "few
// percent" by which w0 is uncertain a priori (docs/theory.md 1), far above what a visible oscillation gives
// (8.5e-6 at A = 1800", 4.3e-4 at A = 36", sigma = 1", 2 periods: docs/theory.md 3.3).
constexpr double kMaximumRelativeStd = 0.01;
// Samples per period of the fastest trial rate used by the frequency search.
constexpr double kSearchSamplesPerPeriod = 24.0;
// Largest amplitude used for the pendulum-period correction: K(k) diverges at A = pi (the separatrix).
constexpr double kMaximumCorrectedAmplitude = 3.0;

// sensitivity <- F sensitivity, where only the rows of a, a' (the RK4 sensitivities) and w0 (+ d dt) of F
// differ from the identity's (adaptive_model.hpp): 80 instead of 216 multiplications per sample.
// Raw column-major storage: this runs once per sample and LM iteration, also in unoptimised builds.
void advance_sensitivity(const adaptive::Jacobian& transition, adaptive::Jacobian& sensitivity) noexcept {
  constexpr int n = kStateSize;
  const double* f = transition.data();
  double* s = sensitivity.data();
  for (int j = 0; j < n; ++j) {
    double top[2];
    for (int i = 0; i < 2; ++i) {
      double sum = 0.0;
      for (int k = 0; k < n; ++k) sum += f[i + n * k] * s[k + n * j];
      top[i] = sum;
    }
    s[kOmega0 + n * j] += f[kOmega0 + n * kDrift] * s[kDrift + n * j];
    s[kAngle + n * j] = top[0];
    s[kRate + n * j] = top[1];
  }
}

const OscillatorParameters& validated(const OscillatorParameters& p) {
  p.validate();
  return p;
}
const AdaptiveFitOptions& validated(const AdaptiveFitOptions& o) {
  o.validate();
  return o;
}

// Complete elliptic integral of the first kind K(k) by the arithmetic-geometric mean (A&S 17.6):
// K(k) = pi / (2 AGM(1, sqrt(1 - k^2))). Quadratic convergence: 6 rounds reach 1e-16 for k <= 0.9975.
double elliptic_k(double k) noexcept {
  double a = 1.0;
  double b = std::sqrt(1.0 - k * k);
  for (int round = 0; round < 8 && std::abs(a - b) > 1e-16 * a; ++round) {
    const double mean = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = mean;
  }
  return std::numbers::pi / (a + b);
}

// Residual sum of squares of the damped-sinusoid model P + b_C(t) C + b_S(t) S at a trial rate, and its
// coefficients (P, C, S). The basis follows t_k = k dt by a rotation (or hyperbolic rotation) recurrence:
// one complex multiplication per sample instead of exp/sin/cos, with a relative drift of ~k * 1e-16.
struct SinusoidFit {
  double ssq = kInf;
  Vector3 coefficients = Vector3::Constant(kNaN);
};

SinusoidFit fit_damped_sinusoid(std::span<const double> alpha, std::size_t stride, double to_radians,
                                double dt, double lambda, double rate, bool hyperbolic) noexcept {
  // Every stride-th sample (t = k stride dt).
  const double step = dt * static_cast<double>(stride);
  const double decay = std::exp(lambda * step);
  const double turn_s = hyperbolic ? std::sinh(rate * step) : std::sin(rate * step);
  const double turn_c = hyperbolic ? std::cosh(rate * step) : std::cos(rate * step);
  const double cross = hyperbolic ? 1.0 : -1.0;  // sign of s*s in the "cos" update
  double basis_s = 0.0;  // e^{lambda t} sin(rate t)  (sinh)
  double basis_c = 1.0;  // e^{lambda t} cos(rate t)  (cosh)
  RowQr<3> qr;
  for (std::size_t k = 0; k < alpha.size(); k += stride) {
    const double value = alpha[k];
    if (std::isfinite(value)) qr.add_row(RowQr<3>::Row(1.0, basis_s, basis_c), value * to_radians);
    const double next_s = decay * (basis_s * turn_c + basis_c * turn_s);
    const double next_c = decay * (basis_c * turn_c + cross * basis_s * turn_s);
    basis_s = next_s;
    basis_c = next_c;
  }
  SinusoidFit out;
  if (qr.rows() < 3 || !qr.full_rank()) return out;
  out.ssq = qr.residual_ssq();
  out.coefficients = qr.solve();
  return out;
}

}  // namespace

void AdaptiveFitOptions::validate() const {
  validate_rows<AdaptiveFitOptions>(*this, kAdaptiveFitOptionRows);
  require_parameter(search_min_ratio < search_max_ratio, "search_min_ratio", search_min_ratio,
                    "must be in (0, search_max_ratio)");
}

AdaptiveFitter::AdaptiveFitter(const OscillatorParameters& first_guess, const AdaptiveFitOptions& options,
                               std::size_t capacity)
    : first_guess_(validated(first_guess)),
      options_(validated(options)),
      radians_per_signal_unit_(radians_per_unit(first_guess.units)),
      // Sub-steps sized for the fastest rate the search may return, so the accuracy bound holds for it.
      propagator_(first_guess.equilibrium, first_guess.dt,
                  adaptive::substeps_for(first_guess.omega0 * std::max(1.0, options.search_max_ratio),
                                         first_guess.dt, options.max_substep_phase)),
      search_samples_(std::max<long>(kMinimumSamples,
                                     std::lround(options.search_periods * 2.0 * std::numbers::pi /
                                                 (first_guess.damped_rate() * first_guess.dt)))) {
  ensure_capacity(capacity);
}

void AdaptiveFitter::ensure_capacity(std::size_t samples) {
  if (residual_workspace_.size() < samples) {
    residual_workspace_.resize(samples);
    mask_.resize(samples);
  }
}

adaptive::State AdaptiveFitter::search(std::span<const double> alpha) const noexcept {
  const std::span<const double> window =
      alpha.first(std::min<std::size_t>(alpha.size(), static_cast<std::size_t>(search_samples_)));
  const auto finite = std::count_if(window.begin(), window.end(), [](double v) { return std::isfinite(v); });
  if (finite < kMinimumSamples) return adaptive::State::Constant(kNaN);

  const double dt = first_guess_.dt;
  const double xi = first_guess_.xi;
  const bool hyperbolic = first_guess_.equilibrium == Equilibrium::kUnstable;
  const double guess_rate = first_guess_.damped_rate();
  // The grid only has to find the main lobe of the residual: kSearchSamplesPerPeriod samples per period of
  // the fastest trial rate resolve it (Nyquist needs 2) at a fraction of the cost of every sample.
  const double samples_per_period = 2.0 * std::numbers::pi / (guess_rate * options_.search_max_ratio * dt);
  const auto stride =
      static_cast<std::size_t>(std::max(1.0, std::floor(samples_per_period / kSearchSamplesPerPeriod)));
  const auto ssq_at = [&](double log_ratio) {
    return fit_damped_sinusoid(window, stride, radians_per_signal_unit_, dt, -xi,
                               guess_rate * std::exp(log_ratio), hyperbolic)
        .ssq;
  };
  // Geometric grid in the rate: the residual's main lobe has a constant relative width (about 1 / periods).
  const double spacing = std::log1p(options_.search_step);
  const double low = std::log(options_.search_min_ratio);
  const double high = std::log(options_.search_max_ratio);
  const int points = static_cast<int>(std::floor((high - low) / spacing)) + 1;
  int best = -1;
  double best_ssq = kInf;
  for (int i = 0; i < points; ++i) {
    const double ssq = ssq_at(low + spacing * i);
    if (ssq < best_ssq) {
      best_ssq = ssq;
      best = i;
    }
  }
  if (best < 0) return adaptive::State::Constant(kNaN);
  double log_ratio = low + spacing * best;
  if (best > 0 && best < points - 1) {
    // Vertex of the parabola through the best point and its two neighbours.
    const double below = ssq_at(log_ratio - spacing);
    const double above = ssq_at(log_ratio + spacing);
    const double curvature = below - 2.0 * best_ssq + above;
    if (curvature > 0.0)
      log_ratio += std::clamp(0.5 * spacing * (below - above) / curvature, -spacing, spacing);
  }
  const double rate = guess_rate * std::exp(log_ratio);
  // The start values from every sample.
  const SinusoidFit sinusoid =
      fit_damped_sinusoid(window, 1, radians_per_signal_unit_, dt, -xi, rate, hyperbolic);
  if (!std::isfinite(sinusoid.ssq)) return adaptive::State::Constant(kNaN);
  const double offset = sinusoid.coefficients(0);
  const double amp_c = sinusoid.coefficients(1);
  const double amp_s = sinusoid.coefficients(2);

  adaptive::State x;
  x(kAngle) = amp_s;  // b_S(0) = 1, b_C(0) = 0
  x(kRate) = rate * amp_c - xi * amp_s;  // d/dt of e^{-xi t}(C sin + S cos) at t = 0
  x(kOffset) = offset;
  x(kXi) = xi;
  x(kDrift) = 0.0;
  if (hyperbolic) {
    x(kOmega0) = std::sqrt(std::max(rate * rate - xi * xi, 1e-6 * rate * rate));
  } else {
    // The pendulum's period is 4 K(sin(A/2)) / w0: undo the amplitude's slow-down, with A in mid-window.
    const double half_window = 0.5 * dt * static_cast<double>(window.size() - 1);
    const double amplitude =
        std::min(std::hypot(amp_c, amp_s) * std::exp(-xi * half_window), kMaximumCorrectedAmplitude);
    const double linear_rate = rate * 2.0 * elliptic_k(std::sin(0.5 * amplitude)) / std::numbers::pi;
    x(kOmega0) = std::sqrt(linear_rate * linear_rate + xi * xi);
  }
  return x;
}

double AdaptiveFitter::march(std::span<const double> alpha, const adaptive::State& x0, bool use_mask,
                             RowQr<kStateSize>* qr) const noexcept {
  adaptive::State x = x0;
  adaptive::Jacobian sensitivity = adaptive::Jacobian::Identity();  // d x_k / d x_0
  adaptive::Jacobian transition;
  double cost = 0.0;
  for (std::size_t k = 0; k < alpha.size(); ++k) {
    if (k > 0) {
      if (qr != nullptr) {
        x = propagator_.propagate(x, transition);
        advance_sensitivity(transition, sensitivity);
      } else {
        x = propagator_.propagate(x);
      }
    }
    if (!std::isfinite(x(kAngle)) || !std::isfinite(x(kRate))) return kInf;
    const double z = alpha[k];
    if (!std::isfinite(z) || (use_mask && mask_[k] == 0)) continue;
    const double residual = z * radians_per_signal_unit_ - (x(kAngle) + x(kOffset));
    cost += residual * residual;
    if (qr != nullptr) {
      RowQr<kStateSize>::Row row = sensitivity.row(kAngle) + sensitivity.row(kOffset);
      if (!options_.estimate_drift) row(kDrift) = 0.0;  // held fixed: its column stays out of the fit
      qr->add_row(row, residual);
    }
  }
  return cost;
}

int AdaptiveFitter::levenberg_marquardt(std::span<const double> alpha, adaptive::State& theta,
                                        bool use_mask) const noexcept {
  using Qr = RowQr<kStateSize>;
  const int m = parameters();
  Qr qr;
  double cost = march(alpha, theta, use_mask, &qr);
  if (!std::isfinite(cost) || qr.rows() < kMinimumSamples) return 0;
  // D: running maximum of the column norms, so the trust region does not shrink when a column fades.
  adaptive::State scale = qr.column_norms().cwiseMax(1e-300);
  double damping = kInitialDamping;
  double growth = 2.0;
  int iteration = 0;
  while (iteration < options_.max_iterations) {
    ++iteration;
    Qr damped = qr;
    for (int i = 0; i < m; ++i) {
      Qr::Row row = Qr::Row::Zero();
      row(i) = std::sqrt(damping) * scale(i);
      damped.add_row(row, 0.0);
    }
    const adaptive::State step = damped.solve(m);
    // Decrease predicted by the linear model: ||d||^2 - ||U step - d||^2.
    const double predicted =
        qr.rhs().squaredNorm() - (qr.u().triangularView<Eigen::Upper>() * step - qr.rhs()).squaredNorm();
    const adaptive::State trial = theta + step;
    Qr trial_qr;
    const double trial_cost = march(alpha, trial, use_mask, &trial_qr);
    const double scaled_step = scale.cwiseProduct(step).norm();
    const double scaled_theta = scale.cwiseProduct(theta).norm();
    if (std::isfinite(trial_cost) && trial_cost < cost && predicted > 0.0) {
      const double ratio = (cost - trial_cost) / predicted;
      theta = trial;
      cost = trial_cost;
      qr = trial_qr;
      scale = scale.cwiseMax(qr.column_norms());
      // Nielsen's update: shrink the damping smoothly when the model predicts well.
      damping *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3));
      growth = 2.0;
    } else {
      damping *= growth;
      growth *= 2.0;
      if (damping > kMaximumDamping) break;
    }
    if (scaled_step <= options_.tolerance * (scaled_theta + options_.tolerance)) break;
  }
  return iteration;
}

AdaptiveFit AdaptiveFitter::finish(std::span<const double> alpha, adaptive::State theta, int iterations) {
  AdaptiveFit out;
  out.iterations = iterations;
  // Residuals of every finite sample at the solution, for the robust scale and the gate.
  {
    adaptive::State x = theta;
    long finite = 0;
    for (std::size_t k = 0; k < alpha.size(); ++k) {
      if (k > 0) x = propagator_.propagate(x);
      if (!std::isfinite(x(kAngle))) return out;  // kNumericalFailure
      const double residual = alpha[k] * radians_per_signal_unit_ - (x(kAngle) + x(kOffset));
      mask_[k] = std::isfinite(residual) ? 1 : 0;
      if (mask_[k] != 0) residual_workspace_[static_cast<std::size_t>(finite++)] = std::abs(residual);
    }
    if (finite < kMinimumSamples) {
      out.status = Status::kWarmup;
      return out;
    }
    const auto middle = residual_workspace_.begin() + finite / 2;
    std::nth_element(residual_workspace_.begin(), middle, residual_workspace_.begin() + finite);
    out.robust_std = kMadToStd * *middle;
  }
  // The gate: a zero robust scale (noise-free or quantised-flat data) disables it rather than rejecting all.
  const double limit = out.robust_std > 0.0 ? options_.outlier_gate * out.robust_std : kInf;
  long rejected = 0;
  {
    adaptive::State x = theta;
    for (std::size_t k = 0; k < alpha.size(); ++k) {
      if (k > 0) x = propagator_.propagate(x);
      if (mask_[k] == 0) continue;
      const double residual = alpha[k] * radians_per_signal_unit_ - (x(kAngle) + x(kOffset));
      if (!(std::abs(residual) <= limit)) {
        mask_[k] = 0;
        ++rejected;
      }
    }
  }
  if (rejected > 0) out.iterations += levenberg_marquardt(alpha, theta, true);

  RowQr<kStateSize> qr;
  out.cost = march(alpha, theta, true, &qr);
  out.used_samples = qr.rows();
  out.rejected_samples = rejected;
  out.x0 = theta;
  if (!std::isfinite(out.cost)) return out;  // kNumericalFailure
  if (out.used_samples < kMinimumSamples) {
    out.status = Status::kWarmup;
    return out;
  }
  const int m = parameters();
  out.noise_std = std::sqrt(out.cost / static_cast<double>(out.used_samples - m));
  if (!qr.full_rank(m)) {
    out.status = Status::kRankDeficient;
    return out;
  }
  out.covariance = out.noise_std * out.noise_std * qr.inverse_gram(m);
  // Full rank is necessary, not sufficient: an "oscillation" fitted to noise leaves the columns of w0 and
  // xi independent but weak. The fit counts as identifying the oscillation when it knows w0 better than
  // the few-percent uncertainty it starts from and the damping ratio xi/w0 to better than 0.1.
  const double omega0 = std::abs(theta(kOmega0));
  const bool identified = std::sqrt(out.covariance(kOmega0, kOmega0)) < kMaximumRelativeStd * omega0 &&
      std::sqrt(out.covariance(kXi, kXi)) < 0.1 * omega0;
  out.status = identified ? Status::kOk : Status::kRankDeficient;
  return out;
}

AdaptiveFit AdaptiveFitter::fit(std::span<const double> alpha) {
  ensure_capacity(alpha.size());
  adaptive::State theta = search(alpha);
  if (!theta.allFinite()) {
    AdaptiveFit out;
    out.status = Status::kWarmup;
    return out;
  }
  // Doubling lengths: the phase extrapolated from a fit of L samples to 2L stays inside the basin.
  int iterations = 0;
  std::size_t length = std::min<std::size_t>(alpha.size(), static_cast<std::size_t>(search_samples_));
  while (true) {
    iterations += levenberg_marquardt(alpha.first(length), theta, false);
    if (length == alpha.size()) break;
    length = std::min(alpha.size(), 2 * length);
  }
  return finish(alpha, theta, iterations);
}

AdaptiveFit AdaptiveFitter::refine(std::span<const double> alpha, const adaptive::State& start) {
  ensure_capacity(alpha.size());
  adaptive::State theta = start;
  const int iterations = levenberg_marquardt(alpha, theta, false);
  return finish(alpha, theta, iterations);
}

double AdaptiveFitter::cost(std::span<const double> alpha, const adaptive::State& x0) const noexcept {
  return march(alpha, x0, false, nullptr);
}

adaptive::Covariance AdaptiveFitter::cramer_rao_bound(const adaptive::State& x0, long samples,
                                                      double noise_std, bool with_drift) const noexcept {
  adaptive::State x = x0;
  adaptive::Jacobian sensitivity = adaptive::Jacobian::Identity();
  adaptive::Jacobian transition;
  RowQr<kStateSize> qr;
  for (long k = 0; k < samples; ++k) {
    if (k > 0) {
      x = propagator_.propagate(x, transition);
      advance_sensitivity(transition, sensitivity);
    }
    RowQr<kStateSize>::Row row = sensitivity.row(kAngle) + sensitivity.row(kOffset);
    if (!with_drift) row(kDrift) = 0.0;
    qr.add_row(row, 0.0);
  }
  const int m = with_drift ? kStateSize : kStateSize - 1;
  if (!qr.full_rank(m)) return adaptive::Covariance::Constant(kInf);
  return noise_std * noise_std * qr.inverse_gram(m);
}

}  // namespace accelid
