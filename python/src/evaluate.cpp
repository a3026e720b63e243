// python/src/evaluate.cpp: the Monte Carlo evaluation (evaluate/methods.hpp, monte_carlo.hpp, sweep.hpp) and
// the metrics helpers, returning dicts of numbers and numpy arrays.
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "accelid/evaluate/checkpoint.hpp"
#include "accelid/evaluate/evaluation_run.hpp"
#include "accelid/evaluate/methods.hpp"
#include "accelid/evaluate/metrics.hpp"
#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/evaluate/report.hpp"
#include "accelid/evaluate/sweep.hpp"
#include "accelid/io/csv_writer.hpp"
#include "bindings.hpp"

namespace accelid::python {
namespace {

std::vector<Method> methods_from(const py::object& methods) {
  if (py::isinstance<py::str>(methods)) return parse_method_list(methods.cast<std::string>(), "methods");
  std::vector<Method> out;
  for (const auto& item : methods) {
    const Method method = parse_method(py::str(item).cast<std::string>(), "methods");
    bool seen = false;
    for (Method m : out) seen = seen || m == method;
    if (!seen) out.push_back(method);
  }
  if (out.empty()) throw py::value_error("methods: the list is empty; give method names or \"all\"");
  return out;
}

/// The scenario and method options with `settings` (any key of numeric_evaluation_keys() or a scenario key)
/// applied in order.
EvaluationSetup setup_from(const Scenario& scenario, const py::object& method_options,
                           const py::object& settings) {
  EvaluationSetup setup{scenario,
                        method_options.is_none() ? MethodOptions{} : method_options.cast<MethodOptions>()};
  if (!settings.is_none()) {
    for (const auto& [key, value] : settings.cast<py::dict>()) {
      const std::string k = py::str(key);
      if (py::isinstance<py::str>(value))
        set_evaluation_key(setup, k, value.cast<std::string>());
      else
        set_evaluation_key(setup, k, value.cast<double>());
    }
  }
  return setup;
}

py::dict stats_dict(const ErrorStats& s) {
  py::dict d;
  d["count"] = s.count;
  d["missing"] = s.missing;
  d["bias"] = s.bias();
  d["rmse"] = s.rmse();
  d["max"] = s.max();
  return d;
}

py::array_t<double> copy_array(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::dict method_dict(const MethodMetrics& m) {
  py::dict d;
  d["alpha_p"] = stats_dict(m.alpha_p);
  d["alpha_p_second_half"] = stats_dict(m.alpha_p_second_half);
  d["alpha_c"] = stats_dict(m.alpha_c);
  d["alpha_s"] = stats_dict(m.alpha_s);
  d["omega0"] = stats_dict(m.omega0);
  d["crlb_ratio_known"] = m.crlb_ratio_known;
  d["crlb_ratio_unknown"] = m.crlb_ratio_unknown;
  d["settling_start"] = m.settling_start;
  d["settling_step"] = m.settling_step;
  d["mean_nis"] = m.mean_nis;
  d["nis_count"] = m.nis_count;
  d["cost_ns_per_sample"] = m.cost_ns_per_sample;
  d["ok_share"] = m.ok_share;
  d["ok_beyond_3_std"] = m.ok_beyond3;
  d["z_var"] = m.z_var;
  d["z_var_bound"] = m.z_var_bound;
  d["run0_alpha_p"] = copy_array(m.run0_alpha_p);
  d["ensemble_rmse"] = copy_array(m.ensemble_rmse);
  d["ensemble_bias"] = copy_array(m.ensemble_bias);
  return d;
}

py::dict result_dict(const MonteCarloResult& r) {
  py::dict d;
  d["scenario"] = r.scenario;
  d["runs"] = r.options.runs;
  d["base_seed"] = r.options.base_seed;
  d["crlb"] = r.crlb;
  d["window"] = r.window;
  d["sigma"] = r.sigma;
  d["units"] = std::string(angle_unit_label(r.scenario.units));
  d["span_begin"] = r.span_begin;
  d["span_end"] = r.span_end;
  d["settling_threshold"] = r.settling_threshold;
  d["wall_seconds"] = r.wall_seconds;
  d["t"] = copy_array(r.t);
  d["alpha"] = copy_array(r.run0_alpha);
  d["alpha_p_true"] = copy_array(r.run0_alpha_p_true);
  if (r.adaline) {
    py::dict a;
    a["training_windows"] = r.adaline->training_windows;
    a["validation_windows"] = r.adaline->validation_windows;
    a["first_seed"] = r.adaline->first_seed;
    a["records"] = r.adaline->records;
    a["result"] = r.adaline->result;
    d["adaline"] = a;
  } else {
    d["adaline"] = py::none();
  }
  py::dict methods;
  for (const auto& m : r.methods) methods[py::str(std::string(to_string(m.method)))] = method_dict(m);
  d["methods"] = methods;
  d["table"] = markdown_table(r);
  return d;
}

py::dict sweep_dict(const SweepResult& s) {
  const std::size_t n = s.points.size();
  std::vector<double> values(n), axis(n), known(n), unknown(n);
  const double scale = sweep_axis_scale(s.spec.key);
  for (std::size_t i = 0; i < n; ++i) {
    values[i] = s.points[i].value;
    axis[i] = s.points[i].value * scale;
    known[i] = s.points[i].result.crlb.known;
    unknown[i] = s.points[i].result.crlb.unknown;
  }
  py::dict d;
  d["key"] = s.spec.key;
  d["values"] = take_vector(std::move(values));
  d["axis"] = take_vector(std::move(axis));
  d["axis_label"] = sweep_axis_label(s.spec.key);
  d["units"] =
      n ? std::string(angle_unit_label(s.points.front().result.scenario.units)) : std::string("arcsec");
  d["crlb_known"] = take_vector(std::move(known));
  d["crlb_unknown"] = take_vector(std::move(unknown));
  py::dict methods;
  if (n) {
    for (std::size_t k = 0; k < s.points.front().result.methods.size(); ++k) {
      std::vector<double> bias(n), abs_bias(n), rmse(n), max(n), second(n), ratio(n);
      for (std::size_t i = 0; i < n; ++i) {
        const MethodMetrics& m = s.points[i].result.methods[k];
        bias[i] = m.alpha_p.bias();
        abs_bias[i] = std::abs(m.alpha_p.bias());
        rmse[i] = m.alpha_p.rmse();
        max[i] = m.alpha_p.max();
        second[i] = m.alpha_p_second_half.rmse();
        ratio[i] = m.crlb_ratio_known;
      }
      py::dict md;
      md["bias"] = take_vector(std::move(bias));
      md["abs_bias"] = take_vector(std::move(abs_bias));
      md["rmse"] = take_vector(std::move(rmse));
      md["max"] = take_vector(std::move(max));
      md["rmse_second_half"] = take_vector(std::move(second));
      md["ratio_known"] = take_vector(std::move(ratio));
      methods[py::str(std::string(to_string(s.points.front().result.methods[k].method)))] = md;
    }
  }
  d["methods"] = methods;
  d["table"] = markdown_sweep_table(s);
  return d;
}

}  // namespace

void bind_evaluation(py::module_& m) {
  auto method_options_class =
      py::class_<MethodOptions>(m, "MethodOptions", "How each evaluated method is configured (methods.hpp).");
  method_options_class
      .def(py::init([](const py::kwargs& fields) { return with_fields(MethodOptions{}, fields); }))
      .def_readwrite("window_periods", &MethodOptions::window_periods)
      .def_readwrite("kalman_q_r", &MethodOptions::kalman_q_r)
      .def_readwrite("adaptive_alpha_p_walk", &MethodOptions::adaptive_alpha_p_walk)
      .def_readwrite("adaline_records", &MethodOptions::adaline_records)
      .def_readwrite("adaline_stride", &MethodOptions::adaline_stride)
      .def_readwrite("adaline_epochs", &MethodOptions::adaline_epochs)
      .def_readwrite("adaline_gamma", &MethodOptions::adaline_gamma)
      .def_readwrite("adaline_validation", &MethodOptions::adaline_validation)
      .def_readwrite("adaline_seed", &MethodOptions::adaline_seed)
      .def("validate", &MethodOptions::validate);
  declare_fields(method_options_class,
                 {"window_periods", "kalman_q_r", "adaptive_alpha_p_walk", "adaline_records",
                  "adaline_stride", "adaline_epochs", "adaline_gamma", "adaline_validation", "adaline_seed"});

  auto mc = py::class_<MonteCarloOptions>(m, "MonteCarloOptions", "N seeded runs (monte_carlo.hpp).");
  mc.def(py::init([](const py::kwargs& fields) { return with_fields(MonteCarloOptions{}, fields); }))
      .def_readwrite("runs", &MonteCarloOptions::runs)
      .def_readwrite("base_seed", &MonteCarloOptions::base_seed)
      .def_readwrite("threads", &MonteCarloOptions::threads)
      .def_readwrite("span_begin", &MonteCarloOptions::span_begin)
      .def_readwrite("span_end", &MonteCarloOptions::span_end)
      .def_readwrite("settling_threshold", &MonteCarloOptions::settling_threshold)
      .def_readwrite("settling_crlb_multiple", &MonteCarloOptions::settling_crlb_multiple)
      .def_readwrite("crlb_window_periods", &MonteCarloOptions::crlb_window_periods)
      .def_readwrite("keep_curves", &MonteCarloOptions::keep_curves)
      .def("validate", &MonteCarloOptions::validate);
  declare_fields(mc,
                 {"runs", "base_seed", "threads", "span_begin", "span_end", "settling_threshold",
                  "settling_crlb_multiple", "crlb_window_periods", "keep_curves"});

  m.attr("METHODS") = [] {
    std::vector<std::string> names;
    for (Method method : all_methods()) names.emplace_back(to_string(method));
    return py::tuple(py::cast(names));
  }();

  py::class_<MethodFactory>(
      m, "MethodFactory",
      "The estimators of an evaluation, built from what the scenario tells them (methods.hpp).")
      .def(py::init([](const Scenario& s, const py::object& methods, const py::object& options) {
             const std::vector<Method> list = methods_from(methods);
             const MethodOptions o = options.is_none() ? MethodOptions{} : options.cast<MethodOptions>();
             py::gil_scoped_release release;  // the ADALINE is trained here
             return MethodFactory(s, list, o);
           }),
           py::arg("scenario"), py::arg("methods") = "all", py::arg("options") = py::none())
      .def(
          "make",
          [](const MethodFactory& f, const std::string& method) {
            return f.make(parse_method(method, "method"));
          },
          py::arg("method"), "A fresh estimator (accelid.Estimator) for one of the factory's methods.")
      .def_property_readonly("methods",
                             [](const MethodFactory& f) {
                               std::vector<std::string> names;
                               for (Method method : f.methods()) names.emplace_back(to_string(method));
                               return names;
                             })
      .def_property_readonly("scenario", [](const MethodFactory& f) { return f.scenario(); })
      .def_property_readonly("options", [](const MethodFactory& f) { return f.options(); })
      .def_property_readonly("window", &MethodFactory::window)
      .def_property_readonly("sigma", &MethodFactory::sigma)
      .def_property_readonly("adaline_weights", [](const MethodFactory& f) { return f.adaline_weights(); });

  m.def(
       "evaluate",
       [](const Scenario& scenario, const py::object& methods, const py::object& options,
          const py::object& method_options, const py::object& settings, const std::string& checkpoint,
          const py::kwargs& fields) {
         const EvaluationSetup setup = setup_from(scenario, method_options, settings);
         const std::vector<Method> list = methods_from(methods);
         const MonteCarloOptions o = options_from<MonteCarloOptions>(options, fields);
         MonteCarloResult r;
         {
           py::gil_scoped_release release;
           o.validate();
           // `accelid evaluate --checkpoint FILE` (evaluate/checkpoint.hpp): runs already in FILE are not run again.
           std::unique_ptr<Checkpoint> store;
           if (!checkpoint.empty())
             store = std::make_unique<Checkpoint>(checkpoint, campaign_settings(setup, list, o, nullptr));
           const MethodFactory factory(setup.scenario, list, setup.methods);
           r = run_monte_carlo(factory, o, {}, {.store = store.get()});
         }
         return result_dict(r);
       },
       py::arg("scenario"), py::arg("methods") = "all", py::arg("options") = py::none(),
       py::arg("method_options") = py::none(), py::arg("settings") = py::none(), py::arg("checkpoint") = "",
       "`accelid evaluate` from Python: N seeded runs through every method. Keywords are MonteCarloOptions "
       "fields "
       "(runs, base_seed, threads, ...); settings = {key: value} for any --set key (omega0_error, "
       "window_periods, "
       "...); checkpoint = FILE resumes a campaign as `accelid evaluate --checkpoint FILE`. Returns a dict: "
       "crlb, window, sigma, span, run 0's t/alpha/alpha_p_true and methods[name] with the "
       "metrics and curves.")
      .def(
          "sweep",
          [](const Scenario& scenario, const std::string& spec, const py::object& methods,
             const py::object& options, const py::object& method_options, const py::object& settings,
             const py::kwargs& fields) {
            const EvaluationSetup setup = setup_from(scenario, method_options, settings);
            const std::vector<Method> list = methods_from(methods);
            const SweepSpec parsed = parse_sweep(spec, "spec");
            const MonteCarloOptions o = options_from<MonteCarloOptions>(options, fields);
            SweepResult r;
            {
              py::gil_scoped_release release;
              r = run_sweep(setup, list, parsed, o);
            }
            return sweep_dict(r);
          },
          py::arg("scenario"), py::arg("spec"), py::arg("methods") = "all", py::arg("options") = py::none(),
          py::arg("method_options") = py::none(), py::arg("settings") = py::none(),
          "`accelid evaluate --sweep KEY=FROM:TO:STEPS` from Python: one Monte Carlo per value. Returns a "
          "dict with "
          "values, axis, axis_label, crlb_known, crlb_unknown and methods[name] = {bias, abs_bias, rmse, "
          "max, "
          "rmse_second_half, ratio_known} arrays.")
      .def(
          "evaluate_survey",
          [](const Scenario& scenario, const py::object& methods, int runs, std::uint64_t base_seed,
             double resolution, const std::string& filter, const py::object& nav_lag,
             const py::object& estimator_delay, const py::object& settings) {
            SurveyRequest q;
            std::string names;
            for (const Method method : methods_from(methods))
              names += (names.empty() ? "" : ",") + std::string(to_string(method));
            q.methods = names;
            q.runs = runs;
            q.seed = base_seed;
            q.resolution = resolution;
            q.filter = filter;
            // "auto" (or None): found from the data, as --nav-lag auto / --estimator-delay auto.
            const auto seconds_or_auto = [](const py::object& v, const char* name) {
              if (v.is_none() || (py::isinstance<py::str>(v) && v.cast<std::string>() == "auto"))
                return std::numeric_limits<double>::quiet_NaN();
              if (py::isinstance<py::str>(v))
                throw py::value_error(std::string(name) + ": give seconds or \"auto\"");
              return v.cast<double>();
            };
            q.nav_lag = seconds_or_auto(nav_lag, "nav_lag");
            q.estimator_delay = seconds_or_auto(estimator_delay, "estimator_delay");
            if (!settings.is_none()) {
              for (const auto& [key, value] : settings.cast<py::dict>()) {
                const std::string text = py::isinstance<py::str>(value) ? value.cast<std::string>()
                                                                        : format_number(value.cast<double>());
                q.assignments.push_back(py::str(key).cast<std::string>() + "=" + text);
              }
            }
            SurveyRun run;
            {
              py::gil_scoped_release release;
              run = run_survey_request(scenario, q);
            }
            const SurveyEvaluation& r = run.evaluation;
            py::dict out, per_method;
            out["filter"] = to_string(r.options.filter);
            out["half_wavelength"] = r.half_wavelength;
            out["median_speed"] = r.median_speed;
            out["window_periods"] = run.methods.window_periods;
            out["kalman_q_r"] = run.methods.kalman_q_r;
            out["adaptive_memory_s"] = run.adaptive_memory_s;
            for (const SurveyMethodResult& result : r.methods) {
              py::dict d;
              d["rmse"] = result.rmse;
              d["reference_rmse"] = result.reference_rmse;
              d["ratio"] = result.ratio;
              d["ratio_std"] = result.ratio_std;
              d["nav_lag"] = result.mean_lag;
              d["estimator_delay"] = result.estimator_delay;
              d["rows"] = result.rows;
              d["run_ratio"] = result.run_ratio;
              per_method[py::str(std::string(to_string(result.method)))] = d;
            }
            out["methods"] = per_method;
            return out;
          },
          py::arg("scenario"), py::arg("methods") = "all", py::arg("runs") = 20, py::arg("base_seed") = 1,
          py::arg("resolution") = 1440.0, py::arg("filter") = "", py::arg("nav_lag") = 0.0,
          py::arg("estimator_delay") = "auto", py::arg("settings") = py::none(),
          "`accelid evaluate --scenario survey` from Python (docs/gravity.md): the filtered anomaly of each "
          "method "
          "against the truth along the simulated line of `scenario` (accelid.Scenario.survey()), with the "
          "same "
          "defaults (filter from `resolution` m unless `filter` is given, e.g. \"blackman:480\"; each "
          "method's "
          "smoothing from the filter length unless `settings` gives it). Returns a dict: filter, "
          "half_wavelength, "
          "median_speed, window_periods, kalman_q_r, adaptive_memory_s and methods[name] = {rmse, "
          "reference_rmse, ratio, ratio_std, nav_lag, estimator_delay, rows, run_ratio}.")
      .def("numeric_evaluation_keys", &numeric_evaluation_keys)
      .def(
          "error_stats",
          [](const InputArray& estimate, const InputArray& truth) {
            const auto e = samples_of(estimate, "estimate");
            const auto t = samples_of(truth, "truth");
            if (e.size() != t.size())
              throw py::value_error("estimate, truth: the arrays must have the same length");
            for (double v : t)
              if (!std::isfinite(v)) throw py::value_error("truth: every value must be finite");
            return stats_dict(error_stats(e, t));
          },
          py::arg("estimate"), py::arg("truth"),
          "count, missing (NaN estimates), bias, rmse, max of estimate - truth.")
      .def(
          "settling_time",
          [](const InputArray& t, const InputArray& curve, double threshold, double from, double to) {
            const auto ts = samples_of(t, "t");
            const auto c = samples_of(curve, "error_curve");
            if (ts.size() != c.size())
              throw py::value_error("t, error_curve: the arrays must have the same length");
            return settling_time(ts, c, threshold, from, to);
          },
          py::arg("t"), py::arg("error_curve"), py::arg("threshold"), py::arg("from_"), py::arg("to"),
          "Seconds after `from_` from which the curve stays <= threshold up to `to` (NaN: never).");
}

}  // namespace accelid::python
