// soak/soak.cpp: `accelid_soak`, the long-run check (not a test: minutes, not seconds).
//
// Feeds a generated signal through each estimator for N samples (default 1e8) and checks what must hold
// however long an instrument runs:
//   * kalman:   P symmetric (to 1e-12, relative to sqrt(P_ii P_jj)) and positive definite (LLT) every
//               --check-every samples and at the end, for the paper's filter (Q = 0, a growing memory that
//               reaches sigma^2 / 1e8) and for a random-walk filter (q_r = 1e-4); mean NIS of the Q = 0 filter
//               within 5 standard deviations of 1 (the model is exact, so NIS ~ chi^2(1) i.i.d.).
//   * lsq:      the recursive form (O(1) sliding sums) within 1e-12 of the direct form L y, which is computed
//               here from an own copy of the window; the difference is relative to the signal scale.
//   * adaline:  Widrow-Hoff training on the true references for the first --train-fraction of the run, then
//               inference: the output equals W x computed from an own copy of the window (the delay line
//               holds exactly the latest K samples, forever) and no update happens once training stops.
//   * adaptive: the EKF's 6 x 6 covariance symmetric and positive definite, no numerical failure.
//   * every estimator: every output finite where the status says ok; resident memory (VmRSS) at the end
//     no larger than after the warm-up (+ 1 MiB of allocator noise): nothing grows with the run length.
// The signal is closed form, regenerated each sample (no arrays): offset + A e^{-xi t'} sin(w t' + phase)
// + Gaussian noise, with t' the time since the last release. kalman and adaptive see an undamped, never
// released oscillation (persistent excitation, so w0 stays observable over 1e7 s); lsq and adaline a damped
// one released again every 6000 samples (the damped basis is where the recursive sums' error grows).
// In Debug builds (EIGEN_RUNTIME_NO_MALLOC) the per-sample loop also runs with Eigen's allocation guard on.
// Exit status: 0 if every check passes, 1 if one fails, 2 for a bad option.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/io/number_parse.hpp"
#include "accelid/model/parameters.hpp"

namespace {

using accelid::Estimate;
using accelid::OscillatorParameters;
using accelid::Status;
using accelid::Vector3;

// ---- settings -------------------------------------------------------------------------------------------

struct SoakSettings {
  std::int64_t samples = 100'000'000;
  std::vector<std::string> estimators{"kalman", "lsq", "adaline", "adaptive"};
  std::uint64_t seed = 1;
  std::int64_t check_every = 1000;
  double train_fraction = 0.1;
};

constexpr double kSymmetryBound = 1e-12;  // covariance symmetric
constexpr double kRecursiveLsqBound = 1e-12;  // recursive LSQ within 1e-12 of the direct form
constexpr double kDelayLineBound = 1e-12;  // ADALINE output vs W x from an own copy of the window
constexpr long kRssGrowthBoundKb = 1024;  // allocator and page noise; a per-sample leak of 1 byte is 95 MiB
constexpr int kWindow = 1257;  // 2 periods of the default element at 10 Hz (docs/theory.md 4.2)
constexpr std::int64_t kReleaseEvery = 6000;  // lsq/adaline signal: released again every 600 s (~9.5 periods)

// ---- the signal -----------------------------------------------------------------------------------------

struct SignalShape {
  double alpha_p = 100.0;  // arcsec
  double amplitude = 1800.0;  // arcsec (0.5 deg)
  double omega0 = 0.1;  // rad/s
  double xi = 0.0;  // 1/s
  double dt = 0.1;  // s
  double phase = 0.7;  // rad
  std::int64_t release_every = 0;  // samples; 0 = never released again
  double sigma = 1.0;  // arcsec
};

/// Sample n of offset + A e^{-xi t'} sin(w t' + phase) + noise, with the truth (alpha_P, alpha_C, alpha_S) in
/// the current-time convention of types.hpp: alpha_S = a(t_n), alpha_C = A e^{-xi t'} cos(w t' + phase).
class SoakSignal {
 public:
  SoakSignal(const SignalShape& shape, std::uint64_t seed)
      : shape_(shape), rate_(std::sqrt(shape.omega0 * shape.omega0 - shape.xi * shape.xi)), rng_(seed) {}

  double next(Vector3& truth) {
    const std::int64_t k = shape_.release_every > 0 ? n_ % shape_.release_every : n_;
    ++n_;
    const double t = shape_.dt * static_cast<double>(k);  // one rounding, never accumulated
    const double envelope = shape_.amplitude * std::exp(-shape_.xi * t);
    const double angle = rate_ * t + shape_.phase;
    truth = Vector3(shape_.alpha_p, envelope * std::cos(angle), envelope * std::sin(angle));
    return shape_.alpha_p + truth[2] + noise_(rng_);
  }
  /// Samples since the last release, before the next call (a window lies in one release if this >= K).
  std::int64_t since_release() const noexcept {
    return shape_.release_every > 0 ? n_ % shape_.release_every : n_;
  }
  double scale() const noexcept { return std::abs(shape_.alpha_p) + shape_.amplitude; }

 private:
  SignalShape shape_;
  double rate_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  std::int64_t n_ = 0;
};

OscillatorParameters parameters_of(const SignalShape& s) {
  OscillatorParameters p{.omega0 = s.omega0, .xi = s.xi, .dt = s.dt};
  p.validate();
  return p;
}

// ---- measurements ---------------------------------------------------------------------------------------

struct MemoryUsage {
  long rss_kb = -1;  // VmRSS
  long hwm_kb = -1;  // VmHWM (peak)
};

MemoryUsage read_memory() {
  MemoryUsage m;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    long value = 0;
    if (std::sscanf(line.c_str(), "VmRSS: %ld kB", &value) == 1) m.rss_kb = value;
    if (std::sscanf(line.c_str(), "VmHWM: %ld kB", &value) == 1) m.hwm_kb = value;
  }
  return m;
}

/// Symmetry and positive definiteness of a covariance, scale-free: on the correlation matrix
/// D^{-1/2} P D^{-1/2} (the states differ by many orders of magnitude in size).
template <int N>
struct CovarianceCheck {
  std::int64_t checks = 0;
  std::int64_t not_spd = 0;  // LLT failed, a non-positive or non-finite diagonal
  double worst_asymmetry = 0.0;  // max |P_ij - P_ji| / sqrt(P_ii P_jj)
  double smallest_eigenvalue =
      std::numeric_limits<double>::infinity();  // of the correlation matrix: 0 would be singular

  void operator()(const Eigen::Matrix<double, N, N>& p) {
    ++checks;
    const Eigen::Matrix<double, N, 1> d = p.diagonal();
    if (!(d.array() > 0.0).all() || !p.allFinite()) {
      ++not_spd;
      worst_asymmetry = std::numeric_limits<double>::infinity();
      return;
    }
    const Eigen::Matrix<double, N, 1> s = d.cwiseSqrt().cwiseInverse();
    const Eigen::Matrix<double, N, N> corr = s.asDiagonal() * p * s.asDiagonal();
    worst_asymmetry = std::max(worst_asymmetry, (corr - corr.transpose()).cwiseAbs().maxCoeff());
    const Eigen::Matrix<double, N, N> symmetric = 0.5 * (corr + corr.transpose());
    if (Eigen::LLT<Eigen::Matrix<double, N, N>>(symmetric).info() != Eigen::Success) ++not_spd;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eigen(symmetric, Eigen::EigenvaluesOnly);
    smallest_eigenvalue = std::min(smallest_eigenvalue, eigen.eigenvalues()[0]);
  }
};

/// The last K samples in a doubled ring buffer, so the window (oldest first) is one contiguous span.
class WindowCopy {
 public:
  explicit WindowCopy(int k) : k_(k), values_(Eigen::VectorXd::Zero(2 * k)) {}
  void push(double y) noexcept {
    values_[head_] = y;
    values_[head_ + k_] = y;
    head_ = head_ + 1 == k_ ? 0 : head_ + 1;
  }
  Eigen::Map<const Eigen::VectorXd> window() const noexcept {
    return Eigen::Map<const Eigen::VectorXd>(values_.data() + head_, k_);
  }

 private:
  int k_;
  Eigen::VectorXd values_;
  int head_ = 0;
};

struct Check {
  std::string name;
  std::string value;
  std::string bound;
  bool ok = true;
};

struct RunReport {
  std::string estimator;
  std::int64_t samples = 0;
  double seconds = 0.0;
  MemoryUsage start, warm, end;
  std::vector<Check> checks;
};

std::string format(double v, int digits = 3) {
  char text[40];
  std::snprintf(text, sizeof text, "%.*g", digits, v);
  return text;
}

// The consistency test flags a share alarm_rate of clean rows, in runs of up to W rows (consistency_monitor.hpp):
// over n clean rows the flagged share has mean a and, by Chebyshev, std <= sqrt(a (2 W - 1) / n). The soak
// counts flagged rows where the model holds and bounds them at the mean plus five such std.
struct FlaggedRows {
  std::int64_t flagged = 0, clean = 0;
  void count(const Estimate& e) {
    ++clean;
    if (e.status == Status::kModelMismatch) ++flagged;
  }
  Check check(const accelid::ConsistencyMonitor& monitor, double alarm_rate) const {
    const double n = static_cast<double>(std::max<std::int64_t>(clean, 1));
    const double bound = alarm_rate + 5.0 * std::sqrt(alarm_rate * (2.0 * monitor.window() - 1.0) / n);
    const double share = static_cast<double>(flagged) / n;
    return {"model_mismatch share of " + std::to_string(clean) + " rows the model explains", format(share),
            "<= " + format(bound), share <= bound};
  }
};

bool finite_estimate(const Estimate& e) {
  return std::isfinite(e.alpha_p) && std::isfinite(e.alpha_c) && std::isfinite(e.alpha_s);
}

/// Runs `step(n)` for n = 0..samples-1 and records time and memory (warm = after the first 1 %).
template <typename Step>
void timed_run(RunReport& report, std::int64_t samples, Step&& step) {
  const std::int64_t warmup = std::max<std::int64_t>(std::min<std::int64_t>(samples, 20'000), samples / 100);
  const auto begin = std::chrono::steady_clock::now();
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(false);  // Debug builds: a heap allocation per sample asserts
#endif
  for (std::int64_t n = 0; n < samples; ++n) {
    if (n == warmup) report.warm = read_memory();
    step(n);
  }
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(true);
#endif
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  if (report.warm.rss_kb < 0) report.warm = read_memory();
  report.end = read_memory();
  report.samples = samples;
}

// ---- the estimators -------------------------------------------------------------------------------------

void soak_kalman(const SoakSettings& settings, std::vector<RunReport>& reports) {
  const SignalShape shape{};  // undamped, never released
  const OscillatorParameters p = parameters_of(shape);
  for (const double q_r : {0.0, 1e-4}) {
    RunReport report;
    report.estimator = q_r == 0.0 ? "kalman (Q = 0)" : "kalman (q_r = 1e-4)";
    report.start = read_memory();
    accelid::KalmanFilter::Options o;
    o.sigma = shape.sigma;
    o.q_r = q_r;
    accelid::KalmanFilter filter(p, o);
    SoakSignal signal(shape, settings.seed);
    CovarianceCheck<3> covariance;
    std::int64_t not_ok = 0, not_finite = 0, nis_count = 0;
    FlaggedRows flagged;
    double nis_sum = 0.0;
    constexpr std::int64_t kNisSkip = 1000;  // the first innovations are dominated by the prior
    Vector3 truth;
    Estimate last;
    timed_run(report, settings.samples, [&](std::int64_t n) {
      last = filter.step(signal.next(truth));
      flagged.count(last);
      if (last.status != Status::kOk && last.status != Status::kModelMismatch)
        ++not_ok;
      else if (!finite_estimate(last))
        ++not_finite;
      if (n >= kNisSkip && std::isfinite(last.nis)) {
        nis_sum += last.nis;
        ++nis_count;
      }
      if ((n + 1) % settings.check_every == 0) covariance(filter.covariance());
    });
    covariance(filter.covariance());
    report.checks.push_back({"P symmetric: max abs(P_ij - P_ji) / sqrt(P_ii P_jj)",
                             format(covariance.worst_asymmetry), "<= 1e-12",
                             covariance.worst_asymmetry <= kSymmetryBound});
    report.checks.push_back({"P positive definite (LLT), " + std::to_string(covariance.checks) + " checks",
                             std::to_string(covariance.not_spd) + " failures (min corr. eigenvalue " +
                                 format(covariance.smallest_eigenvalue) + ")",
                             "0", covariance.not_spd == 0});
    report.checks.push_back(
        {"status ok (or model_mismatch) and finite every sample",
         std::to_string(not_ok) + " not ok, " + std::to_string(not_finite) + " non-finite", "0",
         not_ok == 0 && not_finite == 0});
    report.checks.push_back(flagged.check(filter.monitor(), o.alarm_rate));
    const double mean_nis = nis_count > 0 ? nis_sum / static_cast<double>(nis_count) : accelid::kNaN;
    if (q_r == 0.0) {
      // NIS ~ chi^2(1), i.i.d. for the exact model: the mean has std sqrt(2 / n).
      const double bound = 5.0 * std::sqrt(2.0 / static_cast<double>(std::max<std::int64_t>(nis_count, 1)));
      report.checks.push_back({"mean NIS (exact model)", format(mean_nis, 6), "1 +- " + format(bound),
                               std::abs(mean_nis - 1.0) <= bound});
      const double z = (last.alpha_p - truth[0]) / last.alpha_p_std;
      report.checks.push_back({"final alpha_P error / alpha_p_std (std " + format(last.alpha_p_std) + "\")",
                               format(z), "abs(z) <= 5", std::abs(z) <= 5.0});
    } else {
      report.checks.push_back(
          {"mean NIS (model has a random walk the signal lacks)", format(mean_nis, 6), "(reported)", true});
    }
    reports.push_back(std::move(report));
  }
}

void soak_lsq(const SoakSettings& settings, std::vector<RunReport>& reports) {
  SignalShape shape;
  shape.xi = 0.005;
  shape.release_every = kReleaseEvery;
  const OscillatorParameters p = parameters_of(shape);
  RunReport report;
  report.estimator = "lsq (recursive vs direct)";
  report.start = read_memory();
  accelid::SlidingLsq::Options o;
  o.window = kWindow;
  o.form = accelid::LsqForm::kRecursive;
  o.sigma = shape.sigma;
  accelid::SlidingLsq lsq(p, o);
  const accelid::CoefficientMatrix& coefficients = lsq.coefficients().rows;
  WindowCopy window(kWindow);
  SoakSignal signal(shape, settings.seed);
  double worst = 0.0, squared_error = 0.0;
  std::int64_t compared = 0, not_ok = 0, error_count = 0;
  FlaggedRows flagged;
  // The model holds for the test once the monitor's prediction errors all come from windows within one
  // release (each error is predicted from the window before it): the last W of the variance test and the last
  // N of the whiteness test. A window across a release is a model break that the test should flag.
  const std::int64_t clean_after =
      kWindow + std::max<std::int64_t>(lsq.monitor().window(), lsq.monitor().whiteness().window());
  Vector3 truth;
  timed_run(report, settings.samples, [&](std::int64_t n) {
    const bool in_one_release = signal.since_release() >= kWindow - 1;
    const bool model_holds = signal.since_release() >= clean_after;
    const double y = signal.next(truth);
    window.push(y);
    const Estimate e = lsq.step(y);
    if (n < kWindow - 1) return;  // warm-up
    if (model_holds) flagged.count(e);
    if ((e.status != Status::kOk && e.status != Status::kModelMismatch) || !finite_estimate(e)) ++not_ok;
    if ((n + 1) % settings.check_every != 0) return;
    const Vector3 direct = coefficients * window.window();
    const double diff = (Vector3(e.alpha_p, e.alpha_c, e.alpha_s) - direct).cwiseAbs().maxCoeff();
    worst = std::max(worst, diff / signal.scale());
    ++compared;
    if (in_one_release) {
      squared_error += (e.alpha_p - truth[0]) * (e.alpha_p - truth[0]);
      ++error_count;
    }
  });
  report.checks.push_back(
      {"recursive - direct, max over " + std::to_string(compared) + " samples / (abs(alpha_P) + A)",
       format(worst), "<= 1e-12", worst <= kRecursiveLsqBound});
  report.checks.push_back({"status ok (or model_mismatch) and finite after warm-up",
                           std::to_string(not_ok) + " not ok", "0", not_ok == 0});
  report.checks.push_back(flagged.check(lsq.monitor(), o.alarm_rate));
  // MSE / CRLB^2: the compared windows within one release are about error_count * check_every / K
  // independent ones at least, so the ratio's std is at most sqrt(2 K / (error_count * check_every)).
  const double ratio =
      squared_error / static_cast<double>(std::max<std::int64_t>(error_count, 1)) / (lsq.crlb() * lsq.crlb());
  const double independent =
      static_cast<double>(error_count) * std::min(1.0, static_cast<double>(settings.check_every) / kWindow);
  const double bound = 5.0 * std::sqrt(2.0 / std::max(independent, 1.0));
  report.checks.push_back({"alpha_P MSE / CRLB^2 (" + std::to_string(error_count) + " windows)",
                           format(ratio, 5), "1 +- " + format(bound), std::abs(ratio - 1.0) <= bound});
  reports.push_back(std::move(report));
}

void soak_adaline(const SoakSettings& settings, std::vector<RunReport>& reports) {
  SignalShape shape;
  shape.xi = 0.005;
  shape.release_every = kReleaseEvery;
  RunReport report;
  report.estimator = "adaline (train, then infer)";
  report.start = read_memory();
  accelid::Adaline::Options o;
  o.nominal = parameters_of(shape);
  o.window = kWindow;
  o.gamma = 0.01;
  o.sigma = shape.sigma;
  accelid::Adaline adaline(o);
  WindowCopy window(kWindow);
  SoakSignal signal(shape, settings.seed);
  const auto training_samples =
      static_cast<std::int64_t>(settings.train_fraction * static_cast<double>(settings.samples));
  double worst = 0.0;
  std::int64_t compared = 0, not_ok = 0;
  FlaggedRows flagged;
  const std::int64_t clean_after =  // as for the LSQ
      kWindow + std::max<std::int64_t>(adaline.monitor().window(), adaline.monitor().whiteness().window());
  long updates_when_training_ended = 0;
  Vector3 truth;
  timed_run(report, settings.samples, [&](std::int64_t n) {
    const bool in_one_release = signal.since_release() >= kWindow - 1;
    const bool model_holds = signal.since_release() >= clean_after;
    const double y = signal.next(truth);
    window.push(y);
    Estimate e;
    if (n < training_samples) {
      // Train only on windows the constant-coefficient model fits: one across a release would teach the
      // network a wrong map (as accelid train skips windows whose reference changes).
      e = in_one_release ? adaline.step(y, truth, accelid::kAllNeurons) : adaline.step(y);
    } else {
      if (n == training_samples) updates_when_training_ended = adaline.adaptation_count();
      e = adaline.step(y);
    }
    if (n < kWindow - 1) return;
    if (model_holds && n >= training_samples) flagged.count(e);
    if ((e.status != Status::kOk && e.status != Status::kModelMismatch) || !finite_estimate(e)) ++not_ok;
    if (n < training_samples || (n + 1) % settings.check_every != 0) return;
    const Vector3 direct = adaline.weights() * window.window();
    worst = std::max(
        worst, (Vector3(e.alpha_p, e.alpha_c, e.alpha_s) - direct).cwiseAbs().maxCoeff() / signal.scale());
    ++compared;
  });
  if (training_samples >= settings.samples) updates_when_training_ended = adaline.adaptation_count();
  report.checks.push_back(
      {"output - W x (own window copy), max over " + std::to_string(compared) + " samples / scale",
       format(worst), "<= 1e-12", worst <= kDelayLineBound});
  report.checks.push_back({"status ok (or model_mismatch) and finite after warm-up",
                           std::to_string(not_ok) + " not ok", "0", not_ok == 0});
  report.checks.push_back(flagged.check(adaline.monitor(), o.alarm_rate));
  report.checks.push_back({"weights finite after " + std::to_string(updates_when_training_ended) + " updates",
                           adaline.weights().allFinite() ? "finite" : "NOT finite", "finite",
                           adaline.weights().allFinite()});
  report.checks.push_back({"no update after training stopped",
                           std::to_string(adaline.adaptation_count() - updates_when_training_ended), "0",
                           adaline.adaptation_count() == updates_when_training_ended});
  reports.push_back(std::move(report));
}

// The default element, damped (xi = 0.005: the swing is below the noise ~1,300 s after a release) and released
// again every 2,000 s: the parameters are held while the swing is in the noise (parameter_hold.hpp) and resume
// at each release. w0 and xi are checked against the truth just before each release (held) and one period
// after it (resumed): at most 5 std each time (a false failure per ~1.7e6 checks), and the share beyond 3 std
// reported against 0.27 % + 5 of its binomial std.
void soak_adaptive_releases(const SoakSettings& settings, std::vector<RunReport>& reports) {
  SignalShape shape{};
  shape.xi = 0.005;
  shape.release_every = 20'000;
  OscillatorParameters first_guess = parameters_of(shape);
  first_guess.omega0 = 0.098;
  first_guess.xi = 0.006;
  RunReport report;
  report.estimator = "adaptive, released every 2000 s";
  report.start = read_memory();
  accelid::AdaptiveEkf ekf(first_guess);
  SoakSignal signal(shape, settings.seed + 1);
  const auto period =
      static_cast<std::int64_t>(std::lround(2.0 * std::numbers::pi / shape.omega0 / shape.dt));
  std::int64_t checks = 0, beyond_3 = 0, failures = 0;
  double worst = 0.0;
  std::int64_t held_before_release = 0;
  Vector3 truth;
  timed_run(report, settings.samples, [&](std::int64_t n) {
    const Estimate e = ekf.step(signal.next(truth));
    if (e.status == Status::kNumericalFailure) ++failures;
    const std::int64_t k = (n + 1) % shape.release_every;  // samples since the release, after this one
    const bool before_release = k == 0, after_release = k == period;
    if (n < shape.release_every || !(before_release || after_release) || !ekf.started()) return;
    if (before_release && ekf.parameter_hold().held()) ++held_before_release;
    // The signal is the linear oscillator; the filter's sin(a) shifts its w0 by A^2 / 16 = 4.8e-6 relative at
    // 0.5 deg, under a tenth of w0's std after a release.
    for (const double z : {(e.omega0 - shape.omega0) / e.omega0_std, (e.xi - shape.xi) / e.xi_std}) {
      ++checks;
      const double a = std::isfinite(z) ? std::abs(z) : 1e300;
      worst = std::max(worst, a);
      if (a > 3.0) ++beyond_3;
    }
  });
  const double share = checks > 0 ? static_cast<double>(beyond_3) / static_cast<double>(checks) : 0.0;
  const double p3 = 0.0027;
  const double share_bound =
      p3 + 5.0 * std::sqrt(p3 * (1.0 - p3) / std::max<double>(1.0, static_cast<double>(checks)));
  report.checks.push_back({"w0, xi vs truth before and a period after each release: " +
                               std::to_string(checks) + " checks, worst |error| / std",
                           format(worst), "<= 5", checks > 0 && worst <= 5.0});
  report.checks.push_back({"share of those checks beyond 3 std", format(share), "<= " + format(share_bound),
                           share <= share_bound});
  report.checks.push_back({"releases with the parameters held just before them",
                           std::to_string(held_before_release) + " of " + std::to_string(checks / 4),
                           "(reported)", true});
  report.checks.push_back({"numerical_failure", std::to_string(failures), "0", failures == 0});
  reports.push_back(std::move(report));
}

void soak_adaptive(const SoakSettings& settings, std::vector<RunReport>& reports) {
  const SignalShape shape{};  // undamped, never released: w0 stays observable
  OscillatorParameters first_guess = parameters_of(shape);
  first_guess.omega0 *= 0.98;  // 2 % off: it has to identify w0
  first_guess.xi = 0.003;
  RunReport report;
  report.estimator = "adaptive (EKF)";
  report.start = read_memory();
  accelid::AdaptiveEkf ekf(first_guess);
  SoakSignal signal(shape, settings.seed);
  CovarianceCheck<accelid::adaptive::kStateSize> covariance;
  std::int64_t failures = 0, not_finite = 0;
  Estimate last;
  Vector3 truth;
  timed_run(report, settings.samples, [&](std::int64_t n) {
    last = ekf.step(signal.next(truth));
    if (last.status == Status::kNumericalFailure) ++failures;
    if (last.status == Status::kOk && !finite_estimate(last)) ++not_finite;
    if (ekf.started() && (n + 1) % settings.check_every == 0) covariance(ekf.covariance());
  });
  if (ekf.started()) covariance(ekf.covariance());
  report.checks.push_back({"P symmetric: max abs(P_ij - P_ji) / sqrt(P_ii P_jj)",
                           format(covariance.worst_asymmetry), "<= 1e-12",
                           covariance.worst_asymmetry <= kSymmetryBound});
  report.checks.push_back({"P positive definite (LLT), " + std::to_string(covariance.checks) + " checks",
                           std::to_string(covariance.not_spd) + " failures (min corr. eigenvalue " +
                               format(covariance.smallest_eigenvalue) + ")",
                           "0", covariance.not_spd == 0 && covariance.checks > 0});
  report.checks.push_back({"numerical_failure / non-finite ok outputs",
                           std::to_string(failures) + " / " + std::to_string(not_finite), "0",
                           failures == 0 && not_finite == 0});
  report.checks.push_back(
      {"final w0 relative error (reported; std " + format(last.omega0_std / shape.omega0) + ")",
       format(last.omega0 / shape.omega0 - 1.0), "(reported)", true});
  reports.push_back(std::move(report));
  soak_adaptive_releases(settings, reports);
}

// ---- the command line -----------------------------------------------------------------------------------

std::int64_t parse_count(std::string_view text, std::string_view name, double minimum) {
  const double value = accelid::parse_number_or_throw(text, name);
  if (!(value >= minimum && value <= 1e15 && value == std::floor(value))) {
    throw std::invalid_argument(std::string(name) + " = " + std::string(text) +
                                " is out of range: must be a whole number >= " + format(minimum));
  }
  return static_cast<std::int64_t>(value);
}

SoakSettings parse_settings(int argc, char** argv) {
  SoakSettings s;
  for (int i = 1; i < argc; ++i) {
    const std::string_view flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      std::printf(
          "accelid_soak [--samples N] [--estimators kalman,lsq,adaline,adaptive] [--seed S] [--check-every "
          "M]\n"
          "             [--train-fraction F]\n"
          "Long-run check: N samples (default 1e8) through each estimator; exit 0 if every check passes.\n");
      std::exit(0);
    }
    if (i + 1 >= argc) throw std::invalid_argument(std::string(flag) + ": needs a value (see --help)");
    const std::string_view value = argv[++i];
    if (flag == "--samples") {
      s.samples = parse_count(value, "--samples", 1.0);
    } else if (flag == "--seed") {
      s.seed = static_cast<std::uint64_t>(parse_count(value, "--seed", 0.0));
    } else if (flag == "--check-every") {
      s.check_every = parse_count(value, "--check-every", 1.0);
    } else if (flag == "--train-fraction") {
      s.train_fraction = accelid::parse_number_or_throw(value, "--train-fraction");
      if (!(s.train_fraction >= 0.0 && s.train_fraction <= 1.0))
        throw std::invalid_argument("--train-fraction = " + std::string(value) +
                                    " is out of range: must be in [0, 1]");
    } else if (flag == "--estimators") {
      s.estimators.clear();
      std::stringstream list{std::string(value)};
      for (std::string name; std::getline(list, name, ',');) {
        if (name != "kalman" && name != "lsq" && name != "adaline" && name != "adaptive")
          throw std::invalid_argument("--estimators: '" + name +
                                      "' is not one of kalman, lsq, adaline, adaptive");
        s.estimators.push_back(name);
      }
    } else {
      throw std::invalid_argument("unknown option '" + std::string(flag) + "' (see --help)");
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  SoakSettings settings;
  try {
    settings = parse_settings(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "accelid_soak: %s\n", e.what());
    return 2;
  }
  std::printf(
      "accelid_soak: %lld samples per estimator, seed %llu, covariance/direct-form check every %lld "
      "samples\n",
      static_cast<long long>(settings.samples), static_cast<unsigned long long>(settings.seed),
      static_cast<long long>(settings.check_every));
  std::fflush(stdout);
  std::vector<RunReport> reports;
  for (const auto& name : settings.estimators) {
    const std::size_t first = reports.size();
    if (name == "kalman") soak_kalman(settings, reports);
    if (name == "lsq") soak_lsq(settings, reports);
    if (name == "adaline") soak_adaline(settings, reports);
    if (name == "adaptive") soak_adaptive(settings, reports);
    for (std::size_t i = first; i < reports.size(); ++i) {  // progress while the next one runs
      std::printf("  done: %-28s %7.1f s\n", reports[i].estimator.c_str(), reports[i].seconds);
      std::fflush(stdout);
    }
  }
  bool all_ok = true;
  std::printf(
      "\n| estimator | samples | wall s | ns/sample | VmRSS start / warm / end, kB | growth kB | VmHWM kB |\n"
      "|---|---:|---:|---:|---:|---:|---:|\n");
  for (auto& r : reports) {
    const long growth = r.end.rss_kb - r.warm.rss_kb;
    const bool memory_ok = growth <= kRssGrowthBoundKb;
    r.checks.push_back({"VmRSS growth after warm-up, kB", std::to_string(growth), "<= 1024", memory_ok});
    std::printf("| %s | %lld | %.1f | %.1f | %ld / %ld / %ld | %ld | %ld |\n", r.estimator.c_str(),
                static_cast<long long>(r.samples), r.seconds,
                1e9 * r.seconds / static_cast<double>(r.samples), r.start.rss_kb, r.warm.rss_kb, r.end.rss_kb,
                growth, r.end.hwm_kb);
  }
  std::printf("\n| estimator | check | value | bound | result |\n|---|---|---|---|---|\n");
  for (const auto& r : reports) {
    for (const auto& c : r.checks) {
      std::printf("| %s | %s | %s | %s | %s |\n", r.estimator.c_str(), c.name.c_str(), c.value.c_str(),
                  c.bound.c_str(), c.ok ? "ok" : "FAILED");
      all_ok = all_ok && c.ok;
    }
  }
  std::printf("\n%s\n", all_ok ? "all checks passed" : "SOME CHECKS FAILED");
  return all_ok ? 0 : 1;
}
