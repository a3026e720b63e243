#include "accelid/evaluate/survey.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "accelid/evaluate/response.hpp"
#include "accelid/gravity/eotvos.hpp"
#include "accelid/gravity/normal_gravity.hpp"

namespace accelid {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double smooth_step(double t, double centre, double width) {
  return 0.5 * (1.0 + std::tanh((t - centre) / width));
}

/// Linear interpolation of y(x) at xq, x increasing; clamped at the ends.
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double xq) {
  if (xq <= x.front()) return y.front();
  if (xq >= x.back()) return y.back();
  const auto it = std::upper_bound(x.begin(), x.end(), xq);
  const std::size_t i = static_cast<std::size_t>(it - x.begin()) - 1;
  const double u = (xq - x[i]) / (x[i + 1] - x[i]);
  return y[i] + u * (y[i + 1] - y[i]);
}

}  // namespace

void SurveyLine::validate() const {
  require_parameter(std::isfinite(lat0) && std::abs(lat0) < 89.0, "lat0", lat0,
                    "must be in (-89, 89) degrees");
  require_parameter(std::isfinite(lon0), "lon0", lon0, "must be finite");
  require_parameter(speed > 0.0, "speed", speed, "must be > 0 m/s");
  require_parameter(speed + speed_change > 0.0, "speed_change", speed_change, "must keep the speed > 0");
  require_parameter(change_width > 0.0, "change_width", change_width, "must be > 0 s");
  for (const Swell& s : swell) require_parameter(s.period > 0.0, "swell.period", s.period, "must be > 0 s");
  for (const Bump& b : bumps) require_parameter(b.width > 0.0, "bumps.width", b.width, "must be > 0 km");
}

void SurveyEvaluationOptions::validate() const {
  require_parameter(runs >= 1, "runs", runs, "must be >= 1");
  require_parameter(!std::isinf(nav_lag), "nav_lag", nav_lag, "must be finite (NaN: found from the data)");
  require_parameter(nav_lag_max >= 0.0, "nav_lag_max", nav_lag_max, "must be >= 0 s");
  require_parameter(!std::isinf(estimator_delay), "estimator_delay", estimator_delay,
                    "must be finite (NaN: found per method)");
  require_parameter(resolution >= 0.0 && std::isfinite(resolution), "resolution", resolution,
                    "must be >= 0 m (0: the filter as given)");
  filter.validate();
}

SurveySimulation simulate_survey(const Scenario& scenario, std::uint64_t seed, const SurveyLine& line) {
  scenario.validate();
  line.validate();
  if (!scenario.has_acceleration()) {
    throw std::invalid_argument("the survey needs accel_model = linear or pendulum (the element's response)");
  }
  if (scenario.time_jitter != 0.0 || scenario.dt_drift != 0.0) {
    throw std::invalid_argument(
        "the survey is simulated on a regular grid: time_jitter and dt_drift must be 0");
  }
  const std::size_t n = scenario.sample_count();
  SurveySimulation out;
  NavTrack& nav = out.nav;
  nav.t.resize(n), nav.lat.resize(n), nav.lon.resize(n), nav.h.resize(n);
  std::vector<double> distance(n), v_north(n), v_east(n);
  out.vert_accel_true.resize(n);
  const auto velocity = [&](double t) {
    const double v =
        line.speed + line.speed_change * smooth_step(t, line.speed_change_time, line.change_width);
    const double heading =
        (line.heading + line.heading_change * smooth_step(t, line.heading_change_time, line.change_width)) *
        kDeg;
    return std::pair{v * std::cos(heading), v * std::sin(heading)};
  };
  double lat = line.lat0, lon = line.lon0, s = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * scenario.dt;
    double h = 0.0, h2 = 0.0;
    for (const auto& w : line.swell) {
      const double omega = 2.0 * std::numbers::pi / w.period;
      h += w.amplitude * std::sin(omega * t + w.phase);
      h2 -= w.amplitude * omega * omega * std::sin(omega * t + w.phase);
    }
    nav.t[i] = t, nav.lat[i] = lat, nav.lon[i] = lon, nav.h[i] = h, distance[i] = s;
    out.vert_accel_true[i] = h2;
    std::tie(v_north[i], v_east[i]) = velocity(t);
    if (i + 1 < n) {  // midpoint rule to the next sample
      const auto [vn, ve] = velocity(t + 0.5 * scenario.dt);
      const EllipsoidRadii r = ellipsoid_radii(lat);
      const double lat_mid = lat + 0.5 * scenario.dt * vn / (r.meridian + h) / kDeg;
      const EllipsoidRadii rm = ellipsoid_radii(lat_mid);
      lat += scenario.dt * vn / (rm.meridian + h) / kDeg;
      lon += scenario.dt * ve / ((rm.prime_vertical + h) * std::cos(lat_mid * kDeg)) / kDeg;
      s += scenario.dt * std::hypot(vn, ve);
    }
  }
  const double length = distance.back();
  out.anomaly_true.resize(n), out.eotvos_true.resize(n), out.specific_force.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    double dg = 0.0;
    for (const auto& b : line.bumps) {
      const double d = (distance[i] - b.centre * length) / (1000.0 * b.width);
      dg += b.amplitude * std::exp(-0.5 * d * d);
    }
    out.anomaly_true[i] = dg;
    out.eotvos_true[i] = eotvos(nav.lat[i], nav.h[i], v_north[i], v_east[i]);
    out.specific_force[i] = normal_gravity_at_height(nav.lat[i], nav.h[i]) + dg * kMgal +
        out.vert_accel_true[i] - out.eotvos_true[i];
  }
  const double unit = metres_per_second2_per_unit(parse_accel_unit(scenario.accel_units, "accel_units"));
  const std::vector<double>& times = nav.t;
  const std::vector<double>& force = out.specific_force;
  out.record = simulate(scenario, seed, [&](double t) { return interpolate(times, force, t) / unit; });
  return out;
}

double survey_line_median_speed(const Scenario& scenario, const SurveyLine& line) {
  // The navigation does not depend on the seed.
  const SurveySimulation sim = simulate_survey(scenario, 1, line);
  return track_median_speed(nav_kinematics(sim.nav));
}

double survey_window_periods(double filter_length, double period) {
  require_parameter(filter_length >= 0.0 && std::isfinite(filter_length), "filter_length", filter_length,
                    "must be >= 0 s");
  require_parameter(period > 0.0 && std::isfinite(period), "period", period, "must be > 0 s");
  return std::max(1.0, std::floor(filter_length / 8.0 / period));
}

double survey_kalman_q_r(double boxcar, double sigma, double dt) {
  require_parameter(boxcar > 0.0 && std::isfinite(boxcar), "boxcar", boxcar, "must be > 0 s");
  require_parameter(sigma > 0.0 && std::isfinite(sigma), "sigma", sigma, "must be > 0");
  require_parameter(dt > 0.0 && std::isfinite(dt), "dt", dt, "must be > 0 s");
  const double samples = boxcar / dt;
  return 12.0 * sigma * sigma / (samples * samples);
}

double kalman_step_delay(double q_r, double sigma, double dt) {
  require_parameter(q_r > 0.0 && std::isfinite(q_r), "q_r", q_r, "must be > 0");
  require_parameter(sigma > 0.0 && std::isfinite(sigma), "sigma", sigma, "must be > 0");
  require_parameter(dt > 0.0 && std::isfinite(dt), "dt", dt, "must be > 0 s");
  const double lambda = q_r / (sigma * sigma);
  const double gain = 0.5 * (std::sqrt(lambda * lambda + 4.0 * lambda) - lambda);
  return std::log(2.0) / -std::log1p(-gain) * dt;
}

double survey_adaptive_memory_s(double boxcar) {
  require_parameter(boxcar > 0.0 && std::isfinite(boxcar), "boxcar", boxcar, "must be > 0 s");
  return boxcar / std::sqrt(12.0) / kAdaptiveSpreadPerMemory;
}

void apply_survey_choices(MethodOptions& options, const Scenario& scenario, double filter_length) {
  const double period = scenario.assumed_parameters().period();
  const double sigma_arcsec = scenario.sigma > 0.0 ? scenario.sigma : kNoiseFreeSigmaArcsec;
  options.window_periods = survey_window_periods(filter_length, period);
  const double boxcar = options.window_periods * period;
  options.kalman_q_r = survey_kalman_q_r(boxcar, arcsec_to_units(sigma_arcsec, scenario.units), scenario.dt);
  options.adaptive.memory_periods = survey_adaptive_memory_s(boxcar) / period;
}

namespace {

/// D for `method`: the median of t - t_ref over ok rows when the estimator has a t_ref output, else NaN.
double t_ref_delay(const Estimator& estimator, const std::vector<double>& delays) {
  const auto names = estimator.extra_output_names();
  if (std::find(names.begin(), names.end(), "t_ref") == names.end() || delays.empty()) return kNaN;
  std::vector<double> d = delays;
  const auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return *mid;
}

}  // namespace

SurveyEvaluation evaluate_survey(const MethodFactory& factory, const SurveyEvaluationOptions& options,
                                 const SurveyLine& line) {
  options.validate();
  const Scenario& scenario = factory.scenario();
  const AccelerationModel model = scenario.acceleration_model();
  const double unit = metres_per_second2_per_unit(model.units);
  const double to_arcsec = radians_per_unit(scenario.units) / radians_per_unit(AngleUnit::kArcsec);
  SurveyEvaluation result;
  result.scenario = scenario;
  result.line = line;
  result.options = options;
  GravityOptions gravity;
  gravity.filter = options.filter;
  if (options.resolution > 0.0)
    gravity.filter = filter_for_resolution(options.resolution, survey_line_median_speed(scenario, line));
  result.options.filter = gravity.filter;
  // The mean delay of the methods without a t_ref (measured once, on the scenario's element).
  std::vector<double> step_delay(factory.methods().size(), kNaN);
  if (std::isnan(options.estimator_delay)) {
    for (std::size_t m = 0; m < factory.methods().size(); ++m) {
      const Method method = factory.methods()[m];
      const auto names = factory.make(method)->extra_output_names();
      if (std::find(names.begin(), names.end(), "t_ref") != names.end()) continue;
      ResponseOptions ro;
      ro.runs = 4;
      // A step well inside the noise: the small-signal response that the anomaly's slow changes see (a
      // larger step's own innovations broaden the adaptive estimator's; the linear methods do not care).
      ro.step = 0.1 * factory.sigma();
      // The response from alpha_P to the output, on the element's angles (the acceleration model only sets
      // alpha_P's level).
      Scenario element = scenario;
      element.accel_model = "none";
      // The step at the record's middle: the adaptive estimator's response changes along the record (slower
      // while it identifies w0 and xi on the visible swing, faster once it holds them, parameter_hold.hpp),
      // and the anomaly lies along the whole line; the linear methods have converged long before.
      element.step_time = 0.5 * scenario.duration;
      const auto make = [&factory, method] { return factory.make(method); };
      step_delay[m] = response_centroid(measure_response(element, make, ro));
    }
  }
  struct Sums {
    double est = 0.0, ref = 0.0, lag = 0.0, delay = 0.0;
    std::size_t rows = 0;
  };
  std::vector<Sums> sums(factory.methods().size());
  result.methods.resize(factory.methods().size());
  for (int r = 0; r < options.runs; ++r) {
    const SurveySimulation sim =
        simulate_survey(scenario, options.base_seed + static_cast<std::uint64_t>(r), line);
    const std::vector<double>& t = sim.record.t;
    const std::size_t n = t.size();
    const std::vector<char> all_ok(n, 1);
    gravity.nav_lag = 0.0;
    const GravityResult reference = reduce_gravity(t, sim.specific_force, {}, all_ok, sim.nav, gravity);
    result.half_wavelength = reference.half_wavelength;
    result.median_speed = reference.median_speed;
    const NavKinematics kin = nav_kinematics(sim.nav, gravity.differentiator);
    for (std::size_t m = 0; m < factory.methods().size(); ++m) {
      const std::unique_ptr<Estimator> estimator = factory.make(factory.methods()[m]);
      std::vector<double> accel(n), accel_std(n);
      std::vector<char> ok(n);
      std::vector<double> extra(estimator->extra_output_names().size()), delays;
      const auto names = estimator->extra_output_names();
      const auto t_ref_at = std::find(names.begin(), names.end(), "t_ref");
      for (std::size_t i = 0; i < n; ++i) {
        const Estimate e = estimator->step(sim.record.alpha[i]);
        if (t_ref_at != names.end() && e.status == Status::kOk) {
          estimator->extra_outputs(t[i], e, extra);
          const double d = t[i] - extra[static_cast<std::size_t>(t_ref_at - names.begin())];
          if (std::isfinite(d)) delays.push_back(d);
        }
        const AccelEstimate a = model.convert(e.alpha_p * to_arcsec, e.alpha_p_std * to_arcsec);
        accel[i] = a.accel * unit, accel_std[i] = a.accel_std * unit;
        ok[i] = e.status == Status::kOk && std::isfinite(accel[i]) ? 1 : 0;
      }
      GravityOptions g = gravity;
      g.estimator_delay = options.estimator_delay;
      if (std::isnan(g.estimator_delay)) {
        g.estimator_delay = t_ref_delay(*estimator, delays);
        if (std::isnan(g.estimator_delay)) g.estimator_delay = step_delay[m];
        if (std::isnan(g.estimator_delay)) g.estimator_delay = 0.0;
      }
      if (std::isnan(options.nav_lag)) {
        std::vector<double> shifted(t);
        for (double& x : shifted) x -= g.estimator_delay;
        g.nav_lag = estimate_nav_lag(sim.nav, kin, shifted, accel, ok, options.nav_lag_max);
      } else {
        g.nav_lag = options.nav_lag;
      }
      const GravityResult est = reduce_gravity(t, accel, accel_std, ok, sim.nav, g);
      double se = 0.0, sr = 0.0;
      std::size_t rows = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (est.status[i] != GravityStatus::kOk || reference.status[i] != GravityStatus::kOk) continue;
        const double truth_est = interpolate(t, sim.anomaly_true, est.time[i] + g.nav_lag);
        const double de = est.anomaly[i] / kMgal - truth_est;
        const double dr = reference.anomaly[i] / kMgal - sim.anomaly_true[i];
        se += de * de, sr += dr * dr, ++rows;
      }
      sums[m].est += se, sums[m].ref += sr, sums[m].rows += rows, sums[m].lag += g.nav_lag;
      sums[m].delay += g.estimator_delay;
      result.methods[m].run_ratio.push_back(rows > 0 && sr > 0.0 ? std::sqrt(se / sr) : kNaN);
    }
  }
  for (std::size_t m = 0; m < result.methods.size(); ++m) {
    SurveyMethodResult& out = result.methods[m];
    out.method = factory.methods()[m];
    out.rows = sums[m].rows;
    const double rows = static_cast<double>(std::max<std::size_t>(sums[m].rows, 1));
    out.rmse = sums[m].rows > 0 ? std::sqrt(sums[m].est / rows) : kNaN;
    out.reference_rmse = sums[m].rows > 0 ? std::sqrt(sums[m].ref / rows) : kNaN;
    out.ratio = out.rmse / out.reference_rmse;
    out.mean_lag = sums[m].lag / options.runs;
    out.estimator_delay = sums[m].delay / options.runs;
    double mean = 0.0, var = 0.0;
    for (const double x : out.run_ratio) mean += x / options.runs;
    for (const double x : out.run_ratio) var += (x - mean) * (x - mean);
    out.ratio_std = options.runs > 1 ? std::sqrt(var / (options.runs - 1)) : kNaN;
  }
  return result;
}

}  // namespace accelid
