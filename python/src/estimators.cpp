// python/src/estimators.cpp: KalmanFilter, SlidingLsq, Adaline, AdaptiveEkf, AdaptiveSmoother and the run-time
// Estimator interface, each with step(sample) for streaming and run(array) for a whole record.
//
// run() allocates the output columns once (EstimateColumns), releases the GIL and calls the same step() the
// command line calls, so a record gives the same numbers as `accelid estimate` on the same samples. Every
// estimator keeps its state between calls: run(a) then run(b) is the same as run(concatenate(a, b)).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/adaptive/adaptive_smoother.hpp"
#include "accelid/estimate/estimator.hpp"
#include "accelid/estimate/option_tables.hpp"
#include "accelid/estimate/window_fit/window_fit.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/estimate/registry.hpp"
#include "accelid/io/sample_clock.hpp"
#include "bindings.hpp"

namespace accelid::python {
namespace {

/// step(), run() and reset() of a concrete estimator (anything with Estimate step(double) and reset()).
template <typename T, typename Class>
void def_streaming(Class& cls, bool adaptive_columns) {
  cls.def(
         "step", [](T& e, double alpha) { return e.step(alpha); }, py::arg("alpha"),
         "Consumes one sample (signal units; NaN = gap), dt after the previous one; returns its Estimate.")
      .def(
          "run",
          [adaptive_columns](T& e, const InputArray& alpha) {
            const std::span<const double> samples = samples_of(alpha, "alpha");
            EstimateColumns out(samples.size(), adaptive_columns);
            {
              py::gil_scoped_release release;
              for (std::size_t i = 0; i < samples.size(); ++i) out.set(i, e.step(samples[i]));
            }
            return out.to_dict();
          },
          py::arg("alpha"),
          "step() over every sample of a 1-D array (NaN = gap): a dict of numpy arrays alpha_p, alpha_c, "
          "alpha_s, "
          "alpha_p_std, nis, [omega0, omega0_std, xi, xi_std,] status (uint8 codes of accelid.Status).")
      .def(
          "reset", [](T& e) { e.reset(); }, "Back to the state right after construction.");
}

template <typename Options, typename Class>
void def_kwargs_init(Class& cls) {
  cls.def(py::init([](const py::kwargs& fields) { return with_fields(Options{}, fields); }),
          "Defaults of the C++ Options, with any field given as a keyword.");
}

/// One read-write property per row of an option table (option_table.hpp), a word row's (an enum's) as its
/// string, and `_fields`: the names of `before`, the rows but the last `tail`, `after` (the nested structs,
/// the weights file's nominal parameters), then the last `tail` rows.
template <typename Options, typename Class>
void def_option_rows(Class& cls, std::span<const OptionRow<Options>> rows,
                     std::initializer_list<const char*> before = {},
                     std::initializer_list<const char*> after = {}, std::size_t tail = 0) {
  for (const auto& row : rows) {
    // The names and docs are string literals (static storage, NUL-terminated).
    switch (row.kind()) {
      case OptionKind::kWord:
        cls.def_property(
            row.name.data(), [row](const Options& o) { return row.text(o); },
            [row](Options& o, const std::string& w) { row.set(o, std::string_view(w)); }, row.doc.data());
        break;
      case OptionKind::kReal: cls.def_readwrite(row.name.data(), row.real, row.doc.data()); break;
      case OptionKind::kInteger: cls.def_readwrite(row.name.data(), row.integer, row.doc.data()); break;
      case OptionKind::kBool: cls.def_readwrite(row.name.data(), row.boolean, row.doc.data()); break;
      case OptionKind::kCount: cls.def_readwrite(row.name.data(), row.count, row.doc.data()); break;
      case OptionKind::kSeed: cls.def_readwrite(row.name.data(), row.seed, row.doc.data()); break;
    }
  }
  py::tuple names(before.size() + rows.size() + after.size());
  std::size_t i = 0;
  for (const char* name : before) names[i++] = py::str(name);
  for (const auto& row : rows.first(rows.size() - tail)) names[i++] = py::str(std::string(row.name));
  for (const char* name : after) names[i++] = py::str(name);
  for (const auto& row : rows.last(tail)) names[i++] = py::str(std::string(row.name));
  cls.attr("_fields") = names;
}

/// The sampling intervals of a timed run: h[i] = timed_interval(t[i] - t[i-1], 0, dt) (NaN: the nominal step;
/// always for i = 0), as `accelid estimate` gives them; ValueError unless t has alpha's length and increases.
std::vector<double> timed_intervals(std::span<const double> alpha, const InputArray& t_array, double dt) {
  const std::span<const double> t = samples_of(t_array, "t");
  if (t.size() != alpha.size()) {
    throw py::value_error("t: " + std::to_string(t.size()) + " time stamps for " +
                          std::to_string(alpha.size()) + " samples (one per sample)");
  }
  std::vector<double> h(t.size(), kNaN);
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double step = t[i] - t[i - 1];
    if (!(step > 0.0 && std::isfinite(step))) {
      throw py::value_error("t: time must be finite and increase (t[" + std::to_string(i) + "] - t[" +
                            std::to_string(i - 1) + "] = " + std::to_string(step) + ")");
    }
    h[i] = timed_interval(step, 0, dt);
  }
  return h;
}

/// step(alpha, dt) and run(alpha, t) for an estimator with a timed step, run through `step`.
template <typename T, typename Class, typename Step, typename Nominal>
void def_timed(Class& cls, bool adaptive_columns, Step step, Nominal nominal, const char* nominal_note) {
  cls.def(
         "step",
         [step](T& e, double alpha, double dt) {
           if (!(dt > 0.0 && std::isfinite(dt))) throw py::value_error("dt: must be finite and > 0 s");
           return step(e, alpha, dt);
         },
         py::arg("alpha"), py::arg("dt"), nominal_note)
      .def(
          "run",
          [adaptive_columns, step, nominal](T& e, const InputArray& alpha, const InputArray& t,
                                            std::optional<double> dt) {
            const std::span<const double> samples = samples_of(alpha, "alpha");
            const std::vector<double> h = timed_intervals(samples, t, dt ? *dt : nominal(e));
            EstimateColumns out(samples.size(), adaptive_columns);
            {
              py::gil_scoped_release release;
              for (std::size_t i = 0; i < samples.size(); ++i) out.set(i, step(e, samples[i], h[i]));
            }
            return out.to_dict();
          },
          py::arg("alpha"), py::arg("t"), py::arg("dt") = py::none(),
          "run() at the actual sample times t (s, increasing; the first sample follows the previous call's "
          "last "
          "one by the nominal dt), as `accelid estimate` with its default --sample-times actual: each step "
          "t[i] - t[i-1] that differs from the nominal dt (default: the estimator's parameters.dt) by more "
          "than 1e-9 of it is a timed step.");
}

void bind_kalman(py::module_& m) {
  auto options = py::class_<KalmanFilterOptions>(
      m, "KalmanFilterOptions",
      "KalmanFilter::Options (kalman_filter.hpp); NaN = the docs/theory.md 4.2 default.");
  def_kwargs_init<KalmanFilterOptions>(options);
  options.def("resolved", &KalmanFilterOptions::resolved, py::arg("params"));
  def_option_rows<KalmanFilterOptions>(options, kKalmanOptionRows);

  auto kalman = py::class_<KalmanFilter>(m, "KalmanFilter", "The paper's Kalman filter, eqs. (3)-(18).");
  kalman.attr("Options") = options;
  kalman.attr("name") = "kalman";
  kalman.def(py::init([](const OscillatorParameters& p, const py::object& o, const py::kwargs& fields) {
               return KalmanFilter(p, options_from<KalmanFilterOptions>(o, fields));
             }),
             py::arg("params"), py::arg("options") = py::none());
  def_streaming<KalmanFilter>(kalman, false);
  def_timed<KalmanFilter>(
      kalman, false,
      [](KalmanFilter& e, double alpha, double h) {
        return std::isnan(h) ? e.step(alpha) : e.step(alpha, h);
      },
      [](const KalmanFilter& e) { return e.parameters().dt; },
      "Consumes one sample taken dt s after the previous one (jittered time stamps): Phi(dt), Q(dt) for this "
      "step (kalman_filter.hpp, docs/time-stamps.md).");
  kalman.def("current_estimate", &KalmanFilter::current_estimate)
      .def_property_readonly("state", &KalmanFilter::state)
      .def_property_readonly("covariance", &KalmanFilter::covariance)
      .def_property_readonly("transition", &KalmanFilter::transition)
      .def_property_readonly("process_noise", &KalmanFilter::process_noise)
      .def_property_readonly("measurement", &KalmanFilter::measurement)
      .def_property_readonly("basis", [](const KalmanFilter& e) { return e.basis(); })
      .def_property_readonly("options", [](const KalmanFilter& e) { return e.options(); })
      .def_property_readonly("parameters", [](const KalmanFilter& e) { return e.parameters(); })
      .def_property_readonly("initialised", &KalmanFilter::initialised)
      .def_property_readonly("sample_count", &KalmanFilter::sample_count);
}

void bind_sliding_lsq(py::module_& m) {
  auto options =
      py::class_<SlidingLsqOptions>(m, "SlidingLsqOptions", "SlidingLsq::Options (sliding_lsq.hpp).");
  def_kwargs_init<SlidingLsqOptions>(options);
  def_option_rows<SlidingLsqOptions>(options, kSlidingLsqOptionRows);

  auto lsq = py::class_<SlidingLsq>(m, "SlidingLsq",
                                    "Least squares with constant coefficients over a sliding window.");
  lsq.attr("Options") = options;
  lsq.attr("name") = "lsq";
  lsq.def(py::init([](const OscillatorParameters& p, const py::object& o, const py::kwargs& fields) {
            return SlidingLsq(p, options_from<SlidingLsqOptions>(o, fields));
          }),
          py::arg("params"), py::arg("options") = py::none());
  def_streaming<SlidingLsq>(lsq, false);
  lsq.def_property_readonly("options", [](const SlidingLsq& e) { return e.options(); })
      .def_property_readonly("parameters", [](const SlidingLsq& e) { return e.parameters(); })
      .def_property_readonly("coefficients", [](const SlidingLsq& e) { return e.coefficients(); })
      .def_property_readonly("window", &SlidingLsq::window)
      .def_property_readonly("rank", &SlidingLsq::rank)
      .def_property_readonly("shorter_than_period", &SlidingLsq::shorter_than_period)
      .def_property_readonly("reanchor_period", &SlidingLsq::reanchor_period)
      .def_property_readonly("crlb", &SlidingLsq::crlb)
      .def_property_readonly("gaps_in_window", &SlidingLsq::gaps_in_window);
}

void bind_adaline(py::module_& m) {
  auto options = py::class_<Adaline::Options>(m, "AdalineOptions", "Adaline::Options (adaline.hpp).");
  def_kwargs_init<Adaline::Options>(options);
  options.def_readwrite("nominal", &Adaline::Options::nominal).def("validate", &Adaline::Options::validate);
  def_option_rows<Adaline::Options>(options, kAdalineOptionRows, {"nominal"});

  auto adaline = py::class_<Adaline>(m, "Adaline",
                                     "The ADALINE: a delay line and three linear neurons, eqs. (19)-(21).");
  adaline.attr("Options") = options;
  adaline.attr("name") = "adaline";
  adaline.def(py::init([](const py::object& o, const std::optional<AdalineWeights>& weights,
                          const py::kwargs& fields) {
                Adaline::Options resolved = options_from<Adaline::Options>(o, fields);
                // No window given: the weights' K, else what `accelid train` uses, 2 periods of the nominal
                // element (lsq_window_from_periods), not the C++ default that suits only w0 = 0.1, dt = 0.1.
                if (o.is_none() && !fields.contains("window")) {
                  if (weights) {
                    resolved.window = static_cast<int>(weights->cols());
                  } else if (resolved.nominal.equilibrium == Equilibrium::kStable) {
                    resolved.window = lsq_window_from_periods(resolved.nominal, 2.0);
                  }
                }
                return weights ? Adaline(resolved, *weights) : Adaline(resolved);
              }),
              py::arg("options") = py::none(), py::arg("weights") = py::none(),
              "Start weights from options.init, or the given 3 x window array (e.g. WeightsFile.weights).");
  def_streaming<Adaline>(adaline, false);
  adaline
      .def(
          "step",
          [](Adaline& a, double alpha, const Vector3& reference) {
            return a.step_with_reference(alpha, reference);
          },
          py::arg("alpha"), py::arg("reference"),
          "One sample, then online adaptation (eq. (21)) of the neurons whose reference (alpha_P, alpha_C, "
          "alpha_S) "
          "is finite (NaN: none); returns the a-priori estimate.")
      .def(
          "run",
          [](Adaline& a, const InputArray& alpha,
             const py::array_t<double, py::array::c_style | py::array::forcecast>& reference) {
            const std::span<const double> samples = samples_of(alpha, "alpha");
            if (reference.ndim() != 2 || reference.shape(1) != 3 ||
                static_cast<std::size_t>(reference.shape(0)) != samples.size()) {
              throw py::value_error("reference: expected an array of shape (" +
                                    std::to_string(samples.size()) +
                                    ", 3) (alpha_P, alpha_C, alpha_S per sample, NaN = none)");
            }
            const double* ref = reference.data();
            EstimateColumns out(samples.size(), false);
            {
              py::gil_scoped_release release;
              for (std::size_t i = 0; i < samples.size(); ++i) {
                out.set(
                    i,
                    a.step_with_reference(samples[i], Vector3(ref[3 * i], ref[3 * i + 1], ref[3 * i + 2])));
              }
            }
            return out.to_dict();
          },
          py::arg("alpha"), py::arg("reference"),
          "run() with online adaptation from an (n, 3) reference array, as `accelid estimate --adapt`.")
      .def_property_readonly("weights", &Adaline::weights)
      .def_property_readonly("options", [](const Adaline& e) { return e.options(); })
      .def_property_readonly("window", &Adaline::window)
      .def_property_readonly("delay_line", [](const Adaline& a) { return Eigen::VectorXd(a.delay_line()); })
      .def_property_readonly("adaptation_count", &Adaline::adaptation_count);

  m.def(
      "initial_weights",
      [](const OscillatorParameters& nominal, int window, const std::string& init) {
        return initial_weights(nominal, window, parse_weight_init(init, "init"));
      },
      py::arg("nominal"), py::arg("window"), py::arg("init") = "lsq",
      "Start weights (3 x window): the LS rows of the nominal parameters ('lsq') or zeros ('zero').");
}

void bind_adaptive(py::module_& m) {
  auto fit = py::class_<AdaptiveFitOptions>(m, "AdaptiveFitOptions", "The start-up fit (adaptive_fit.hpp).");
  def_kwargs_init<AdaptiveFitOptions>(fit);
  fit.def("validate", &AdaptiveFitOptions::validate);
  def_option_rows<AdaptiveFitOptions>(fit, kAdaptiveFitOptionRows);

  using Options = AdaptiveEkf::Options;
  auto options = py::class_<Options>(m, "AdaptiveEkfOptions", "AdaptiveEkf::Options (adaptive_ekf.hpp).");
  def_kwargs_init<Options>(options);
  options.def_readwrite("fit", &Options::fit)
      .def_readwrite("sigma", &Options::noise_std,
                     "noise_std under the name every other estimator uses (NaN or 0, not given: estimated)")
      .def("validate", &Options::validate);
  def_option_rows<Options>(options, kAdaptiveOptionRows, {}, {"fit"}, 1);

  auto ekf = py::class_<AdaptiveEkf>(
      m, "AdaptiveEkf",
      "The self-calibrating estimator: alpha_P, alpha_C, alpha_S with w0 and xi identified.");
  ekf.attr("Options") = options;
  ekf.attr("name") = "adaptive";
  ekf.def(py::init([](const OscillatorParameters& p, const py::object& o, const py::kwargs& fields) {
            return AdaptiveEkf(p, options_from<Options>(o, fields));
          }),
          py::arg("first_guess"), py::arg("options") = py::none());
  def_streaming<AdaptiveEkf>(ekf, true);
  def_timed<AdaptiveEkf>(
      ekf, true,
      [](AdaptiveEkf& e, double alpha, double h) { return std::isnan(h) ? e.step(alpha) : e.step(alpha, h); },
      [](const AdaptiveEkf& e) { return e.first_guess().dt; },
      "Consumes one sample taken dt s after the previous one (jittered time stamps): the prediction over "
      "that "
      "step, Q for it (adaptive_ekf.hpp, docs/time-stamps.md).");
  ekf.def_property_readonly("started", &AdaptiveEkf::started)
      .def_property_readonly("startup_samples", &AdaptiveEkf::startup_samples)
      .def_property_readonly("state", &AdaptiveEkf::state, "[a, a', R, w0, xi, d] in internal units (rad, s)")
      .def_property_readonly("covariance", &AdaptiveEkf::covariance)
      .def_property_readonly("noise_std", &AdaptiveEkf::noise_std)
      .def_property_readonly("nis", &AdaptiveEkf::nis)
      .def_property_readonly("memory_samples", &AdaptiveEkf::memory_samples)
      .def_property_readonly("effective_memory_samples", &AdaptiveEkf::effective_memory_samples)
      .def_property_readonly("changes_detected", &AdaptiveEkf::changes_detected)
      .def_property_readonly("startup_skipped", &AdaptiveEkf::startup_skipped)
      .def_property_readonly("reacquisitions", &AdaptiveEkf::reacquisitions)
      .def_property_readonly("long_gaps", &AdaptiveEkf::long_gaps,
                             "Timed steps longer than max_bridged_step (each restarted the start-up)")
      .def_property_readonly("max_bridged_step", &AdaptiveEkf::max_bridged_step,
                             "The longest timed step that is propagated, s")
      .def_property_readonly(
          "params_held", [](const AdaptiveEkf& e) { return e.parameter_hold().held(); },
          "True while w0, xi, d are held: the swing is below hold_amplitude noise std (parameter_hold.hpp)")
      .def_property_readonly("memory_covariance", &AdaptiveEkf::memory_covariance)
      .def_property_readonly("first_guess", [](const AdaptiveEkf& e) { return e.first_guess(); })
      .def_property_readonly("options", [](const AdaptiveEkf& e) { return e.options(); });

  auto smoother = py::class_<AdaptiveSmoother>(
      m, "AdaptiveSmoother", "Fixed-interval (RTS) smoother of the adaptive EKF, for whole records.");
  smoother.attr("Options") = options;
  smoother
      .def(py::init([](const OscillatorParameters& p, const py::object& o, const py::kwargs& fields) {
             return AdaptiveSmoother(p, options_from<Options>(o, fields));
           }),
           py::arg("first_guess"), py::arg("options") = py::none())
      .def(
          "run",
          [](const AdaptiveSmoother& s, const InputArray& alpha) {
            const std::span<const double> samples = samples_of(alpha, "alpha");
            AdaptiveSmootherResult r;
            {
              py::gil_scoped_release release;
              r = s.run(samples);
            }
            py::dict out;
            out["filtered"] = estimates_to_dict(r.filtered, true);
            out["smoothed"] = estimates_to_dict(r.smoothed, true);
            return out;
          },
          py::arg("alpha"), "Both passes: {'filtered': columns, 'smoothed': columns}.")
      .def(
          "smooth",
          [](const AdaptiveSmoother& s, const InputArray& alpha) {
            const std::span<const double> samples = samples_of(alpha, "alpha");
            std::vector<Estimate> smoothed;
            {
              py::gil_scoped_release release;
              smoothed = s.smooth(samples);
            }
            return estimates_to_dict(smoothed, true);
          },
          py::arg("alpha"), "The smoothed columns only (as `accelid estimate --method adaptive --smooth`).")
      .def_property_readonly("first_guess", [](const AdaptiveSmoother& e) { return e.first_guess(); })
      .def_property_readonly("options", [](const AdaptiveSmoother& e) { return e.options(); });
}

void bind_window_fit(py::module_& m) {
  using Options = WindowFit::Options;
  auto options = py::class_<Options>(m, "WindowFitOptions", "WindowFit::Options (window_fit.hpp).");
  def_kwargs_init<Options>(options);
  options.def_readwrite("search", &Options::search).def("validate", &Options::validate);
  def_option_rows<Options>(options, kWindowFitOptionRows, {}, {"search"}, 1);

  auto fit = py::class_<WindowFit>(
      m, "WindowFit",
      "Robust damped-sinusoid fit with free w0 and xi to each sliding window (window_fit.hpp).");
  fit.attr("Options") = options;
  fit.attr("name") = "window-fit";
  fit.def(py::init([](const OscillatorParameters& p, const py::object& o, const py::kwargs& fields) {
            return WindowFit(p, options_from<Options>(o, fields));
          }),
          py::arg("first_guess"), py::arg("options") = py::none());
  def_streaming<WindowFit>(fit, true);
  fit.def_property_readonly("window", &WindowFit::window)
      .def_property_readonly("hac_bandwidth", &WindowFit::hac_bandwidth)
      .def_property_readonly("theta", &WindowFit::theta, "(P, C, S, mu, xi): signal units, rad/s, 1/s")
      .def_property_readonly("scale", &WindowFit::scale)
      .def_property_readonly("frozen", &WindowFit::frozen)
      .def_property_readonly("acquisitions", &WindowFit::acquisitions)
      .def_property_readonly("first_guess", [](const WindowFit& e) { return e.first_guess(); })
      .def_property_readonly("options", [](const WindowFit& e) { return e.options(); });
}

void bind_estimator_interface(py::module_& m) {
  auto estimator = py::class_<Estimator>(
      m, "Estimator", "The run-time interface (from accelid.make_estimator or MethodFactory.make).");
  estimator.def_property_readonly("name", [](const Estimator& e) { return std::string(e.name()); });
  estimator.def_property_readonly("uses_sample_times", &Estimator::uses_sample_times,
                                  "True when step(alpha, dt) uses dt (kalman); else the nominal grid.");
  def_timed<Estimator>(
      estimator, false,
      [](Estimator& e, double alpha, double h) { return std::isnan(h) ? e.step(alpha) : e.step(alpha, h); },
      [](const Estimator&) -> double { throw py::value_error("dt: give the nominal sampling interval (s)"); },
      "Consumes one sample taken dt s after the previous one; estimators without a timed step ignore dt.");
  estimator
      .def(
          "step", [](Estimator& e, double alpha) { return e.step(alpha); }, py::arg("alpha"))
      .def(
          "run",
          [](Estimator& e, const InputArray& alpha) {
            const std::span<const double> samples = samples_of(alpha, "alpha");
            EstimateColumns out(samples.size(), e.identifies_parameters());
            {
              py::gil_scoped_release release;
              for (std::size_t i = 0; i < samples.size(); ++i) out.set(i, e.step(samples[i]));
            }
            return out.to_dict();
          },
          py::arg("alpha"))
      .def("reset", &Estimator::reset)
      .def_property_readonly("identifies_parameters", &Estimator::identifies_parameters,
                             "True when the Estimate's omega0, omega0_std, xi, xi_std are estimated.")
      .def_property_readonly("extra_output_names",
                             [](const Estimator& e) {
                               std::vector<std::string> names;
                               for (const std::string_view n : e.extra_output_names()) names.emplace_back(n);
                               return py::tuple(py::cast(names));
                             })
      .def_property_readonly("learns_from_reference", &Estimator::learns_from_reference)
      .def_property_readonly("can_smooth", &Estimator::can_smooth)
      .def(
          "smooth",
          [](const Estimator& e, const InputArray& alpha) {
            if (!e.can_smooth())
              throw py::value_error(std::string(e.name()) + ": this method has no smoother");
            const std::span<const double> samples = samples_of(alpha, "alpha");
            std::vector<Estimate> smoothed;
            {
              py::gil_scoped_release release;
              smoothed = e.smooth(samples);
            }
            return estimates_to_dict(smoothed, e.identifies_parameters());
          },
          py::arg("alpha"), "The whole-record estimate (as `accelid estimate --smooth`).");

  m.def(
      "make_estimator",
      [](const std::string& method, const OscillatorParameters& params, const py::object& options,
         const std::optional<AdalineWeights>& weights) {
        const Method which = parse_method(method, "method");
        EstimatorSettings settings = settings_from(which, options);
        if (weights) {
          if (which != Method::kAdaline) throw py::value_error("weights: only the adaline takes weights");
          settings.adaline_weights = *weights;
        }
        return make_estimator(which, params, settings);
      },
      py::arg("method"), py::arg("params"), py::arg("options") = py::none(), py::arg("weights") = py::none(),
      "The registry (estimate/registry.hpp): an accelid.Estimator of `method` ('kalman', 'lsq', 'adaline', "
      "'adaptive', 'window-fit') for `params`, with that method's Options object (None: its defaults) and, "
      "for the "
      "adaline, start weights.");
}

}  // namespace

/// option_table(method): the rows of a method's option table (option_table.hpp), as the CLI, Python and
/// evaluate see them.
void bind_option_tables(py::module_& m) {
  m.def(
      "option_table",
      [](const std::string& method_name) {
        const Method method = parse_method(method_name, "method");
        py::list out;
        const auto append = [&](const auto& row, const std::string& name, const std::string& flags,
                                std::string_view no_flag) {
          py::dict d;
          d["name"] = name;
          d["flags"] = flags;
          d["no_flag"] = std::string(flags.empty() ? no_flag : "");
          d["kind"] = row.kind() == OptionKind::kReal ? "real"
              : row.kind() == OptionKind::kBool       ? "bool"
              : row.kind() == OptionKind::kWord       ? "word"
                                                      : "integer";
          if (row.kind() == OptionKind::kWord)
            d["default"] = row.default_text();
          else
            d["default"] = row.default_value();
          d["range"] = row.range_text();
          d["doc"] = std::string(row.doc);
          d["evaluate_key"] = option_key_prefix(method) + "." + name;
          out.append(d);
        };
        visit_option_tables([&](Method m2, auto rows) {
          if (m2 != method) return;
          for (const auto& row : rows) append(row, std::string(row.name), std::string(row.flag), row.no_flag);
        });
        visit_nested_options([&](Method m2, const auto& nested) {
          if (m2 != method) return;
          for (const auto& row : nested.rows)
            append(row, nested.key_of(row), nested.flag_of(row), nested.why_not_flags);
        });
        if (method == Method::kAdaline) {
          py::dict d;  // a struct without a row (kAdalineNominalSetBy)
          d["name"] = "nominal";
          d["flags"] = "";
          d["no_flag"] = std::string(kAdalineNominalSetBy);
          d["kind"] = "struct";
          d["default"] = py::none();
          d["range"] = "";
          d["doc"] = "Nominal w0, xi, dt of the weights";
          d["evaluate_key"] = "";
          out.append(d);
        }
        return out;
      },
      py::arg("method"),
      "The option table of a method ('kalman', 'lsq', 'adaline', 'adaptive', 'window-fit'): one dict per "
      "field (name = the Options keyword, or NESTED.NAME for a nested struct's field (options.fit.NAME); "
      "flags = its `accelid estimate` flags (empty: no_flag says why); kind real, integer, bool or word (an "
      "enum, a string); default, range, doc, evaluate_key).");
}

void bind_estimators(py::module_& m) {
  bind_estimator_interface(m);
  bind_option_tables(m);
  bind_kalman(m);
  bind_sliding_lsq(m);
  bind_adaline(m);
  bind_adaptive(m);
  bind_window_fit(m);
}

}  // namespace accelid::python
