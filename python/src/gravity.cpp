// python/src/gravity.cpp: the survey reduction (accelid/gravity/) and the estimators' response
// (evaluate/response.hpp). SI units (m/s2, degrees, metres, s), as the C++ library; `accelid gravity` writes
// mGal (multiply by 1e5).
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <string>

#include "accelid/evaluate/methods.hpp"
#include "accelid/evaluate/response.hpp"
#include "accelid/evaluate/response_estimator.hpp"
#include "accelid/evaluate/survey.hpp"
#include "accelid/gravity/differentiator.hpp"
#include "accelid/gravity/eotvos.hpp"
#include "accelid/gravity/normal_gravity.hpp"
#include "accelid/gravity/reduction.hpp"
#include "accelid/gravity/survey_filter.hpp"
#include "accelid/gravity/tide.hpp"
#include "bindings.hpp"

namespace accelid::python {

namespace {

std::vector<double> to_vector(const InputArray& a, const char* what) {
  const std::span<const double> s = samples_of(a, what);
  return {s.begin(), s.end()};
}

const char* status_word(GravityStatus s) {
  switch (s) {
    case GravityStatus::kOk: return "ok";
    case GravityStatus::kEstimate: return "estimate";
    case GravityStatus::kNoNav: return "no_nav";
    case GravityStatus::kEdge: return "edge";
  }
  return "ok";
}

NavTrack nav_from(const py::dict& nav) {
  NavTrack track;
  for (const char* key : {"t", "lat", "lon", "h"}) {
    if (!nav.contains(key))
      throw py::value_error(std::string("nav: no '") + key + "' (t, lat, lon, h are needed)");
  }
  track.t = to_vector(nav["t"].cast<InputArray>(), "nav t");
  track.lat = to_vector(nav["lat"].cast<InputArray>(), "nav lat");
  track.lon = to_vector(nav["lon"].cast<InputArray>(), "nav lon");
  track.h = to_vector(nav["h"].cast<InputArray>(), "nav h");
  if (nav.contains("v_north") || nav.contains("v_east")) {
    if (!nav.contains("v_north") || !nav.contains("v_east"))
      throw py::value_error("nav: give v_north and v_east, or neither");
    track.v_north = to_vector(nav["v_north"].cast<InputArray>(), "nav v_north");
    track.v_east = to_vector(nav["v_east"].cast<InputArray>(), "nav v_east");
  }
  return track;
}

}  // namespace

void bind_gravity(py::module_& m) {
  m.def(
      "simulate_survey",
      [](const Scenario& s, std::uint64_t seed) {
        SurveySimulation r;
        {
          py::gil_scoped_release release;
          r = simulate_survey(s, seed);
        }
        py::dict out;
        out["t"] = take_vector(std::move(r.record.t));
        out["alpha"] = take_vector(std::move(r.record.alpha));
        out["accel_true"] = take_vector(std::move(r.record.accel_true));
        out["lat"] = take_vector(std::move(r.nav.lat));
        out["lon"] = take_vector(std::move(r.nav.lon));
        out["h"] = take_vector(std::move(r.nav.h));
        for (double& x : r.vert_accel_true) x /= kMgal;
        for (double& x : r.eotvos_true) x /= kMgal;
        for (double& x : r.specific_force) x /= kMgal;
        out["anomaly_true"] = take_vector(std::move(r.anomaly_true));
        out["vert_accel_true"] = take_vector(std::move(r.vert_accel_true));
        out["eotvos_true"] = take_vector(std::move(r.eotvos_true));
        out["specific_force_true"] = take_vector(std::move(r.specific_force));
        return out;
      },
      py::arg("scenario"), py::arg("seed") = 1,
      "The simulated survey line of `accelid simulate --scenario survey --nav-out` (docs/gravity.md): a dict "
      "of "
      "numpy arrays t, alpha, accel_true, lat, lon, h, anomaly_true, vert_accel_true, eotvos_true, "
      "specific_force_true (mGal).");
  m.attr("MGAL") = kMgal;
  m.def("normal_gravity", py::vectorize(&normal_gravity), py::arg("lat"),
        "WGS84 normal gravity on the ellipsoid, m/s2 (GeographicLib, Somigliana); lat in degrees.");
  m.def("normal_gravity_at_height", py::vectorize(&normal_gravity_at_height), py::arg("lat"), py::arg("h"),
        "WGS84 normal gravity at ellipsoidal height h (m), m/s2 (GeographicLib's closed form).");
  m.def("free_air_correction", py::vectorize(&free_air_correction), py::arg("lat"), py::arg("h"),
        "gamma0(lat) - gamma(lat, h), m/s2 (exact; added to observed gravity).");
  m.def("free_air_second_order", py::vectorize(&free_air_second_order), py::arg("lat"), py::arg("h"),
        "The second-order free-air series (Heiskanen & Moritz 2-124), m/s2.");
  m.def("eotvos", py::vectorize(&eotvos), py::arg("lat"), py::arg("h"), py::arg("v_north"), py::arg("v_east"),
        "Eötvös correction, full form: 2 w v_E cos(lat) + v_E^2/(N+h) + v_N^2/(M+h), m/s2 (added).");
  m.def("longman_tide", py::vectorize(&longman_tide), py::arg("unix_time"), py::arg("lat"), py::arg("lon"),
        py::arg("h"), "Longman (1959) tide correction, m/s2 (added); unix_time in UTC seconds.");
  m.def(
      "differentiate",
      [](const InputArray& t, const InputArray& x, int degree, int half_width) {
        TrackDerivatives d = differentiate(samples_of(t, "t"), samples_of(x, "x"),
                                           {.degree = degree, .half_width = half_width});
        py::dict out;
        out["first"] = take_vector(std::move(d.first));
        out["second"] = take_vector(std::move(d.second));
        return out;
      },
      py::arg("t"), py::arg("x"), py::arg("degree") = DifferentiatorOptions{}.degree,
      py::arg("half_width") = DifferentiatorOptions{}.half_width,
      "First and second derivatives by a local polynomial fit (exact on polynomials up to `degree`).");
  m.def(
      "second_derivative_noise_gain",
      [](int degree, int half_width) {
        return second_derivative_noise_gain({degree, half_width});
      },
      py::arg("degree") = DifferentiatorOptions{}.degree,
      py::arg("half_width") = DifferentiatorOptions{}.half_width,
      "sqrt(sum d_k^2): white noise sigma gives sigma'' = gain sigma / dt^2.");
  m.def(
      "filter_taps",
      [](const std::string& spec, double dt) {
        return take_vector(filter_taps(parse_survey_filter(spec, "filter"), dt));
      },
      py::arg("filter"), py::arg("dt"),
      "Taps of blackman:S | gaussian:S | none at step dt (sum 1, symmetric).");
  m.def(
      "filter_zero_phase",
      [](const InputArray& taps, const InputArray& x) {
        FilteredSeries f = filter_zero_phase(samples_of(taps, "taps"), samples_of(x, "x"));
        std::vector<std::uint8_t> complete(f.complete.begin(), f.complete.end());
        return py::make_tuple(take_vector(std::move(f.value)), take_vector(std::move(complete)));
      },
      py::arg("taps"), py::arg("x"), "Zero-phase filtering (NaN = gap): (values, complete-window flags).");
  m.def(
      "reduce_gravity",
      [](const InputArray& t, const InputArray& accel, const py::object& accel_std, const py::object& ok,
         const py::dict& nav, const std::string& filter, const py::object& nav_lag, double nav_lag_max,
         const std::string& tide, double t0, int diff_degree, int diff_half_width, double estimator_delay) {
        const std::vector<double> tv = to_vector(t, "t"), av = to_vector(accel, "accel");
        std::vector<double> sv;
        if (!accel_std.is_none()) sv = to_vector(accel_std.cast<InputArray>(), "accel_std");
        std::vector<char> okv(tv.size(), 1);
        if (!ok.is_none()) {
          const std::vector<double> o = to_vector(ok.cast<InputArray>(), "ok");
          if (o.size() != tv.size()) throw py::value_error("ok: one flag per sample");
          for (std::size_t i = 0; i < o.size(); ++i) okv[i] = o[i] != 0.0 ? 1 : 0;
        }
        if (tide != "none" && tide != "longman")
          throw py::value_error("tide '" + tide + "': use none or longman");
        GravityOptions o;
        o.filter = parse_survey_filter(filter, "filter");
        o.differentiator = {.degree = diff_degree, .half_width = diff_half_width};
        o.tide = tide == "longman" ? TideModel::kLongman : TideModel::kNone;
        o.t0_unix = t0;
        o.estimator_delay = estimator_delay;
        const NavTrack track = nav_from(nav);
        if (py::isinstance<py::str>(nav_lag)) {
          if (nav_lag.cast<std::string>() != "auto")
            throw py::value_error("nav_lag: 'auto' or a number of seconds");
          std::vector<double> shifted(tv);
          for (double& x : shifted) x -= estimator_delay;
          o.nav_lag =
              estimate_nav_lag(track, nav_kinematics(track, o.differentiator), shifted, av, okv, nav_lag_max);
        } else {
          o.nav_lag = nav_lag.cast<double>();
        }
        GravityResult r = reduce_gravity(tv, av, sv, okv, track, o);
        py::dict out;
        out["time"] = take_vector(std::move(r.time));
        out["lat"] = take_vector(std::move(r.lat));
        out["lon"] = take_vector(std::move(r.lon));
        out["h"] = take_vector(std::move(r.h));
        out["accel"] = take_vector(std::move(r.accel));
        out["vert_accel"] = take_vector(std::move(r.vert_accel));
        out["eotvos"] = take_vector(std::move(r.eotvos));
        out["normal_gravity"] = take_vector(std::move(r.normal_gravity));
        out["free_air"] = take_vector(std::move(r.free_air));
        out["tide"] = take_vector(std::move(r.tide));
        out["gravity"] = take_vector(std::move(r.gravity));
        out["anomaly"] = take_vector(std::move(r.anomaly));
        out["anomaly_std"] = take_vector(std::move(r.anomaly_std));
        py::list status;
        for (GravityStatus s : r.status) status.append(status_word(s));
        out["status"] = status;
        out["nav_lag"] = o.nav_lag;
        out["dt"] = r.dt;
        out["median_speed"] = r.median_speed;
        out["filter_length"] = r.filter_length;
        out["half_wavelength"] = r.half_wavelength;
        out["cutoff_hz"] = r.cutoff_hz;
        return out;
      },
      py::arg("t"), py::arg("accel"), py::arg("accel_std") = py::none(), py::arg("ok") = py::none(),
      py::arg("nav"), py::arg("filter") = "blackman:240", py::arg("nav_lag") = 0.0,
      py::arg("nav_lag_max") = 60.0, py::arg("tide") = "none", py::arg("t0") = 0.0,
      py::arg("diff_degree") = DifferentiatorOptions{}.degree,
      py::arg("diff_half_width") = DifferentiatorOptions{}.half_width, py::arg("estimator_delay") = 0.0,
      "`accelid gravity` on arrays (SI units): accel in m/s2, nav a dict with t, lat, lon, h [, v_north, "
      "v_east]; each row reduced at t - estimator_delay (s; returned as `time`); returns the columns (m/s2), "
      "status words and the resolution.");
  m.def(
      "measure_response",
      [](const Scenario& scenario, const std::string& method, double step, int runs, std::uint64_t seed,
         int frequencies, double after, bool paired) {
        const Method which = parse_method(method, "method");
        EstimatorResponse r = measure_response(scenario, response_estimator(scenario, which, {}),
                                               {.step = step,
                                                .runs = runs,
                                                .seed = seed,
                                                .frequencies = frequencies,
                                                .after = after,
                                                .paired = paired});
        py::dict out;
        out["t"] = take_vector(std::move(r.t));
        out["step_response"] = take_vector(std::move(r.step_response));
        std::vector<double> f, mag, phase, delay;
        for (const FrequencyPoint& p : r.frequency) {
          f.push_back(p.frequency), mag.push_back(p.magnitude), phase.push_back(p.phase),
              delay.push_back(p.group_delay);
        }
        out["frequency"] = take_vector(std::move(f));
        out["magnitude"] = take_vector(std::move(mag));
        out["phase"] = take_vector(std::move(phase));
        out["group_delay"] = take_vector(std::move(delay));
        out["step_delay"] = r.step_delay;
        out["mean_delay"] = r.centroid;
        out["rise"] = r.rise;
        out["t10"] = r.t10;
        out["t90"] = r.t90;
        out["f_3db"] = r.f_3db;
        out["f_6db"] = r.f_6db;
        out["final_value"] = r.final_value;
        return out;
      },
      py::arg("scenario"), py::arg("method"), py::arg("step") = ResponseOptions{}.step,
      py::arg("runs") = ResponseOptions{}.runs, py::arg("seed") = ResponseOptions{}.seed,
      py::arg("frequencies") = ResponseOptions{}.frequencies, py::arg("after") = ResponseOptions{}.after,
      py::arg("paired") = ResponseOptions{}.paired,
      "`accelid response` with the evaluation's configuration of `method` (MethodFactory).");
}

}  // namespace accelid::python
