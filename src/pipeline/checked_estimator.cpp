#include "accelid/pipeline/checked_estimator.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid {

long long kalman_alpha_p_memory(double sigma, double q_r) noexcept {
  return q_r > 0.0 ? std::llround(std::sqrt(sigma * sigma / q_r)) : 0;
}

void check_lsq_window(const OscillatorParameters& p, int window, double rank_tolerance, RunChecks& checks) {
  const LsqCoefficients coefficients = lsq_coefficients(p, window, rank_tolerance);
  if (!coefficients.separable()) {
    throw std::invalid_argument("--window " + std::to_string(window) +
                                " cannot separate alpha_P from the oscillation (rank " +
                                std::to_string(coefficients.rank) + " < 3): use a longer window");
  }
  if (lsq_window_shorter_than_period(p, window)) {
    std::ostringstream text;
    text << "the window (" << window << " samples, " << lsq_window_periods(p, window)
         << " periods) is shorter than one period; the noise gain is " << lsq_inflation(coefficients)
         << "x that of a whole-period window";
    checks.warn("short-window", text.str());
  }
}

RunCheckSettings run_check_settings(Method method, std::string units) {
  return RunCheckSettings{.method = std::string(to_string(method)),
                          .units = std::move(units),
                          .linear_model = method != Method::kAdaptive,
                          .adaptive = method == Method::kAdaptive || method == Method::kWindowFit};
}

double startup_periods_from_seconds(double seconds, const OscillatorParameters& p) {
  if (!(seconds > 0.0 && std::isfinite(seconds))) throw std::invalid_argument("--startup-s must be > 0 s");
  const double periods = seconds / p.period();
  if (periods < 0.5) {
    throw std::invalid_argument("--startup-s " + format_number(seconds) +
                                " is shorter than half a period of the first guess (" +
                                format_number(p.period()) + " s)");
  }
  return periods;
}

std::unique_ptr<Estimator> make_checked_estimator(Method method, const OscillatorParameters& p,
                                                  const EstimatorSettings& settings, RunChecks& checks,
                                                  bool smooth) {
  switch (method) {
    case Method::kKalman: {
      const KalmanFilter::Options& o = settings.kalman;
      checks.configure(p, o.sigma, kalman_alpha_p_memory(o.sigma, o.q_r),
                       "filter's memory for alpha_P, sqrt(sigma^2 / q_r),");
      return make_estimator(method, p, settings);
    }
    case Method::kLsq: {
      checks.configure(p, settings.lsq.sigma, settings.lsq.window, "LSQ window");
      auto estimator = make_estimator(method, p, settings);  // validates the options first
      check_lsq_window(p, settings.lsq.window, settings.lsq.rank_tolerance, checks);
      return estimator;
    }
    case Method::kAdaptive: {
      // noise_std 0: estimated from the start-up fit, so there is no given sigma to check.
      const double sigma = settings.adaptive.noise_std > 0.0 ? settings.adaptive.noise_std : kNaN;
      if (smooth) {
        checks.configure(p, sigma, 0, "");
        return make_estimator(method, p, settings);
      }
      auto estimator = make_estimator(method, p, settings);
      checks.configure(p, sigma, estimator->startup_samples(), "start-up window");
      if (settings.adaptive.step_budget > 0) {
        // Given only if no row gets an estimate: the deferred fit may be what a short record lacked.
        checks.explain(
            "the bounded step (--step-budget " + std::to_string(settings.adaptive.step_budget) +
            ") spreads the start-up fit over the samples after the start-up window, about half a "
            "window more; for a recorded file --step-budget 0 starts as soon as the window is full");
      }
      return estimator;
    }
    case Method::kWindowFit:
      checks.configure(p, kNaN, settings.window_fit.window, "window");
      return make_estimator(method, p, settings);
    case Method::kAdaline:
      checks.configure(p, settings.adaline.sigma, settings.adaline.window, "ADALINE delay line");
      return make_estimator(method, p, settings);
  }
  throw std::invalid_argument("method: unknown");
}

}  // namespace accelid
