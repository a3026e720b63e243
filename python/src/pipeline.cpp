// python/src/pipeline.cpp: accelid.run_pipeline, the estimate pipeline of `accelid estimate`
// (accelid/pipeline/estimate_pipeline.hpp) on a file or on arrays, with the same run checks: the same rows,
// warnings, notices and summary lines as the CLI.
#include <pybind11/stl.h>

#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "accelid/estimate/registry.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/pipeline/acceleration_spec.hpp"
#include "accelid/pipeline/estimate_pipeline.hpp"
#include "accelid/pipeline/estimator_recipe.hpp"
#include "bindings.hpp"

namespace accelid::python {
namespace {

/// The rows in memory, column by column (status as its code).
struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
};

class TableRows final : public EstimateRowSink {
 public:
  TableRows(Table& table, const std::vector<std::string>& names) : table_(table) {
    table_.names = names;
    table_.columns.assign(names.size(), {});
  }
  void add(double value) override { table_.columns[cell_++].push_back(value); }
  void add(Status status) override {
    table_.columns[cell_++].push_back(static_cast<double>(static_cast<int>(status)));
  }
  void end_row() override { cell_ = 0; }
  void finish() override {}

 private:
  Table& table_;
  std::size_t cell_ = 0;
};

py::dict to_dict(Table& table) {
  py::dict out;
  for (std::size_t i = 0; i < table.names.size(); ++i) {
    if (table.names[i] == "status") {
      std::vector<std::uint8_t> codes(table.columns[i].begin(), table.columns[i].end());
      out[py::str(table.names[i])] = take_vector(std::move(codes));
    } else {
      out[py::str(table.names[i])] = take_vector(std::move(table.columns[i]));
    }
  }
  return out;
}

/// An array record as the bytes of the binary formats, which the pipeline reads back exactly: raw float64
/// samples (with dt), or an (N, 2) .npy of (t, alpha) rows (with the time stamps).
std::string binary_record(std::span<const double> alpha, std::span<const double> t) {
  std::string bytes = t.empty() ? std::string() : npy_header(alpha.size(), 2);
  const auto append = [&bytes](double v) {
    char raw[sizeof v];
    std::memcpy(raw, &v, sizeof v);  // the formats are little-endian, as every platform accelid builds on
    bytes.append(raw, sizeof raw);
  };
  for (std::size_t i = 0; i < alpha.size(); ++i) {
    if (!t.empty()) append(t[i]);
    append(alpha[i]);
  }
  return bytes;
}

py::dict run(const py::object& record, const std::string& method_name, std::optional<double> dt,
             const py::object& t, std::optional<double> omega0, std::optional<double> xi,
             const std::string& equilibrium, const std::string& units, const py::object& options,
             std::optional<double> startup_s, const std::string& time_col, const std::string& signal_col,
             const std::string& weights, bool smooth, const std::string& input_format,
             std::optional<double> signal_scale, bool follow, const py::object& accel,
             const std::string& stamp) {
  const Method method = parse_method(method_name, "method");
  if (smooth && method != Method::kAdaptive) throw py::value_error("smooth: only for method 'adaptive'");
  if (method == Method::kAdaline && weights.empty())
    throw py::value_error("method 'adaline' needs weights (a file made by `accelid train`)");
  if (stamp != "sample" && stamp != "centroid") throw py::value_error("stamp: 'sample' or 'centroid'");
  // A signal that is not an angle (signal_units.hpp): the estimator runs in radians, the rows stay in the
  // input's units, as `accelid estimate --units NAME --signal-scale S` (or --units linear).
  check_signal_units(units, signal_scale, !options.is_none(), method_name,
                     {.units = "units", .signal_scale = "signal_scale", .sigma = "options' sigma"});
  const Equilibrium eq = parse_equilibrium(equilibrium, "equilibrium");
  // The options as given, sigma and window included (docs/python.md: not the CLI's "not given" defaults).
  EstimatorRecipe recipe = EstimatorRecipe::from_settings(method, settings_from(method, options));
  recipe.omega0 = omega0;
  recipe.xi = xi;
  recipe.equilibrium = eq;
  recipe.units = units;
  recipe.signal_scale = signal_scale;
  recipe.startup_s = startup_s;
  recipe.weights = weights;
  recipe.smooth = smooth;
  recipe.names.method = "method '";
  recipe.names.method_end = "'";
  recipe.names.omega0 = "omega0";
  recipe.names.xi = "xi";
  recipe.names.units = "units";
  const RecipeRun run = prepare_estimator(recipe);
  RunChecks& checks = *run.checks;
  PipelineOptions pipeline;
  pipeline.checks = &checks;
  // A live stream (follow) with a first guess is not held back, as `accelid estimate --follow --omega0`.
  pipeline.prefix = run.held_rows(follow);
  pipeline.stamp_centroid = stamp == "centroid";
  if (py::isinstance<py::str>(accel) || py::hasattr(accel, "__fspath__")) {
    const std::string path = py::str(py::module_::import("os").attr("fspath")(accel)).cast<std::string>();
    AccelerationSpec spec;
    spec.file = path;
    pipeline.accel = acceleration_model_from(spec, recipe.angle_units());
  } else if (!accel.is_none()) {
    pipeline.accel = accel.cast<AccelerationModel>();
  }
  if (pipeline.accel && run.scale)
    throw py::value_error("units " + units + ": the acceleration columns need the signal as an angle");
  Table table;
  const RowSinkFactory output = [&table](const std::vector<std::string>& names) {
    return std::make_unique<TableRows>(table, names);
  };
  SignalColumns columns;
  columns.time = time_col;
  columns.signal = signal_col;
  std::unique_ptr<std::istream> in;
  std::string source;
  TableFormat format = TableFormat::kCsv;
  if (py::isinstance<py::str>(record) || py::hasattr(record, "__fspath__")) {
    source = py::str(py::module_::import("os").attr("fspath")(record)).cast<std::string>();
    auto file = std::make_unique<std::ifstream>(source, std::ios::binary);
    if (!*file) throw py::value_error("cannot read '" + source + "'");
    in = std::move(file);
    format = parse_table_format(input_format, source, "input_format");
  } else {
    const InputArray alpha_array = record.cast<InputArray>();
    const std::span<const double> alpha = samples_of(alpha_array, "record");
    std::span<const double> times;
    InputArray t_array;
    if (!t.is_none()) {
      t_array = t.cast<InputArray>();
      times = samples_of(t_array, "t");
      if (times.size() != alpha.size()) throw py::value_error("t and the record differ in length");
    } else if (!dt) {
      throw py::value_error("an array record without t needs dt");
    }
    source = "<array>";
    in = std::make_unique<std::istringstream>(binary_record(alpha, times));
    format = times.empty() ? TableFormat::kF64 : TableFormat::kNpy;
  }
  {
    SampleSource reader(*in, source, format, columns, dt);
    if (smooth) {
      run_batch_pipeline(reader, run.factory, output, pipeline);
    } else {
      run_pipeline(reader, run.factory, output, pipeline);
    }
  }
  checks.finish();
  py::dict result;
  result["rows"] = to_dict(table);
  result["warnings"] = checks.warnings();
  result["warning_keys"] = checks.warning_keys();
  result["notices"] = checks.notices();
  result["summary"] = checks.summary_lines();
  return result;
}

}  // namespace

void bind_pipeline(py::module_& m) {
  m.def(
      "run_pipeline", &run, py::arg("record"), py::arg("method") = "kalman", py::kw_only(),
      py::arg("dt") = py::none(), py::arg("t") = py::none(), py::arg("omega0") = py::none(),
      py::arg("xi") = py::none(), py::arg("equilibrium") = "stable", py::arg("units") = "arcsec",
      py::arg("options") = py::none(), py::arg("startup_s") = py::none(), py::arg("time_col") = "t",
      py::arg("signal_col") = "alpha", py::arg("weights") = "", py::arg("smooth") = false,
      py::arg("input_format") = "auto", py::arg("signal_scale") = py::none(), py::arg("follow") = false,
      py::arg("accel") = py::none(), py::arg("stamp") = "sample",
      "The estimate pipeline of `accelid estimate` (docs/python.md, \"run_pipeline\"): `record` is a file "
      "(CSV, .npy or .f64, as the CLI reads them) or an array of samples (with `dt`, or time stamps `t`). "
      "Returns {'rows': {column: array} as the CLI's columns (status as uint8 codes), 'warnings': [...], "
      "'warning_keys': [...], 'notices': [...], 'summary': [...]}: the CLI's warnings and summary lines "
      "without their 'accelid: warning: ' / 'accelid: summary: ' prefixes. `options` is the method's Options "
      "object (None: its defaults); adaptive and window-fit without omega0/xi take the data's first guess. "
      "`units` NAME with `signal_scale` (radians per NAME) or 'linear', `follow`, `accel` (a calibration "
      "JSON "
      "file or an AccelerationModel: columns accel, accel_std) and `stamp` ('sample' or 'centroid') are the "
      "CLI's --units/--signal-scale, --follow, --accel and --stamp.");
}

}  // namespace accelid::python
