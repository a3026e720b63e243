// python/src/model_simulate.cpp: parameters, the oscillation basis, Status/Estimate, scenarios, the simulator.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <string>

#include "accelid/formats/scenario_toml.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/model/oscillation.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/simulate/scenario.hpp"
#include "accelid/simulate/simulator.hpp"
#include "bindings.hpp"

namespace accelid::python {
namespace {

bool is_text_key(const std::string& key) {
  return key == "name" || key == "equilibrium" || key == "units" || key == "accel_model" ||
      key == "accel_units";
}

py::object scenario_value(const Scenario& s, const std::string& key) {
  if (key == "name") return py::str(s.name);
  if (key == "equilibrium") return py::str(std::string(to_string(s.equilibrium)));
  if (key == "units") return py::str(std::string(to_string(s.units)));
  if (key == "accel_model") return py::str(s.accel_model);
  if (key == "accel_units") return py::str(s.accel_units);
  if (key == "accel_positions") return py::cast(s.accel_positions);
  if (const auto v = s.number(key)) return py::float_(*v);
  Scenario probe = s;
  set_scenario_key(probe, key, "");  // an unknown key: throws std::invalid_argument listing the known keys
  return py::none();
}

/// set_scenario_key from a Python value: text as it is, numbers in their shortest round-trip form (exact).
void set_scenario_value(Scenario& s, const std::string& key, const py::handle& value) {
  if (py::isinstance<py::str>(value)) {
    set_scenario_key(s, key, value.cast<std::string>());
  } else if (is_text_key(key)) {
    throw py::type_error("scenario key '" + key + "' takes a string");
  } else if (key == "accel_positions") {  // a sequence of numbers (or their text "a1,a2,...")
    std::string text;
    for (const auto& item : value) text += (text.empty() ? "" : ",") + format_number(item.cast<double>());
    set_scenario_key(s, key, text);
  } else {
    set_scenario_key(s, key, format_number(value.cast<double>()));
  }
}

}  // namespace

void bind_model_and_simulator(py::module_& m) {
  py::enum_<Status>(m, "Status", "Outcome of one per-sample step (the CSV `status` column).")
      .value("OK", Status::kOk)
      .value("WARMUP", Status::kWarmup)
      .value("GAP", Status::kGap)
      .value("OUTLIER", Status::kOutlier)
      .value("RANK_DEFICIENT", Status::kRankDeficient)
      .value("NUMERICAL_FAILURE", Status::kNumericalFailure)
      .value("MODEL_MISMATCH", Status::kModelMismatch);
  py::tuple names(kStatusCount);
  for (int code = 0; code < kStatusCount; ++code)
    names[code] = py::str(std::string(to_string(static_cast<Status>(code))));
  m.attr("STATUS_NAMES") = names;

  py::class_<Estimate>(m, "Estimate",
                       "One estimator output (NaN where the estimator does not produce a field).")
      .def(py::init<>())
      .def_readonly("alpha_p", &Estimate::alpha_p)
      .def_readonly("alpha_c", &Estimate::alpha_c)
      .def_readonly("alpha_s", &Estimate::alpha_s)
      .def_readonly("alpha_p_std", &Estimate::alpha_p_std)
      .def_readonly("nis", &Estimate::nis)
      .def_readonly("omega0", &Estimate::omega0)
      .def_readonly("omega0_std", &Estimate::omega0_std)
      .def_readonly("xi", &Estimate::xi)
      .def_readonly("xi_std", &Estimate::xi_std)
      .def_readonly("status", &Estimate::status);

  auto params = py::class_<OscillatorParameters>(
      m, "OscillatorParameters", "w0 (rad/s), xi (1/s), dt (s), equilibrium, units; validated.");
  params
      .def(py::init([](double omega0, double xi, double dt, const std::string& equilibrium,
                       const std::string& units) {
             OscillatorParameters p{.omega0 = omega0,
                                    .xi = xi,
                                    .dt = dt,
                                    .equilibrium = parse_equilibrium(equilibrium, "equilibrium"),
                                    .units = parse_angle_unit(units, "units")};
             p.validate();
             return p;
           }),
           py::arg("omega0") = 0.1, py::arg("xi") = 0.005, py::arg("dt") = 0.1,
           py::arg("equilibrium") = "stable", py::arg("units") = "arcsec")
      .def_readwrite("omega0", &OscillatorParameters::omega0)
      .def_readwrite("xi", &OscillatorParameters::xi)
      .def_readwrite("dt", &OscillatorParameters::dt)
      .def_property(
          "equilibrium", [](const OscillatorParameters& p) { return std::string(to_string(p.equilibrium)); },
          [](OscillatorParameters& p, const std::string& v) {
            p.equilibrium = parse_equilibrium(v, "equilibrium");
          })
      .def_property(
          "units", [](const OscillatorParameters& p) { return std::string(to_string(p.units)); },
          [](OscillatorParameters& p, const std::string& v) { p.units = parse_angle_unit(v, "units"); })
      .def("validate", &OscillatorParameters::validate)
      .def("damped_rate", &OscillatorParameters::damped_rate)
      .def("period", &OscillatorParameters::period)
      .def("samples_per_period", &OscillatorParameters::samples_per_period);
  declare_fields(params, {"omega0", "xi", "dt", "equilibrium", "units"});

  m.def(
      "radians_per_unit",
      [](const std::string& units) { return radians_per_unit(parse_angle_unit(units, "units")); },
      py::arg("units"), "Radians in one unit: rad 1, deg pi/180, arcsec pi/648000.");

  auto basis = py::class_<OscillationBasis>(
      m, "OscillationBasis", "b_C(tau), b_S(tau) of the linearised oscillation (model/oscillation.hpp).");
  basis
      .def(py::init([](double lambda, double rate, bool hyperbolic) {
             return OscillationBasis{lambda, rate, hyperbolic};
           }),
           py::arg("lambda_"), py::arg("rate"), py::arg("hyperbolic") = false)
      .def_readwrite("lambda_", &OscillationBasis::lambda)
      .def_readwrite("rate", &OscillationBasis::rate)
      .def_readwrite("hyperbolic", &OscillationBasis::hyperbolic)
      .def(
          "at",
          [](const OscillationBasis& b, const InputArray& tau) {
            const auto t = samples_of(tau, "tau");
            py::array_t<double> out({static_cast<py::ssize_t>(t.size()), py::ssize_t{2}});
            auto o = out.mutable_unchecked<2>();
            for (std::size_t i = 0; i < t.size(); ++i) {
              const Vector2 v = b.at(t[i]);
              o(static_cast<py::ssize_t>(i), 0) = v(0);
              o(static_cast<py::ssize_t>(i), 1) = v(1);
            }
            return out;
          },
          py::arg("tau"), "(b_C, b_S) at each tau: an (n, 2) array.");
  declare_fields(basis, {"lambda_", "rate", "hyperbolic"});
  m.def("oscillation_basis", py::overload_cast<const OscillatorParameters&>(&oscillation_basis),
        py::arg("params"), "The basis of equation (1) linearised about params.equilibrium (lambda = -xi).");

  auto scenario = py::class_<Scenario>(
      m, "Scenario", "Every disturbance of docs/theory.md 5.2 as a named key (the keys of `--set`).");
  scenario.def(py::init<>())
      .def_static("default", &default_scenario, "docs/theory.md 5.3, the default scenario.")
      .def_static("hard", &hard_scenario, "docs/theory.md 5.4, the hard, non-stationary scenario.")
      .def_static("steps", &steps_scenario,
                  "The default scenario with four +5\" steps of alpha_P (docs/tracking.md).")
      .def_static("survey", &survey_scenario,
                  "The element of the simulated survey line (docs/gravity.md, simulate_survey).")
      .def_static(
          "adverse", &adverse_scenario,
          "The hard scenario with a 40\" harmonic at w0 and AR(1) noise, 1200 s (docs/consistency.md).")
      .def_static(
          "load", [](const std::string& name_or_path) { return load_scenario(name_or_path); },
          py::arg("name_or_path"),
          "'default', 'hard' or a TOML file (`base = \"hard\"` starts from a built-in).")
      .def_static(
          "from_toml", [](const std::filesystem::path& path) { return load_scenario(path.string()); },
          py::arg("path"), "A TOML scenario file.")
      .def_static("from_toml_text", &parse_scenario_toml, py::arg("text"), py::arg("source") = "<string>",
                  "TOML text; `source` names it in messages.")
      .def_static("keys", &Scenario::keys, "The keys `set` accepts, in declaration order.")
      .def("validate", &Scenario::validate)
      .def("assumed_parameters", &Scenario::assumed_parameters)
      .def("true_parameters", &Scenario::true_parameters)
      .def("sample_count", &Scenario::sample_count)
      .def("set", &set_scenario_value, py::arg("key"), py::arg("value"),
           "Sets one key (a number, or the text `--set KEY=VALUE` takes).")
      .def("get", &scenario_value, py::arg("key"))
      .def("copy", [](const Scenario& s) { return s; })
      .def("__copy__", [](const Scenario& s) { return s; })
      .def(
          "__deepcopy__", [](const Scenario& s, const py::dict&) { return s; }, py::arg("memo"))
      .def(py::pickle(
          [](const Scenario& s) {
            py::dict d;
            for (const auto& key : Scenario::keys()) d[py::str(key)] = scenario_value(s, key);
            return d;
          },
          [](const py::dict& d) {
            Scenario s;
            for (const auto& [key, value] : d) set_scenario_value(s, py::str(key), value);
            return s;
          }));
  for (const auto& key : Scenario::keys()) {
    scenario.def_property(
        key.c_str(), [key](const Scenario& s) { return scenario_value(s, key); },
        [key](Scenario& s, const py::object& value) { set_scenario_value(s, key, value); });
  }
  py::tuple keys(Scenario::keys().size());
  for (std::size_t i = 0; i < Scenario::keys().size(); ++i) keys[i] = py::str(Scenario::keys()[i]);
  scenario.attr("_fields") = keys;

  m.def(
      "simulate",
      [](const Scenario& s, std::uint64_t seed) {
        SimulatedRecord r;
        {
          py::gil_scoped_release release;
          r = simulate(s, seed);
        }
        py::dict out;
        out["t"] = take_vector(std::move(r.t));
        out["alpha"] = take_vector(std::move(r.alpha));
        out["alpha_p_true"] = take_vector(std::move(r.alpha_p_true));
        out["alpha_zm_true"] = take_vector(std::move(r.alpha_zm_true));
        out["alpha_c_true"] = take_vector(std::move(r.alpha_c_true));
        out["alpha_s_true"] = take_vector(std::move(r.alpha_s_true));
        out["omega0_true"] = take_vector(std::move(r.omega0_true));
        out["xi_true"] = take_vector(std::move(r.xi_true));
        out["alpha_p_accel_true"] = take_vector(std::move(r.alpha_p_accel_true));
        out["noise_true"] = take_vector(std::move(r.noise_true));
        if (!r.accel_true.empty()) out["accel_true"] = take_vector(std::move(r.accel_true));
        return out;
      },
      py::arg("scenario"), py::arg("seed") = 1,
      "Simulates the scenario: a dict of numpy arrays with the columns of `accelid simulate` (t, alpha, then "
      "the "
      "truth: alpha_p_true, alpha_zm_true, alpha_c_true, alpha_s_true, omega0_true, xi_true, "
      "alpha_p_accel_true, "
      "noise_true; accel_true when the scenario has an accel_model), angles in scenario.units. Same seed, "
      "same record as the command line.");
}

}  // namespace accelid::python
