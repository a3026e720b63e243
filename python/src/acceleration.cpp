// python/src/acceleration.cpp: the acceleration model, calibration files and `accelid calibrate` from Python.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <optional>
#include <string>

#include "accelid/calibrate/calibration.hpp"
#include "accelid/formats/calibration_json.hpp"
#include "accelid/model/acceleration.hpp"
#include "bindings.hpp"

namespace accelid::python {
namespace {

py::dict position_dict(const PositionResult& p) {
  py::dict d;
  d["index"] = p.index + 1;
  d["first_line"] = p.first_line;
  d["last_line"] = p.last_line;
  d["t_start"] = p.t_start;
  d["t_end"] = p.t_end;
  d["samples"] = p.samples;
  d["known"] = p.known;
  d["alpha_p"] = p.alpha_p;
  d["alpha_p_std"] = p.alpha_p_std;
  d["status"] = std::string(to_string(p.status));
  d["fitted"] = p.fitted;
  d["residual"] = p.residual;
  d["normalised_residual"] = p.normalised_residual;
  d["flagged"] = p.flagged;
  return d;
}

}  // namespace

void bind_acceleration(py::module_& m) {
  py::class_<AccelerationModel>(
      m, "AccelerationModel",
      "alpha_P <-> acceleration (model/acceleration.hpp). linear: alpha_P - bias = "
      "scale_factor a + k2 a^2; pendulum: alpha_P - bias = scale_factor atan(a / g).")
      .def(py::init([](const std::string& model, double scale_factor, double bias, double k2, double g,
                       const std::string& units, const std::string& signal_units) {
             AccelerationModel a;
             a.kind = parse_accel_model(model, "model");
             a.scale_factor = scale_factor;
             a.bias = bias;
             a.k2 = k2;
             a.g = g;
             a.units = parse_accel_unit(units, "units");
             a.signal_units = parse_angle_unit(signal_units, "signal_units");
             a.validate();
             return a;
           }),
           py::arg("model") = "linear", py::arg("scale_factor") = kNaN, py::arg("bias") = 0.0,
           py::arg("k2") = 0.0, py::arg("g") = kStandardGravity, py::arg("units") = "m/s2",
           py::arg("signal_units") = "arcsec",
           "As `estimate --accel-model M --accel-scale K --accel-bias B --accel-k2 K2 --accel-g G "
           "--accel-units U "
           "--units S` (pendulum: scale_factor NaN = nominal).")
      .def_property_readonly("model",
                             [](const AccelerationModel& a) { return std::string(to_string(a.kind)); })
      .def_readonly("scale_factor", &AccelerationModel::scale_factor)
      .def_readonly("bias", &AccelerationModel::bias)
      .def_readonly("k2", &AccelerationModel::k2)
      .def_readonly("g", &AccelerationModel::g)
      .def_property_readonly("units",
                             [](const AccelerationModel& a) { return std::string(to_string(a.units)); })
      .def_property_readonly(
          "signal_units", [](const AccelerationModel& a) { return std::string(to_string(a.signal_units)); })
      .def_property_readonly(
          "covariance", [](const AccelerationModel& a) { return Matrix3(a.covariance); },
          "Covariance of (bias, scale_factor, k2) from the calibration (zero if none).")
      .def("angle", &AccelerationModel::angle, py::arg("accel"), "a -> alpha_P (the exact forward map).")
      .def("acceleration", &AccelerationModel::acceleration, py::arg("alpha_p"),
           "alpha_P -> a; ValueError outside the model's range (pendulum: |alpha_P - bias| >= 90 deg).")
      .def(
          "convert",
          [](const AccelerationModel& a, const InputArray& alpha_p, const InputArray& alpha_p_std) {
            const auto p = samples_of(alpha_p, "alpha_p");
            const auto s = samples_of(alpha_p_std, "alpha_p_std");
            if (p.size() != s.size()) throw py::value_error("alpha_p and alpha_p_std differ in length");
            py::array_t<double> accel(static_cast<py::ssize_t>(p.size())),
                std(static_cast<py::ssize_t>(p.size()));
            double* out_a = accel.mutable_data();
            double* out_s = std.mutable_data();
            {
              py::gil_scoped_release release;
              for (std::size_t i = 0; i < p.size(); ++i) {
                const AccelEstimate e = a.convert(p[i], s[i]);
                out_a[i] = e.accel;
                out_s[i] = e.accel_std;
              }
            }
            py::dict d;
            d["accel"] = accel;
            d["accel_std"] = std;
            return d;
          },
          py::arg("alpha_p"), py::arg("alpha_p_std"),
          "The `accel, accel_std` columns of `estimate --accel...` from an estimator's alpha_p, alpha_p_std "
          "(NaN outside the range).");

  m.def(
      "load_calibration",
      [](const std::filesystem::path& path, const std::optional<std::string>& units,
         const std::optional<std::string>& signal_units) {
        CalibrationExpectation e;
        if (units) e.units = parse_accel_unit(*units, "units");
        if (signal_units) e.signal_units = parse_angle_unit(*signal_units, "signal_units");
        return load_calibration_json(path, e);
      },
      py::arg("path"), py::arg("units") = py::none(), py::arg("signal_units") = py::none(),
      "Reads a file of `accelid calibrate` (as `estimate --accel`): CalibrationFileError naming the field.");

  m.def(
      "calibrate",
      [](const InputArray& t, const InputArray& alpha, const InputArray& known, double omega0, double xi,
         const std::string& method, std::optional<double> dt, std::optional<double> sigma, double settle,
         double min_periods, const std::string& model, const std::string& units, double g, bool second_order,
         double false_alarm, const std::string& equilibrium, const std::string& signal_units,
         const std::string& source, std::size_t first_line) {
        const auto ts = samples_of(t, "t"), as = samples_of(alpha, "alpha"), ks = samples_of(known, "known");
        if (ts.size() != as.size() || ts.size() != ks.size())
          throw py::value_error("t, alpha, known differ in length");
        CalibrationOptions o;
        o.method = parse_calibration_method(method, "method");
        o.omega0 = omega0;
        o.xi = xi;
        o.dt = dt.value_or(kNaN);
        o.sigma = sigma.value_or(kNaN);
        o.settle = settle;
        o.min_periods = min_periods;
        o.model = parse_accel_model(model, "model");
        o.units = parse_accel_unit(units, "units");
        o.g = g;
        o.second_order = second_order;
        o.false_alarm = false_alarm;
        o.equilibrium = parse_equilibrium(equilibrium, "equilibrium");
        o.signal_units = parse_angle_unit(signal_units, "signal_units");
        std::vector<CalibrationSample> rows(ts.size());
        for (std::size_t i = 0; i < ts.size(); ++i) rows[i] = {ts[i], as[i], ks[i], first_line + i};
        CalibrationResult r;
        {
          py::gil_scoped_release release;
          r = accelid::calibrate(rows, o);
        }
        py::dict d;
        d["model"] = r.model;
        d["status"] = r.status;
        d["chi2"] = r.chi2;
        d["dof"] = r.dof;
        d["p_value"] = r.p_value;
        d["chi2_threshold"] = r.chi2_threshold;
        d["flag_threshold"] = r.flag_threshold;
        py::list positions;
        for (const auto& p : r.positions) positions.append(position_dict(p));
        d["positions"] = positions;
        d["json"] = calibration_to_json(r, o, source);
        return d;
      },
      py::arg("t"), py::arg("alpha"), py::arg("known"), py::kw_only(), py::arg("omega0"), py::arg("xi"),
      py::arg("method") = "kalman", py::arg("dt") = py::none(), py::arg("sigma") = py::none(),
      py::arg("settle") = 0.0, py::arg("min_periods") = 1.0, py::arg("model") = "linear",
      py::arg("units") = "m/s2", py::arg("g") = kStandardGravity, py::arg("second_order") = false,
      py::arg("false_alarm") = 0.01, py::arg("equilibrium") = "stable", py::arg("signal_units") = "arcsec",
      py::arg("source") = "", py::arg("first_line") = 1,
      "`accelid calibrate` on arrays: a dict with the fitted `model` (AccelerationModel), `status`, `chi2`, "
      "`dof`, "
      "`p_value`, the `positions` table and `json` (the file's text; with source=the CSV's path and "
      "first_line=2 "
      "it is the CLI's file byte for byte). CalibrationError for bad data.");
}

}  // namespace accelid::python
