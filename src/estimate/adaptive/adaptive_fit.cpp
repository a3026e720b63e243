#include "accelid/estimate/adaptive/adaptive_fit.hpp"
#include "accelid/estimate/adaptive/adaptive_options_table.hpp"

#include <algorithm>
#include <cassert>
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

void sinusoid_begin(adaptive::SinusoidRows& rows, std::size_t stride, double dt, double lambda, double rate,
                    bool hyperbolic) noexcept {
  // Every stride-th sample (t = k stride dt).
  const double step = dt * static_cast<double>(stride);
  rows.decay = std::exp(lambda * step);
  rows.turn_s = hyperbolic ? std::sinh(rate * step) : std::sin(rate * step);
  rows.turn_c = hyperbolic ? std::cosh(rate * step) : std::cos(rate * step);
  rows.cross = hyperbolic ? 1.0 : -1.0;  // sign of s*s in the "cos" update
  rows.basis_s = 0.0;  // e^{lambda t} sin(rate t)  (sinh)
  rows.basis_c = 1.0;  // e^{lambda t} cos(rate t)  (cosh)
  rows.qr = RowQr<3>();
  rows.stride = stride;
  rows.next = 0;
}

// The row of alpha[rows.next]; rows.next advances by the stride.
void sinusoid_row(adaptive::SinusoidRows& rows, std::span<const double> alpha, double to_radians) noexcept {
  const double value = alpha[rows.next];
  if (std::isfinite(value))
    rows.qr.add_row(RowQr<3>::Row(1.0, rows.basis_s, rows.basis_c), value * to_radians);
  const double next_s = rows.decay * (rows.basis_s * rows.turn_c + rows.basis_c * rows.turn_s);
  const double next_c = rows.decay * (rows.basis_c * rows.turn_c + rows.cross * rows.basis_s * rows.turn_s);
  rows.basis_s = next_s;
  rows.basis_c = next_c;
  rows.next += rows.stride;
}

SinusoidFit sinusoid_result(const adaptive::SinusoidRows& rows) noexcept {
  SinusoidFit out;
  if (rows.qr.rows() < 3 || !rows.qr.full_rank()) return out;
  out.ssq = rows.qr.residual_ssq();
  out.coefficients = rows.qr.solve();
  return out;
}

SinusoidFit fit_damped_sinusoid(std::span<const double> alpha, std::size_t stride, double to_radians,
                                double dt, double lambda, double rate, bool hyperbolic) noexcept {
  adaptive::SinusoidRows rows;
  sinusoid_begin(rows, stride, dt, lambda, rate, hyperbolic);
  while (rows.next < alpha.size()) sinusoid_row(rows, alpha, to_radians);
  return sinusoid_result(rows);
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

AdaptiveFitter::SearchJob AdaptiveFitter::search_begin(std::span<const double> alpha) const noexcept {
  SearchJob job;
  job.window = alpha.first(std::min<std::size_t>(alpha.size(), static_cast<std::size_t>(search_samples_)));
  // The grid only has to find the main lobe of the residual: kSearchSamplesPerPeriod samples per period of
  // the fastest trial rate resolve it (Nyquist needs 2) at a fraction of the cost of every sample.
  const double samples_per_period =
      2.0 * std::numbers::pi / (first_guess_.damped_rate() * options_.search_max_ratio * first_guess_.dt);
  job.stride =
      static_cast<std::size_t>(std::max(1.0, std::floor(samples_per_period / kSearchSamplesPerPeriod)));
  // Geometric grid in the rate: the residual's main lobe has a constant relative width (about 1 / periods).
  job.spacing = std::log1p(options_.search_step);
  job.low = std::log(options_.search_min_ratio);
  const double high = std::log(options_.search_max_ratio);
  job.points = static_cast<int>(std::floor((high - job.low) / job.spacing)) + 1;
  return job;
}

double AdaptiveFitter::search_ssq(const SearchJob& job, double log_ratio) const noexcept {
  return fit_damped_sinusoid(job.window, job.stride, radians_per_signal_unit_, first_guess_.dt,
                             -first_guess_.xi, first_guess_.damped_rate() * std::exp(log_ratio),
                             first_guess_.equilibrium == Equilibrium::kUnstable)
      .ssq;
}

long AdaptiveFitter::search_step(SearchJob& job) const noexcept {
  const long rows = static_cast<long>((job.window.size() + job.stride - 1) / job.stride);
  switch (job.phase) {
    case SearchJob::Phase::kCount: {
      const auto finite =
          std::count_if(job.window.begin(), job.window.end(), [](double v) { return std::isfinite(v); });
      job.phase = finite < kMinimumSamples ? SearchJob::Phase::kDone : SearchJob::Phase::kGrid;
      return static_cast<long>(job.window.size());
    }
    case SearchJob::Phase::kGrid: {
      const double ssq = search_ssq(job, job.low + job.spacing * job.next);
      if (ssq < job.best_ssq) {
        job.best_ssq = ssq;
        job.best = job.next;
      }
      if (++job.next < job.points) return rows;
      if (job.best < 0) {
        job.phase = SearchJob::Phase::kDone;
      } else {
        job.log_ratio = job.low + job.spacing * job.best;
        job.phase = job.best > 0 && job.best < job.points - 1 ? SearchJob::Phase::kBelow
                                                              : SearchJob::Phase::kStartValues;
      }
      return rows;
    }
    case SearchJob::Phase::kBelow:
      job.below = search_ssq(job, job.log_ratio - job.spacing);
      job.phase = SearchJob::Phase::kAbove;
      return rows;
    case SearchJob::Phase::kAbove: {
      // Vertex of the parabola through the best point and its two neighbours.
      const double above = search_ssq(job, job.log_ratio + job.spacing);
      const double curvature = job.below - 2.0 * job.best_ssq + above;
      if (curvature > 0.0)
        job.log_ratio +=
            std::clamp(0.5 * job.spacing * (job.below - above) / curvature, -job.spacing, job.spacing);
      job.phase = SearchJob::Phase::kStartValues;
      return rows;
    }
    case SearchJob::Phase::kStartValues:
      // The start values from every sample, one row per unit.
      job.rate = first_guess_.damped_rate() * std::exp(job.log_ratio);
      sinusoid_begin(job.rows, 1, first_guess_.dt, -first_guess_.xi, job.rate,
                     first_guess_.equilibrium == Equilibrium::kUnstable);
      job.phase = SearchJob::Phase::kStartRows;
      return 1;
    case SearchJob::Phase::kStartRows:
      if (job.rows.next < job.window.size()) {
        sinusoid_row(job.rows, job.window, radians_per_signal_unit_);
        return 1;
      }
      job.start = start_values(job.window, job.rate, job.rows);
      job.phase = SearchJob::Phase::kDone;
      return 1;
    case SearchJob::Phase::kDone: return 0;
  }
  return 0;
}

adaptive::State AdaptiveFitter::start_values(std::span<const double> window, double rate,
                                             const adaptive::SinusoidRows& rows) const noexcept {
  const double dt = first_guess_.dt;
  const double xi = first_guess_.xi;
  const bool hyperbolic = first_guess_.equilibrium == Equilibrium::kUnstable;
  const SinusoidFit sinusoid = sinusoid_result(rows);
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

adaptive::State AdaptiveFitter::search(std::span<const double> alpha) const noexcept {
  SearchJob job = search_begin(alpha);
  while (job.phase != SearchJob::Phase::kDone) search_step(job);
  return job.start;
}

void AdaptiveFitter::march_begin(March& m, const adaptive::State& x0, std::size_t length, bool use_mask,
                                 bool jacobian) const noexcept {
  m.x = x0;
  m.sensitivity.setIdentity();  // d x_k / d x_0
  m.qr = RowQr<kStateSize>();
  m.cost = 0.0;
  m.k = 0;
  m.length = length;
  m.use_mask = use_mask;
  m.jacobian = jacobian;
  m.failed = false;
}

bool AdaptiveFitter::march_step(March& m, std::span<const double> alpha) const noexcept {
  if (m.failed || m.k >= m.length) return true;
  const std::size_t k = m.k++;
  if (k > 0) {
    if (m.jacobian) {
      adaptive::Jacobian transition;
      m.x = propagator_.propagate(m.x, transition);
      advance_sensitivity(transition, m.sensitivity);
    } else {
      m.x = propagator_.propagate(m.x);
    }
  }
  if (!std::isfinite(m.x(kAngle)) || !std::isfinite(m.x(kRate))) {
    m.failed = true;
    return true;
  }
  const double z = alpha[k];
  if (std::isfinite(z) && !(m.use_mask && mask_[k] == 0)) {
    const double residual = z * radians_per_signal_unit_ - (m.x(kAngle) + m.x(kOffset));
    m.cost += residual * residual;
    if (m.jacobian) {
      RowQr<kStateSize>::Row row = m.sensitivity.row(kAngle) + m.sensitivity.row(kOffset);
      if (!options_.estimate_drift) row(kDrift) = 0.0;  // held fixed: its column stays out of the fit
      m.qr.add_row(row, residual);
    }
  }
  return m.k >= m.length;
}

double AdaptiveFitter::march(std::span<const double> alpha, const adaptive::State& x0, bool use_mask,
                             RowQr<kStateSize>* qr) const noexcept {
  March m;
  march_begin(m, x0, alpha.size(), use_mask, qr != nullptr);
  while (!march_step(m, alpha)) {}
  if (qr != nullptr) *qr = m.qr;
  return m.failed ? kInf : m.cost;
}

void AdaptiveFitter::lm_begin(Lm& lm, const adaptive::State& theta, std::size_t length,
                              bool use_mask) const noexcept {
  lm.theta = theta;
  lm.iteration = 0;
  lm.trial_phase = false;
  lm.done = false;
  march_begin(lm.march, theta, length, use_mask, true);
}

long AdaptiveFitter::lm_step(Lm& lm, std::span<const double> alpha) const noexcept {
  using Qr = RowQr<kStateSize>;
  if (lm.done) return 0;
  if (!(lm.march.failed || lm.march.k >= lm.march.length)) {
    march_step(lm.march, alpha);
    return 1;
  }
  const double march_cost = lm.march.failed ? kInf : lm.march.cost;
  if (!lm.trial_phase) {
    lm.cost = march_cost;
    if (!std::isfinite(lm.cost) || lm.march.qr.rows() < kMinimumSamples) {
      lm.done = true;
      return 1;
    }
    lm.qr = lm.march.qr;
    // D: running maximum of the column norms, so the trust region does not shrink when a column fades.
    lm.scale = lm.qr.column_norms().cwiseMax(1e-300);
    lm.damping = kInitialDamping;
    lm.growth = 2.0;
  } else {
    if (std::isfinite(march_cost) && march_cost < lm.cost && lm.predicted > 0.0) {
      const double ratio = (lm.cost - march_cost) / lm.predicted;
      lm.theta = lm.trial;
      lm.cost = march_cost;
      lm.qr = lm.march.qr;
      lm.scale = lm.scale.cwiseMax(lm.qr.column_norms());
      // Nielsen's update: shrink the damping smoothly when the model predicts well.
      lm.damping *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3));
      lm.growth = 2.0;
    } else {
      lm.damping *= lm.growth;
      lm.growth *= 2.0;
      if (lm.damping > kMaximumDamping) {
        lm.done = true;
        return 1;
      }
    }
    if (lm.scaled_step <= options_.tolerance * (lm.scaled_theta + options_.tolerance)) {
      lm.done = true;
      return 1;
    }
  }
  if (lm.iteration >= options_.max_iterations) {
    lm.done = true;
    return 1;
  }
  ++lm.iteration;
  const int m = parameters();
  Qr damped = lm.qr;
  for (int i = 0; i < m; ++i) {
    Qr::Row row = Qr::Row::Zero();
    row(i) = std::sqrt(lm.damping) * lm.scale(i);
    damped.add_row(row, 0.0);
  }
  const adaptive::State step = damped.solve(m);
  // Decrease predicted by the linear model: ||d||^2 - ||U step - d||^2.
  lm.predicted = lm.qr.rhs().squaredNorm() -
      (lm.qr.u().triangularView<Eigen::Upper>() * step - lm.qr.rhs()).squaredNorm();
  lm.trial = lm.theta + step;
  lm.scaled_step = lm.scale.cwiseProduct(step).norm();
  lm.scaled_theta = lm.scale.cwiseProduct(lm.theta).norm();
  lm.trial_phase = true;
  march_begin(lm.march, lm.trial, lm.march.length, lm.march.use_mask, true);
  return 1;
}

int AdaptiveFitter::levenberg_marquardt(std::span<const double> alpha, adaptive::State& theta,
                                        bool use_mask) const noexcept {
  Lm lm;
  lm_begin(lm, theta, alpha.size(), use_mask);
  while (!lm.done) lm_step(lm, alpha);
  theta = lm.theta;
  return lm.iteration;
}

void AdaptiveFitter::begin(std::span<const double> alpha) noexcept {
  assert(alpha.size() <= residual_workspace_.size() && "AdaptiveFitter::begin: span beyond the capacity");
  job_ = Job{};
  job_.alpha = alpha;
  job_.search = search_begin(alpha);
  job_.phase = Job::Phase::kSearch;
}

void AdaptiveFitter::begin_refine(std::span<const double> alpha, const adaptive::State& start) noexcept {
  assert(alpha.size() <= residual_workspace_.size() &&
         "AdaptiveFitter::begin_refine: span beyond the capacity");
  job_ = Job{};
  job_.alpha = alpha;
  job_.length = alpha.size();
  lm_begin(job_.lm, start, alpha.size(), false);
  job_.phase = Job::Phase::kStages;
}

bool AdaptiveFitter::advance(long& budget) noexcept {
  while (budget > 0 && job_.phase != Job::Phase::kDone) budget -= job_step();
  return job_.phase == Job::Phase::kDone;
}

long AdaptiveFitter::job_step() noexcept {
  Job& j = job_;
  const std::span<const double> alpha = j.alpha;
  switch (j.phase) {
    case Job::Phase::kIdle:
    case Job::Phase::kDone: return 0;
    case Job::Phase::kSearch: {
      const long cost = search_step(j.search);
      if (j.search.phase != SearchJob::Phase::kDone) return cost;
      if (!j.search.start.allFinite()) {
        j.result = AdaptiveFit{};
        j.result.status = Status::kWarmup;
        j.phase = Job::Phase::kDone;
        return cost;
      }
      // Doubling lengths: the phase extrapolated from a fit of L samples to 2L stays inside the basin.
      j.length = std::min<std::size_t>(alpha.size(), static_cast<std::size_t>(search_samples_));
      lm_begin(j.lm, j.search.start, j.length, false);
      j.phase = Job::Phase::kStages;
      return cost;
    }
    case Job::Phase::kStages: {
      if (!j.lm.done) return lm_step(j.lm, alpha.first(j.length));
      j.iterations += j.lm.iteration;
      if (j.length == alpha.size()) {
        j.theta = j.lm.theta;
        j.result = AdaptiveFit{};
        j.result.iterations = j.iterations;
        march_begin(j.march, j.theta, alpha.size(), false, false);
        j.finite = 0;
        j.phase = Job::Phase::kResiduals;
      } else {
        j.length = std::min(alpha.size(), 2 * j.length);
        lm_begin(j.lm, j.lm.theta, j.length, false);
      }
      return 1;
    }
    case Job::Phase::kResiduals: {
      // Residuals of every finite sample at the solution, for the robust scale and the gate.
      if (j.march.k >= alpha.size()) {
        if (j.finite < kMinimumSamples) {
          j.result.status = Status::kWarmup;
          j.phase = Job::Phase::kDone;
          return 1;
        }
        j.phase = Job::Phase::kMedian;
        return 1;
      }
      const std::size_t k = j.march.k++;
      if (k > 0) j.march.x = propagator_.propagate(j.march.x);
      if (!std::isfinite(j.march.x(kAngle))) {  // kNumericalFailure
        j.phase = Job::Phase::kDone;
        return 1;
      }
      const double residual = alpha[k] * radians_per_signal_unit_ - (j.march.x(kAngle) + j.march.x(kOffset));
      mask_[k] = std::isfinite(residual) ? 1 : 0;
      if (mask_[k] != 0) residual_workspace_[static_cast<std::size_t>(j.finite++)] = std::abs(residual);
      return 1;
    }
    case Job::Phase::kMedian: {
      const auto middle = residual_workspace_.begin() + j.finite / 2;
      std::nth_element(residual_workspace_.begin(), middle, residual_workspace_.begin() + j.finite);
      j.result.robust_std = kMadToStd * *middle;
      // The gate: a zero robust scale (noise-free or quantised-flat data) disables it rather than rejecting all.
      j.limit = j.result.robust_std > 0.0 ? options_.outlier_gate * j.result.robust_std : kInf;
      j.rejected = 0;
      march_begin(j.march, j.theta, alpha.size(), false, false);
      j.phase = Job::Phase::kGate;
      return j.finite;
    }
    case Job::Phase::kGate: {
      if (j.march.k >= alpha.size()) {
        if (j.rejected > 0) {
          lm_begin(j.lm, j.theta, alpha.size(), true);
          j.phase = Job::Phase::kRefit;
        } else {
          march_begin(j.march, j.theta, alpha.size(), true, true);
          j.phase = Job::Phase::kFinal;
        }
        return 1;
      }
      const std::size_t k = j.march.k++;
      if (k > 0) j.march.x = propagator_.propagate(j.march.x);
      if (mask_[k] == 0) return 1;
      const double residual = alpha[k] * radians_per_signal_unit_ - (j.march.x(kAngle) + j.march.x(kOffset));
      if (!(std::abs(residual) <= j.limit)) {
        mask_[k] = 0;
        ++j.rejected;
      }
      return 1;
    }
    case Job::Phase::kRefit:
      if (!j.lm.done) return lm_step(j.lm, alpha);
      j.result.iterations += j.lm.iteration;
      j.theta = j.lm.theta;
      march_begin(j.march, j.theta, alpha.size(), true, true);
      j.phase = Job::Phase::kFinal;
      return 1;
    case Job::Phase::kFinal:
      if (!march_step(j.march, alpha)) return 1;
      conclude();
      j.phase = Job::Phase::kDone;
      return 1;
  }
  return 0;
}

void AdaptiveFitter::conclude() noexcept {
  Job& j = job_;
  AdaptiveFit& out = j.result;
  const RowQr<kStateSize>& qr = j.march.qr;
  out.cost = j.march.failed ? kInf : j.march.cost;
  out.used_samples = qr.rows();
  out.rejected_samples = j.rejected;
  out.x0 = j.theta;
  if (!std::isfinite(out.cost)) return;  // kNumericalFailure
  if (out.used_samples < kMinimumSamples) {
    out.status = Status::kWarmup;
    return;
  }
  const int m = parameters();
  out.noise_std = std::sqrt(out.cost / static_cast<double>(out.used_samples - m));
  if (!qr.full_rank(m)) {
    out.status = Status::kRankDeficient;
    return;
  }
  out.covariance = out.noise_std * out.noise_std * qr.inverse_gram(m);
  // Full rank is necessary, not sufficient: an "oscillation" fitted to noise leaves the columns of w0 and
  // xi independent but weak. The fit counts as identifying the oscillation when it knows w0 better than
  // the few-percent uncertainty it starts from and the damping ratio xi/w0 to better than 0.1.
  const double omega0 = std::abs(j.theta(kOmega0));
  const bool identified = std::sqrt(out.covariance(kOmega0, kOmega0)) < kMaximumRelativeStd * omega0 &&
      std::sqrt(out.covariance(kXi, kXi)) < 0.1 * omega0;
  out.status = identified ? Status::kOk : Status::kRankDeficient;
}

long AdaptiveFitter::max_work(std::size_t samples) const noexcept {
  const auto n = static_cast<long>(samples);
  const long search = std::min<long>(n, search_samples_);
  const SearchJob job = search_begin({});
  const long rows = (search + static_cast<long>(job.stride) - 1) / static_cast<long>(job.stride);
  // The finite count, the grid and the parabola's neighbours, the start values.
  long work = search + static_cast<long>(job.points + 2) * rows + search + 2;
  // One LM: the first march and max_iterations trial marches, a unit of bookkeeping each.
  const auto lm = [&](long length) {
    return static_cast<long>(options_.max_iterations + 1) * (length + 1) + 1;
  };
  for (long length = search;; length = std::min(n, 2 * length)) {
    work += lm(length) + 1;
    if (length >= n) break;
  }
  // The residual pass, the median, the gate, the refit, the final march.
  return work + (n + 1) + n + (n + 1) + lm(n) + 1 + (n + 1) + 1;
}

AdaptiveFit AdaptiveFitter::fit(std::span<const double> alpha) {
  ensure_capacity(alpha.size());
  begin(alpha);
  long budget = std::numeric_limits<long>::max();
  advance(budget);
  return job_.result;
}

AdaptiveFit AdaptiveFitter::refine(std::span<const double> alpha, const adaptive::State& start) {
  ensure_capacity(alpha.size());
  begin_refine(alpha, start);
  long budget = std::numeric_limits<long>::max();
  advance(budget);
  return job_.result;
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
