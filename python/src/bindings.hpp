// python/src/bindings.hpp: what the binding files of the `accelid._core` extension share.
//
// One bind_* function per area (model and simulator, estimators, coefficients and CRLB, io and weights,
// evaluation); module.cpp calls them in dependency order (a type must be registered before a signature that
// mentions it is shown in a docstring).
//
// Conventions of the Python API (docs/python.md):
//   * enumerations are plain strings with the C++ parsers' words ("ode", "series:6", "recompute", ...), so a
//     bad word raises ValueError with the C++ message naming the field;
//   * every Options class can be built from keyword arguments with the C++ field names and lists them in
//     `_fields`; estimators take `options=None, **fields` the same way;
//   * vectorised runs write into numpy arrays allocated once, with the GIL released, and numpy arrays made
//     from C++ vectors take the vector over (no copy).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "accelid/estimate/registry.hpp"
#include "accelid/types.hpp"

namespace accelid::python {

namespace py = pybind11;

/// A 1-D float64 input, converted (copied) by numpy only when it is not already C-contiguous float64. A
/// complex input is refused (TypeError): numpy's cast would drop the imaginary part with only a warning.
struct InputArray : py::array_t<double, py::array::c_style | py::array::forcecast> {
  using py::array_t<double, py::array::c_style | py::array::forcecast>::array_t;
};

/// Throws TypeError if `src` holds complex numbers (an array, a complex scalar, or a sequence of them).
void refuse_complex(py::handle src);

/// Takes the vector over as the numpy array's buffer (freed when the array is).
template <typename T>
py::array_t<T> take_vector(std::vector<T>&& values) {
  auto* owned = new std::vector<T>(std::move(values));
  py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(static_cast<py::ssize_t>(owned->size()), owned->data(), owner);
}

/// The samples of a 1-D input; throws ValueError naming `what` for any other shape.
std::span<const double> samples_of(const InputArray& array, const char* what);

/// Output columns of a vectorised run, one numpy array per Estimate field, allocated once. `adaptive` adds
/// omega0, omega0_std, xi, xi_std (the columns `accelid estimate --method adaptive` writes).
class EstimateColumns {
 public:
  EstimateColumns(std::size_t size, bool adaptive);
  /// Writes sample i (no Python call: safe with the GIL released).
  void set(std::size_t i, const Estimate& e) noexcept {
    alpha_p_[i] = e.alpha_p;
    alpha_c_[i] = e.alpha_c;
    alpha_s_[i] = e.alpha_s;
    alpha_p_std_[i] = e.alpha_p_std;
    nis_[i] = e.nis;
    status_[i] = static_cast<std::uint8_t>(e.status);
    if (adaptive_) {
      omega0_[i] = e.omega0;
      omega0_std_[i] = e.omega0_std;
      xi_[i] = e.xi;
      xi_std_[i] = e.xi_std;
    }
  }
  /// {"alpha_p": ..., ..., "status": uint8 codes of accelid.Status}.
  py::dict to_dict() const;

 private:
  bool adaptive_;
  std::vector<std::pair<const char*, py::array>> arrays_;
  double* alpha_p_ = nullptr;
  double* alpha_c_ = nullptr;
  double* alpha_s_ = nullptr;
  double* alpha_p_std_ = nullptr;
  double* nis_ = nullptr;
  double* omega0_ = nullptr;
  double* omega0_std_ = nullptr;
  double* xi_ = nullptr;
  double* xi_std_ = nullptr;
  std::uint8_t* status_ = nullptr;
};

/// Estimates as columns (e.g. a smoother's result), copied into fresh arrays.
py::dict estimates_to_dict(const std::vector<Estimate>& estimates, bool adaptive);

/// Sets keyword arguments as attributes of a copy of `value` (a bound Options class listing its fields in
/// `_fields`) and returns the copy. An unknown name raises TypeError listing the fields; a bad value raises
/// what the attribute's setter raises (ValueError naming the field for enumeration words).
template <typename Options>
Options with_fields(const Options& value, const py::kwargs& fields);
/// `options` (None: the C++ defaults) with `fields` applied.
template <typename Options>
Options options_from(const py::object& options, const py::kwargs& fields) {
  const Options base = options.is_none() ? Options{} : options.cast<Options>();
  return fields.empty() ? base : with_fields(base, fields);
}

/// Applies `fields` to the Python object `target` (see with_fields).
void set_fields(py::object& target, const py::kwargs& fields);

template <typename Options>
Options with_fields(const Options& value, const py::kwargs& fields) {
  py::object copy = py::cast(value, py::return_value_policy::copy);
  set_fields(copy, fields);
  return copy.cast<Options>();
}

/// Adds `_fields` (a tuple of names) to a bound class; __repr__ and to_dict() are built on it in Python.
template <typename Class>
void declare_fields(Class& cls, std::initializer_list<const char*> names) {
  py::tuple tuple(names.size());
  std::size_t i = 0;
  for (const char* name : names) tuple[i++] = py::str(name);
  cls.attr("_fields") = tuple;
}

/// The settings with `options` as the Options of `method` (None: every method's defaults).
inline EstimatorSettings settings_from(Method method, const py::object& options) {
  if (options.is_none()) return {};
  return settings_with(method, [&](auto type) { return options.cast<typename decltype(type)::type>(); });
}

void bind_model_and_simulator(py::module_& m);
void bind_estimators(py::module_& m);
void bind_coefficients(py::module_& m);
void bind_io(py::module_& m);
void bind_evaluation(py::module_& m);
void bind_acceleration(py::module_& m);
void bind_gravity(py::module_& m);
void bind_pipeline(py::module_& m);

}  // namespace accelid::python

namespace pybind11::detail {
template <>
struct type_caster<accelid::python::InputArray> {
  using Base = pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>;
  PYBIND11_TYPE_CASTER(accelid::python::InputArray, const_name("numpy.ndarray[numpy.float64]"));
  bool load(handle src, bool convert) {
    if (!convert && !Base::check_(src)) return false;
    accelid::python::refuse_complex(src);
    auto converted = Base::ensure(src);
    if (!converted) return false;
    value = reinterpret_steal<accelid::python::InputArray>(converted.release());
    return true;
  }
  static handle cast(const accelid::python::InputArray& src, return_value_policy, handle) {
    return src.inc_ref();
  }
};
}  // namespace pybind11::detail
