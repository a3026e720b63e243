// python/src/coefficients.cpp: the constant LS coefficients, their analysis (lsq_analysis.hpp) and the
// Cramer-Rao bounds of the evaluation (evaluate/crlb.hpp).
#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <complex>
#include <string>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "accelid/evaluate/crlb.hpp"
#include "bindings.hpp"

namespace accelid::python {
namespace {

LsqOutput parse_output(const std::string& text) {
  if (text == "alpha_p") return LsqOutput::kAlphaP;
  if (text == "alpha_c") return LsqOutput::kAlphaC;
  if (text == "alpha_s") return LsqOutput::kAlphaS;
  throw py::value_error("output = '" + text + "': use alpha_p, alpha_c or alpha_s");
}

using ComplexArray = py::array_t<std::complex<double>, py::array::c_style | py::array::forcecast>;

/// `f` at every element of a 1-D array, into a new array of the same length.
template <typename In, typename Out, typename F>
py::array_t<Out> map_1d(const py::array_t<In, py::array::c_style | py::array::forcecast>& in,
                        const char* what, F f) {
  if (in.ndim() != 1) throw py::value_error(std::string(what) + ": expected a 1-D array");
  const auto n = in.shape(0);
  py::array_t<Out> out(n);
  const In* src = in.data();
  Out* dst = out.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) dst[i] = f(src[i]);
  return out;
}

}  // namespace

void bind_coefficients(py::module_& m) {
  py::class_<LsqCoefficients>(m, "LsqCoefficients",
                              "L = (H^T H)^{-1} H^T of a window (lsq_coefficients.hpp).")
      .def_property_readonly(
          "rows", [](const LsqCoefficients& c) { return Eigen::MatrixXd(c.rows); },
          "3 x K: l_P, l_C, l_S (column K-1 multiplies the newest sample)")
      .def_readonly("rank", &LsqCoefficients::rank)
      .def_readonly("condition", &LsqCoefficients::condition)
      .def_property_readonly("full_rank", &LsqCoefficients::full_rank)
      .def_property_readonly("window", &LsqCoefficients::window)
      .def("noise_gain", &LsqCoefficients::noise_gain, "||l_P||; times sigma it is the CRLB of the window")
      .def("unit_covariance", &LsqCoefficients::unit_covariance, "(H^T H)^{-1} for unit white noise");

  m.def(
       "lsq_coefficients",
       [](const OscillatorParameters& p, int window, double rank_tolerance) {
         return lsq_coefficients(p, window, rank_tolerance);
       },
       py::arg("params"), py::arg("window"), py::arg("rank_tolerance") = kDefaultRankTolerance,
       "The paper's constant coefficients for a window of `window` samples.")
      .def(
          "lsq_coefficients",
          [](const OscillationBasis& b, double dt, int window, double rank_tolerance) {
            return lsq_coefficients(b, dt, window, rank_tolerance);
          },
          py::arg("basis"), py::arg("dt"), py::arg("window"),
          py::arg("rank_tolerance") = kDefaultRankTolerance)
      .def(
          "lsq_design_matrix",
          [](const OscillatorParameters& p, int window) {
            return lsq_design_matrix(oscillation_basis(p), p.dt, window);
          },
          py::arg("params"), py::arg("window"),
          "H (K x 3) = [1, b_C(tau_j), b_S(tau_j)], tau_j = (j - K + 1) dt.")
      .def("lsq_design_matrix", &lsq_design_matrix, py::arg("basis"), py::arg("dt"), py::arg("window"))
      .def("lsq_crlb", &lsq_crlb, py::arg("coefficients"), py::arg("sigma"), "sigma ||l_P||")
      .def("lsq_inflation", &lsq_inflation, py::arg("coefficients"), "sqrt(K) ||l_P|| (>= 1)")
      .def(
          "lsq_response",
          [](const LsqCoefficients& c, double dt, const ComplexArray& s, const std::string& output) {
            const LsqOutput which = parse_output(output);
            return map_1d<std::complex<double>, std::complex<double>>(
                s, "s", [&](std::complex<double> v) { return lsq_response(c, dt, v, which); });
          },
          py::arg("coefficients"), py::arg("dt"), py::arg("s"), py::arg("output") = "alpha_p",
          "Transfer function sum_j l_j e^{s tau_j} at each complex rate s (1/s).")
      .def(
          "lsq_frequency_response",
          [](const LsqCoefficients& c, double dt, const InputArray& omega, const std::string& output) {
            const LsqOutput which = parse_output(output);
            return map_1d<double, std::complex<double>>(
                omega, "omega", [&](double w) { return lsq_frequency_response(c, dt, w, which); });
          },
          py::arg("coefficients"), py::arg("dt"), py::arg("omega"), py::arg("output") = "alpha_p",
          "H(i W) at each angular frequency W (rad/s): docs/theory.md 3.4's H_P(W).")
      .def("lsq_window_periods", &lsq_window_periods, py::arg("params"), py::arg("window"))
      .def("lsq_window_shorter_than_period", &lsq_window_shorter_than_period, py::arg("params"),
           py::arg("window"))
      .def("lsq_window_from_seconds", &lsq_window_from_seconds, py::arg("params"), py::arg("seconds"))
      .def("lsq_window_from_periods", &lsq_window_from_periods, py::arg("params"), py::arg("periods"))
      .def("basis_shift", &basis_shift, py::arg("basis"), py::arg("d"), "M(d) with b(tau + d) = M(d) b(tau)")
      .def("amplitudes_at_window_start", &amplitudes_at_window_start, py::arg("basis"), py::arg("dt"),
           py::arg("window"), py::arg("current"))
      .def(
          "amplitudes_at_absolute_origin",
          [](const OscillationBasis& b, const InputArray& t_now, const InputArray& alpha_c,
             const InputArray& alpha_s) {
            const auto t = samples_of(t_now, "t_now");
            const auto c = samples_of(alpha_c, "alpha_c");
            const auto s = samples_of(alpha_s, "alpha_s");
            if (c.size() != t.size() || s.size() != t.size())
              throw py::value_error("t_now, alpha_c, alpha_s: the arrays must have the same length");
            py::array_t<double> out_c(static_cast<py::ssize_t>(t.size())),
                out_s(static_cast<py::ssize_t>(t.size()));
            double* oc = out_c.mutable_data();
            double* os = out_s.mutable_data();
            for (std::size_t i = 0; i < t.size(); ++i) {
              const Vector2 a = amplitudes_at_absolute_origin(b, t[i], Vector2(c[i], s[i]));
              oc[i] = a(0);
              os[i] = a(1);
            }
            return py::make_tuple(out_c, out_s);
          },
          py::arg("basis"), py::arg("t_now"), py::arg("alpha_c"), py::arg("alpha_s"),
          "Current-time amplitudes at times t_now -> amplitudes referred to t = 0 (the paper's eq. (2); the "
          "alpha_c_abs, alpha_s_abs columns of `accelid estimate --method lsq`).")
      .def(
          "summarise_lsq_window",
          [](const OscillatorParameters& p, const LsqCoefficients& c) {
            const LsqWindowSummary s = summarise_lsq_window(p, c);
            py::dict d;
            d["window"] = s.window;
            d["seconds"] = s.seconds;
            d["periods"] = s.periods;
            d["shorter_than_period"] = s.shorter_than_period;
            d["rank"] = s.rank;
            d["condition"] = s.condition;
            d["noise_gain"] = s.noise_gain;
            d["inflation"] = s.inflation;
            d["sum_l_p"] = s.sum_l_p;
            return d;
          },
          py::arg("params"), py::arg("coefficients"),
          "What `accelid coefficients --table summary` prints, as a dict.");

  py::class_<CramerRaoBounds>(m, "CramerRaoBounds",
                              "The bounds of alpha_P for a reference window (evaluate/crlb.hpp).")
      .def_readonly("window", &CramerRaoBounds::window)
      .def_readonly("periods", &CramerRaoBounds::periods)
      .def_readonly("sigma", &CramerRaoBounds::sigma)
      .def_readonly("known", &CramerRaoBounds::known)
      .def_readonly("unknown", &CramerRaoBounds::unknown)
      .def_property_readonly("inflation", &CramerRaoBounds::inflation);
  m.def(
       "cramer_rao_bounds",
       [](const Scenario& s, double window_periods) { return cramer_rao_bounds(s, window_periods); },
       py::arg("scenario"), py::arg("window_periods") = 2.0,
       "CRLB of alpha_P with w0, xi known and unknown, for `window_periods` true periods of the scenario.")
      .def("damped_sinusoid_jacobian", &damped_sinusoid_jacobian, py::arg("basis"), py::arg("dt"),
           py::arg("window"), py::arg("alpha_c"), py::arg("alpha_s"), "The K x 5 Jacobian J of crlb.hpp.")
      .def("crlb_first_parameter", &crlb_first_parameter, py::arg("jacobian"), py::arg("sigma"),
           "sigma sqrt([(J^T J)^{-1}]_11) by pivoted QR (NaN when rank-deficient).");
}

}  // namespace accelid::python
