#include "accelid/evaluate/response.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "accelid/simulate/simulator.hpp"

namespace accelid {

namespace {

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

double crossing(const std::vector<double>& t, const std::vector<double>& s, double level) {
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (s[k] >= level) return t[k];
  }
  return kNoValue;
}

double level_crossing(const std::vector<FrequencyPoint>& grid, double level) {
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (grid[i].magnitude < level) {
      if (i == 0) return grid[0].frequency;
      const FrequencyPoint &a = grid[i - 1], &b = grid[i];
      const double w = (a.magnitude - level) / (a.magnitude - b.magnitude);
      return a.frequency + w * (b.frequency - a.frequency);
    }
  }
  return kNoValue;
}

}  // namespace

void ResponseOptions::validate() const {
  if (!(step != 0.0) || !std::isfinite(step)) throw std::invalid_argument("step: must be finite and != 0");
  if (runs < 1) throw std::invalid_argument("runs: must be >= 1 (got " + std::to_string(runs) + ")");
  if (frequencies < 2) throw std::invalid_argument("frequencies: must be >= 2");
}

EstimatorResponse measure_response(const Scenario& scenario,
                                   const std::function<std::unique_ptr<Estimator>()>& make,
                                   const ResponseOptions& options) {
  options.validate();
  Scenario base = scenario;
  base.alpha_p_step = 0.0;
  base.step_count = 1.0;
  base.duration = scenario.step_time + options.after;
  Scenario stepped = base;
  stepped.alpha_p_step = options.step;
  stepped.step_width = 1e-3;
  EstimatorResponse r;
  std::vector<double> sum;
  std::size_t begin = 0;
  for (int run = 0; run < options.runs; ++run) {
    const std::uint64_t seed = options.seed + static_cast<std::uint64_t>(run);
    const SimulatedRecord with = simulate(stepped, seed);
    const SimulatedRecord without = simulate(base, seed);
    if (run == 0) {
      while (begin < with.t.size() && with.t[begin] < scenario.step_time) ++begin;
      if (begin + 2 >= with.t.size()) {
        throw std::invalid_argument("step_time: leaves fewer than 2 samples after the step in the record");
      }
      sum.assign(with.t.size() - begin, 0.0);
      for (std::size_t k = begin; k < with.t.size(); ++k) r.t.push_back(with.t[k] - scenario.step_time);
    }
    const std::unique_ptr<Estimator> a = make();
    const std::unique_ptr<Estimator> b = options.paired ? make() : nullptr;
    for (std::size_t k = 0; k < with.t.size(); ++k) {
      const Estimate ea = a->step(with.alpha[k]);
      const double reference = options.paired ? b->step(without.alpha[k]).alpha_p : without.alpha_p_true[k];
      if (k >= begin) sum[k - begin] += (ea.alpha_p - reference) / options.step;
    }
  }
  r.step_response.resize(sum.size());
  for (std::size_t k = 0; k < sum.size(); ++k) r.step_response[k] = sum[k] / options.runs;
  r.t10 = crossing(r.t, r.step_response, 0.1);
  r.t50 = crossing(r.t, r.step_response, 0.5);
  r.t90 = crossing(r.t, r.step_response, 0.9);
  r.step_delay = r.t50;
  r.rise = r.t90 - r.t10;
  r.final_value = r.step_response.back();

  const double dt = r.t.size() > 1 ? r.t[1] - r.t[0] : scenario.dt;
  const double span = r.t.back() - r.t.front() + dt;
  const double f_lo = 1.0 / span, f_hi = 0.5 / dt;
  double previous_phase = 0.0;
  for (int i = 0; i < options.frequencies; ++i) {
    const double f = f_lo * std::pow(f_hi / f_lo, static_cast<double>(i) / (options.frequencies - 1));
    std::complex<double> h = 0.0;
    for (std::size_t k = 0; k < r.step_response.size(); ++k) {
      const double impulse = r.step_response[k] - (k > 0 ? r.step_response[k - 1] : 0.0);
      h += impulse * std::polar(1.0, -2.0 * std::numbers::pi * f * r.t[k]);
    }
    double phase = std::arg(h);
    if (i > 0)
      phase -= 2.0 * std::numbers::pi * std::round((phase - previous_phase) / (2.0 * std::numbers::pi));
    previous_phase = phase;
    r.frequency.push_back(
        {.frequency = f, .magnitude = std::abs(h), .phase = phase, .group_delay = kNoValue});
  }
  for (std::size_t i = 0; i < r.frequency.size(); ++i) {
    const std::size_t lo = i > 0 ? i - 1 : i, hi = i + 1 < r.frequency.size() ? i + 1 : i;
    const double dphi = r.frequency[hi].phase - r.frequency[lo].phase;
    const double dw = 2.0 * std::numbers::pi * (r.frequency[hi].frequency - r.frequency[lo].frequency);
    r.frequency[i].group_delay = -dphi / dw;
  }
  r.f_3db = level_crossing(r.frequency, std::sqrt(0.5));
  r.f_6db = level_crossing(r.frequency, 0.5);
  r.centroid = response_centroid(r);
  return r;
}

namespace {

/// sum h_k t_k^p of the impulse response h_0 = s_0, h_k = s_k - s_(k-1), with the remainder to the DC gain 1
/// (1 - s at the last sample) at the last sample's time: every method's gain at 0 Hz is 1, and a small slow
/// tail left at the record's end (1 - s ~ 1e-3 at 400 s for the Kalman filter) would otherwise be dropped from
/// the second moment, where its weight grows with t^2.
double impulse_moment(const EstimatorResponse& r, int power) {
  if (r.t.empty()) return kNaN;
  double sum = 0.0, previous = 0.0;
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    sum += (r.step_response[k] - previous) * std::pow(r.t[k], power);
    previous = r.step_response[k];
  }
  return sum + (1.0 - previous) * std::pow(r.t.back(), power);
}

}  // namespace

double response_centroid(const EstimatorResponse& response) { return impulse_moment(response, 1); }

double response_spread(const EstimatorResponse& response) {
  const double c = impulse_moment(response, 1);
  return std::sqrt(std::max(0.0, impulse_moment(response, 2) - c * c));
}

}  // namespace accelid
