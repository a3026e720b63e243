// python/src/module.cpp: the `accelid._core` extension module, its exceptions and the shared helpers.
//
// Exceptions keep the C++ message. std::invalid_argument (every bad parameter, named in the message) is
// ValueError, pybind11's default translation; other std::runtime_error is RuntimeError. The file errors get
// their own classes, both subclasses of accelid.Error (itself a RuntimeError), so a caller can tell a bad
// input file from a bug:
//     accelid.CsvError          "<source>:<line>[:<column>]: <problem>"   (io/csv_reader.hpp)
//     accelid.WeightsFileError  "<file>: field '<path>': <problem>"        (formats/weights_json.hpp)
#include <pybind11/pybind11.h>

#include <string>

#include "accelid/formats/scenario_toml.hpp"
#include "accelid/calibrate/calibration.hpp"
#include "accelid/formats/calibration_json.hpp"
#include "accelid/io/csv_reader.hpp"
#include "accelid/formats/weights_json.hpp"
#include "accelid/simulate/scenario.hpp"
#include "bindings.hpp"

namespace accelid::python {

void refuse_complex(py::handle src) {
  if (PyComplex_Check(src.ptr()) || py::module_::import("numpy").attr("iscomplexobj")(src).cast<bool>()) {
    throw py::type_error("complex values are not samples: give the real angle (e.g. x.real), float64");
  }
}

std::span<const double> samples_of(const InputArray& array, const char* what) {
  if (array.ndim() != 1) {
    std::string shape;
    for (py::ssize_t d = 0; d < array.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(array.shape(d));
    throw py::value_error(std::string(what) + ": expected a 1-D array of samples, got shape (" + shape + ")");
  }
  return {array.data(), static_cast<std::size_t>(array.shape(0))};
}

namespace {
double* column(std::vector<std::pair<const char*, py::array>>& arrays, const char* name, std::size_t size) {
  py::array_t<double> a(static_cast<py::ssize_t>(size));
  double* data = a.mutable_data();
  arrays.emplace_back(name, std::move(a));
  return data;
}
}  // namespace

EstimateColumns::EstimateColumns(std::size_t size, bool adaptive) : adaptive_(adaptive) {
  alpha_p_ = column(arrays_, "alpha_p", size);
  alpha_c_ = column(arrays_, "alpha_c", size);
  alpha_s_ = column(arrays_, "alpha_s", size);
  alpha_p_std_ = column(arrays_, "alpha_p_std", size);
  nis_ = column(arrays_, "nis", size);
  if (adaptive_) {
    omega0_ = column(arrays_, "omega0", size);
    omega0_std_ = column(arrays_, "omega0_std", size);
    xi_ = column(arrays_, "xi", size);
    xi_std_ = column(arrays_, "xi_std", size);
  }
  py::array_t<std::uint8_t> status(static_cast<py::ssize_t>(size));
  status_ = status.mutable_data();
  arrays_.emplace_back("status", std::move(status));
}

py::dict EstimateColumns::to_dict() const {
  py::dict out;
  for (const auto& [name, array] : arrays_) out[name] = array;
  return out;
}

py::dict estimates_to_dict(const std::vector<Estimate>& estimates, bool adaptive) {
  EstimateColumns columns(estimates.size(), adaptive);
  for (std::size_t i = 0; i < estimates.size(); ++i) columns.set(i, estimates[i]);
  return columns.to_dict();
}

void set_fields(py::object& target, const py::kwargs& fields) {
  const py::tuple names = target.attr("_fields");
  for (const auto& [key, value] : fields) {
    const std::string name = py::str(key);
    bool known = false;
    for (const auto& n : names) known = known || py::str(n).cast<std::string>() == name;
    if (!known) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + py::str(n).cast<std::string>();
      const std::string type = py::str(target.get_type().attr("__name__"));
      throw py::type_error(type + ": unknown field '" + name + "'; fields: " + list);
    }
    py::setattr(target, key, value);
  }
}

}  // namespace accelid::python

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  using namespace accelid::python;
  m.doc() = "accelid: alpha_P, alpha_C, alpha_S of an oscillating sensitive element (C++ core)";
  m.attr("__version__") = ACCELID_VERSION;

  static py::handle error = PyErr_NewExceptionWithDoc(
      "accelid.Error", "A bad input file (CsvError, WeightsFileError); the message names the file and place.",
      PyExc_RuntimeError, nullptr);
  m.attr("Error") = error;
  py::register_exception<accelid::CsvError>(m, "CsvError", error.ptr());
  py::register_exception<accelid::WeightsFileError>(m, "WeightsFileError", error.ptr());
  py::register_exception<accelid::CalibrationFileError>(m, "CalibrationFileError", error.ptr());
  py::register_exception<accelid::CalibrationError>(m, "CalibrationError", error.ptr());
  py::register_exception<accelid::ScenarioFileError>(m, "ScenarioFileError", error.ptr());

  bind_model_and_simulator(m);
  bind_coefficients(m);
  bind_estimators(m);
  bind_io(m);
  bind_evaluation(m);
  bind_acceleration(m);
  bind_gravity(m);
  bind_pipeline(m);
}
