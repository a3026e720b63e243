#include "accelid/simulate/simulator.hpp"

#include <algorithm>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "accelid/model/oscillation.hpp"

namespace accelid {
namespace {

using State = std::array<double, 2>;  // (a, a'), radians

constexpr double kArcsec = std::numbers::pi / 648000.0;

/// Independent, reproducible stream per disturbance (splitmix64 of seed and stream id), so that switching
/// one disturbance on does not change the random numbers of another.
std::mt19937_64 make_stream(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return std::mt19937_64(z ^ (z >> 31));
}

enum StreamId : std::uint64_t { kWhite = 0, kColoured, kOutlierWhen, kOutlierSign, kDropout, kTimeJitter };

/// Equation (1) with time-varying w0 and base forcing (scenario.hpp).
struct NonlinearOscillator {
  const Scenario& s;
  double sign;  // +1 stable, -1 unstable
  double omega0_at(double t) const noexcept {
    const double step = t >= s.omega0_step_time ? 1.0 + s.omega0_step : 1.0;
    return s.omega0 * (1.0 + s.omega0_drift * t / s.omega0_drift_time) * step;
  }
  double forcing_at(double t) const noexcept {
    return s.forcing_amp * kArcsec * std::sin(s.forcing_ratio * s.omega0 * t);
  }
  void operator()(const State& x, State& dxdt, double t) const noexcept {
    const double w0 = omega0_at(t);
    dxdt[0] = x[1];
    dxdt[1] = -2.0 * s.xi * x[1] - sign * w0 * w0 * std::sin(x[0]) + s.omega0 * s.omega0 * forcing_at(t);
  }
};

double alpha_p_at(const Scenario& s, double t) {
  double steps = 0.0;
  const long count = std::lround(s.step_count);
  for (long j = 0; j < count; ++j) {
    const double centre = s.step_time + static_cast<double>(j) * s.step_interval;
    steps += 0.5 * (1.0 + std::tanh((t - centre) / s.step_width));
  }
  return s.alpha_p + s.alpha_p_step * steps;
}
double thermal_at(const Scenario& s, double t) {
  return s.thermal_drift * (1.0 - std::exp(-t / s.thermal_tau));
}
double harmonic_at(const Scenario& s, double t) {
  const double envelope = 1.0 + s.harmonic_mod * std::sin(2.0 * std::numbers::pi * t / s.harmonic_mod_period);
  return s.harmonic_amp * envelope * std::sin(s.harmonic_ratio * s.omega0 * t + s.harmonic_phase);
}

void reserve_all(SimulatedRecord& r, std::size_t n) {
  for (auto* column : {&r.t, &r.alpha, &r.alpha_p_true, &r.alpha_p_accel_true, &r.alpha_zm_true,
                       &r.alpha_c_true, &r.alpha_s_true, &r.omega0_true, &r.xi_true, &r.noise_true}) {
    column->reserve(n);
  }
}

}  // namespace

SimulatedRecord simulate(const Scenario& scenario, std::uint64_t seed) {
  return simulate(scenario, seed, {});
}

SimulatedRecord simulate(const Scenario& scenario, std::uint64_t seed,
                         const std::function<double(double)>& acceleration) {
  scenario.validate();
  if (acceleration && !scenario.has_acceleration()) {
    throw std::invalid_argument("an acceleration profile needs accel_model = linear or pendulum");
  }
  const Scenario& s = scenario;
  SimulatedRecord record;
  record.scenario = s;
  record.seed = seed;
  const std::size_t n = s.sample_count();
  reserve_all(record, n);

  // The sample times: the regular grid, or (time_jitter, dt_drift) a logger's clock, whose samples are taken at
  // the jittered times and stamped with them. The jitter is truncated at 4 std (<= 0.4 dt), so time increases.
  std::vector<double> times(n);
  std::mt19937_64 jitter_rng = make_stream(seed, kTimeJitter);
  std::normal_distribution<double> jitter_normal(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double nominal = static_cast<double>(i) * s.dt;
    times[i] = nominal;
    if (s.dt_drift != 0.0) times[i] += s.dt_drift * nominal * nominal / (2.0 * s.duration);
    if (s.time_jitter > 0.0 && i > 0)
      times[i] += s.time_jitter * s.dt * std::clamp(jitter_normal(jitter_rng), -4.0, 4.0);
  }

  const double amplitude = s.amplitude_deg * std::numbers::pi / 180.0;
  State x{amplitude * std::sin(s.phase), amplitude * s.omega0 * std::cos(s.phase)};
  const NonlinearOscillator system{s, s.equilibrium == Equilibrium::kStable ? 1.0 : -1.0};

  // Error control relative to the signal's own scale, so a 1e-5 rad swing is integrated as accurately
  // (relative to itself) as a 10-degree one.
  const double scale = std::max({std::abs(amplitude), s.forcing_amp * kArcsec, 1e-12});
  namespace odeint = boost::numeric::odeint;
  auto stepper = odeint::make_dense_output(1e-13 * scale, 1e-12, odeint::runge_kutta_dopri5<State>());

  std::mt19937_64 white_rng = make_stream(seed, kWhite);
  std::mt19937_64 coloured_rng = make_stream(seed, kColoured);
  std::mt19937_64 outlier_when_rng = make_stream(seed, kOutlierWhen);
  std::mt19937_64 outlier_sign_rng = make_stream(seed, kOutlierSign);
  std::mt19937_64 dropout_rng = make_stream(seed, kDropout);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double ar1_phi = std::exp(-s.dt / s.ar1_tau);
  const double ar1_innovation = s.ar1_sigma * std::sqrt(1.0 - ar1_phi * ar1_phi);
  double coloured = s.ar1_sigma * normal(coloured_rng);  // start in the stationary distribution
  const double to_units = kArcsec / radians_per_unit(s.units);
  // alpha_P(t) in arcsec: from a(t) through the acceleration model's exact forward map, or the default profile.
  const bool accelerated = s.has_acceleration();
  const AccelerationModel accel_model = accelerated ? s.acceleration_model() : AccelerationModel{};
  auto accel_at = [&](double t) { return acceleration ? acceleration(t) : s.acceleration_at(t); };
  auto alpha_p_now = [&](double t) {
    return accelerated ? accel_model.angle(accel_at(t)) : alpha_p_at(s, t);
  };
  if (accelerated) record.accel_true.reserve(n);
  const double rad_to_units = 1.0 / radians_per_unit(s.units);

  auto observe = [&](const State& state, double t) {
    const double a = state[0];
    const double a_arcsec = a / kArcsec;
    const double k2_arcsec = s.k2 * a * a / kArcsec;
    const double alpha_p_arcsec = alpha_p_now(t);
    const double clean = alpha_p_arcsec + thermal_at(s, t) + a_arcsec + k2_arcsec + harmonic_at(s, t);
    double noise = s.sigma * normal(white_rng) + coloured;
    coloured = ar1_phi * coloured + ar1_innovation * normal(coloured_rng);
    if (uniform(outlier_when_rng) < s.outlier_rate) {
      noise += (uniform(outlier_sign_rng) < 0.5 ? -1.0 : 1.0) * s.outlier_amp;
    }
    double measured = clean + noise;
    if (s.quantisation > 0.0) measured = std::round(measured / s.quantisation) * s.quantisation;
    const bool dropped = uniform(dropout_rng) < s.dropout_rate;

    const double w0 = system.omega0_at(t);
    const OscillatorParameters now{.omega0 = w0, .xi = s.xi, .dt = s.dt, .equilibrium = s.equilibrium};
    const Vector2 amplitudes = oscillation_basis(now).amplitudes(a, state[1]);

    record.t.push_back(t);
    record.alpha.push_back(dropped ? kNaN : measured * to_units);
    record.alpha_p_true.push_back((alpha_p_arcsec + thermal_at(s, t)) * to_units);
    record.alpha_p_accel_true.push_back(alpha_p_arcsec * to_units);
    if (accelerated) record.accel_true.push_back(accel_at(t));
    record.alpha_zm_true.push_back(a * rad_to_units);
    record.alpha_c_true.push_back(amplitudes[0] * rad_to_units);
    record.alpha_s_true.push_back(amplitudes[1] * rad_to_units);
    record.omega0_true.push_back(w0);
    record.xi_true.push_back(s.xi);
    record.noise_true.push_back((measured - clean) * to_units);
  };
  if (s.release_interval <= 0.0) {
    odeint::integrate_times(stepper, system, x, times.begin(), times.end(), s.dt, observe);
    return record;
  }
  // Repeated releases: each segment [k T_r, (k + 1) T_r) starts from the release state at its first instant.
  std::vector<double> segment;
  auto first = times.begin();
  for (long k = 0; first != times.end(); ++k) {
    const double start = static_cast<double>(k) * s.release_interval;
    const double end = start + s.release_interval;
    const auto last = std::find_if(first, times.end(), [end](double t) { return t >= end; });
    if (first == last) continue;
    const double w0 = system.omega0_at(start);
    x = State{amplitude * std::sin(s.phase), amplitude * w0 * std::cos(s.phase)};
    segment.assign(first, last);
    const bool at_release = segment.front() == start;
    if (!at_release) segment.insert(segment.begin(), start);
    bool skip = !at_release;  // the release instant itself is not a sample
    odeint::integrate_times(stepper, system, x, segment.begin(), segment.end(), s.dt,
                            [&](const State& state, double t) {
                              if (skip) {
                                skip = false;
                                return;
                              }
                              observe(state, t);
                            });
    first = last;
  }
  return record;
}

}  // namespace accelid
