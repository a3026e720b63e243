// python/src/training_and_io.cpp: ADALINE training (adaline_training.hpp), the weights file (formats/weights_json.hpp)
// and reading numeric CSV columns with the library's own reader (io/csv_reader.hpp).
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "accelid/estimate/adaline/adaline_training.hpp"
#include "accelid/evaluate/simulated_training.hpp"
#include "accelid/estimate/kernels/spectral_guess.hpp"
#include "accelid/io/csv_reader.hpp"
#include "accelid/formats/weights_json.hpp"
#include "accelid/io/sample_clock.hpp"
#include "accelid/simulate/scenario.hpp"
#include "bindings.hpp"

namespace accelid::python {
namespace {

py::tuple neuron_names(unsigned neurons) {
  std::vector<std::string> names;
  for (int i = 0; i < 3; ++i)
    if (has_neuron(neurons, i)) names.emplace_back(kNeuronNames[i]);
  return py::cast(names);
}

unsigned parse_neurons(const py::iterable& names, const char* what) {
  unsigned neurons = 0;
  for (const auto& item : names) {
    const std::string name = py::str(item);
    bool found = false;
    for (int i = 0; i < 3; ++i) {
      if (name == kNeuronNames[i]) {
        neurons |= neuron_bit(i);
        found = true;
      }
    }
    if (!found)
      throw py::value_error(std::string(what) + ": '" + name +
                            "' is not a neuron: use alpha_p, alpha_c or alpha_s");
  }
  return neurons;
}

py::dict progress_dict(const TrainingProgress& p) {
  py::dict d;
  d["epoch"] = p.epoch;
  d["updates"] = p.updates;
  d["train_mse"] = p.train_mse;
  d["validation_mse"] = p.validation_mse;
  d["bound"] = p.bound;
  return d;
}

std::span<const double> optional_column(const std::optional<InputArray>& column, const char* what) {
  return column ? samples_of(*column, what) : std::span<const double>{};
}

py::dict read_csv_columns(const std::filesystem::path& path,
                          const std::optional<std::vector<std::string>>& wanted, std::size_t skip_lines,
                          bool no_header, const std::string& delimiter) {
  // The CLI's --delimiter words (auto: detected on the first line, csv_reader.hpp).
  char forced = '\0';
  if (delimiter == "comma")
    forced = ',';
  else if (delimiter == "semicolon")
    forced = ';';
  else if (delimiter == "tab")
    forced = '\t';
  else if (delimiter == "spaces")
    forced = ' ';
  else if (delimiter != "auto")
    throw py::value_error("read_csv: delimiter '" + delimiter +
                          "': use auto, comma, semicolon, tab or spaces");
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    PyErr_SetString(PyExc_IsADirectoryError,
                    ("read_csv: '" + path.string() + "' is a directory, not a CSV file").c_str());
    throw py::error_already_set();
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const std::string message = "read_csv: cannot read '" + path.string() + "': " + std::strerror(errno);
    PyErr_SetString(PyExc_OSError, message.c_str());
    throw py::error_already_set();
  }
  CsvReader reader(in, path.string(),
                   CsvLayout{.skip_lines = skip_lines, .no_header = no_header, .delimiter = forced});
  // Headerless, the columns are "1", "2", ... (csv_reader.hpp), or named in order by `columns`.
  const bool rename = no_header && wanted;
  if (rename && wanted->size() != reader.header().size()) {
    throw CsvError(path.string(), reader.line(),
                   "read_csv: " + std::to_string(wanted->size()) + " column names for " +
                       std::to_string(reader.header().size()) + " fields of a headerless file");
  }
  const std::vector<std::string> names = wanted ? *wanted : reader.header();
  std::vector<int> indices;
  for (std::size_t i = 0; i < names.size(); ++i)
    indices.push_back(rename ? static_cast<int>(i) : reader.require_column(names[i]));
  reader.select(indices);
  std::vector<std::vector<double>> columns(names.size());
  while (reader.read_row()) {
    for (std::size_t i = 0; i < names.size(); ++i) columns[i].push_back(reader.value(i));
  }
  py::dict out;
  for (std::size_t i = 0; i < names.size(); ++i) out[py::str(names[i])] = take_vector(std::move(columns[i]));
  return out;
}

}  // namespace

void bind_io(py::module_& m) {
  // The time-grid rules of `accelid estimate`'s input (sample_clock.hpp, docs/time-stamps.md).
  m.attr("DEFAULT_TIME_JITTER") = kDefaultTimeJitter;
  py::class_<SampleClock>(
      m, "SampleClock",
      "The time-grid rules of `accelid estimate` (--dt, --time-jitter): advance(t) per stamp.")
      .def(py::init([](std::optional<double> dt, double time_jitter) {
             try {
               return SampleClock(dt, time_jitter);
             } catch (const std::invalid_argument& e) { throw py::value_error(e.what()); }
           }),
           py::arg("dt") = py::none(), py::arg("time_jitter") = kDefaultTimeJitter)
      .def(
          "advance",
          [](SampleClock& c, double t) {
            const std::optional<std::size_t> missing = c.advance(t);
            if (!missing) throw py::value_error(c.problem());
            return *missing;
          },
          py::arg("t"),
          "The number of samples missing before the stamp t; ValueError (the CLI's message) if t breaks the "
          "rules.")
      .def_property_readonly("dt", &SampleClock::dt,
                             "The nominal sampling interval (None before two stamps).")
      .def_property_readonly("settled", &SampleClock::settled)
      .def_property_readonly("grid_dt", &SampleClock::grid_dt, "The interval followed from the stamps.")
      .def_property_readonly("step", &SampleClock::step, "The last accepted step, s.")
      .def_property_readonly("time_jitter", &SampleClock::jitter)
      .def_property_readonly("max_deviation", [](const SampleClock& c) { return c.stats().max_deviation; })
      .def_property_readonly("rms_deviation", [](const SampleClock& c) { return c.stats().rms(); });

  auto training_options = py::class_<TrainingOptions>(
      m, "TrainingOptions", "Widrow-Hoff training settings (adaline_training.hpp).");
  training_options
      .def(py::init([](const py::kwargs& fields) { return with_fields(TrainingOptions{}, fields); }))
      .def_readwrite("gamma", &TrainingOptions::gamma)
      .def_readwrite("eps", &TrainingOptions::eps)
      .def_readwrite("max_epochs", &TrainingOptions::max_epochs)
      .def_property(
          "stopping", [](const TrainingOptions& o) { return std::string(to_string(o.stopping)); },
          [](TrainingOptions& o, const std::string& v) { o.stopping = parse_stopping_rule(v, "stopping"); },
          "'validation' or 'paper' (eq. (22))")
      .def_readwrite("sigma_dk", &TrainingOptions::sigma_dk)
      .def_readwrite("reference_variance", &TrainingOptions::reference_variance)
      .def_readwrite("patience", &TrainingOptions::patience)
      .def_readwrite("min_relative_improvement", &TrainingOptions::min_relative_improvement)
      .def_property(
          "neurons", [](const TrainingOptions& o) { return neuron_names(o.neurons); },
          [](TrainingOptions& o, const py::iterable& v) { o.neurons = parse_neurons(v, "neurons"); },
          "names of the neurons to train: alpha_p, alpha_c, alpha_s")
      .def_readwrite("shuffle", &TrainingOptions::shuffle)
      .def_readwrite("seed", &TrainingOptions::seed)
      .def("validate", &TrainingOptions::validate);
  declare_fields(training_options,
                 {"gamma", "eps", "max_epochs", "stopping", "sigma_dk", "reference_variance", "patience",
                  "min_relative_improvement", "neurons", "shuffle", "seed"});

  auto result = py::class_<TrainingResult>(m, "TrainingResult", "What training did and why it stopped.");
  result.def(py::init<>())
      .def_readwrite("epochs", &TrainingResult::epochs)
      .def_readwrite("updates", &TrainingResult::updates)
      .def_property(
          "neurons", [](const TrainingResult& r) { return neuron_names(r.neurons); },
          [](TrainingResult& r, const py::iterable& v) { r.neurons = parse_neurons(v, "neurons"); })
      .def_readwrite("train_mse", &TrainingResult::train_mse)
      .def_readwrite("validation_mse", &TrainingResult::validation_mse)
      .def_readwrite("bound", &TrainingResult::bound)
      .def_property(
          "reason", [](const TrainingResult& r) { return std::string(to_string(r.reason)); },
          [](TrainingResult& r, const std::string& v) { r.reason = parse_stop_reason(v, "reason"); })
      .def_readwrite("status", &TrainingResult::status);
  declare_fields(
      result, {"epochs", "updates", "neurons", "train_mse", "validation_mse", "bound", "reason", "status"});

  py::class_<TrainingSet>(m, "TrainingSet",
                          "Training windows (K samples, oldest first) with their references.")
      .def(py::init<int>(), py::arg("window"))
      .def_property_readonly("window", &TrainingSet::window)
      .def("__len__", &TrainingSet::size)
      .def_property_readonly("neurons", [](const TrainingSet& s) { return neuron_names(s.neurons()); })
      .def_property_readonly("skipped_windows", &TrainingSet::skipped_windows)
      .def(
          "input",
          [](const TrainingSet& s, std::size_t n) {
            if (n >= s.size())
              throw py::index_error("window " + std::to_string(n) + " of " + std::to_string(s.size()));
            return Eigen::VectorXd(s.input(n));
          },
          py::arg("n"))
      .def(
          "reference",
          [](const TrainingSet& s, std::size_t n) {
            if (n >= s.size())
              throw py::index_error("window " + std::to_string(n) + " of " + std::to_string(s.size()));
            return s.reference(n);
          },
          py::arg("n"), "(alpha_P, alpha_C, alpha_S) at the window's newest sample; NaN where not available")
      .def(
          "add_window",
          [](TrainingSet& s, const InputArray& samples, const Vector3& reference) {
            return s.add_window(samples_of(samples, "samples"), reference);
          },
          py::arg("samples"), py::arg("reference"))
      .def(
          "add_record",
          [](TrainingSet& s, const InputArray& alpha, const InputArray& alpha_p_true,
             const std::optional<InputArray>& alpha_c_true, const std::optional<InputArray>& alpha_s_true,
             std::size_t stride) {
            const RecordColumns columns{samples_of(alpha, "alpha"), samples_of(alpha_p_true, "alpha_p_true"),
                                        optional_column(alpha_c_true, "alpha_c_true"),
                                        optional_column(alpha_s_true, "alpha_s_true")};
            return s.add_record(columns, stride);
          },
          py::arg("alpha"), py::arg("alpha_p_true"), py::arg("alpha_c_true") = py::none(),
          py::arg("alpha_s_true") = py::none(), py::arg("stride") = 1,
          "Cuts every window whose newest sample is K-1, K-1+stride, ...; returns the windows added.")
      .def("append", &TrainingSet::append, py::arg("other"))
      .def("split_tail", &TrainingSet::split_tail, py::arg("fraction"),
           "(training, validation): the last `fraction` of the windows held out.");

  auto simulated = py::class_<SimulatedTrainingOptions>(m, "SimulatedTrainingOptions");
  simulated
      .def(py::init([](const py::kwargs& fields) { return with_fields(SimulatedTrainingOptions{}, fields); }))
      .def_readwrite("records", &SimulatedTrainingOptions::records)
      .def_readwrite("stride", &SimulatedTrainingOptions::stride)
      .def_readwrite("alpha_p_spread", &SimulatedTrainingOptions::alpha_p_spread)
      .def_readwrite("random_phase", &SimulatedTrainingOptions::random_phase);
  declare_fields(simulated, {"records", "stride", "alpha_p_spread", "random_phase"});
  m.def(
      "simulated_training_set",
      [](const Scenario& s, int window, std::uint64_t first_seed, const py::object& options,
         const py::kwargs& fields) {
        const SimulatedTrainingOptions o = options_from<SimulatedTrainingOptions>(options, fields);
        py::gil_scoped_release release;
        return simulated_training_set(s, window, first_seed, o);
      },
      py::arg("scenario"), py::arg("window"), py::arg("first_seed"), py::arg("options") = py::none(),
      "Windows cut from simulated records of the scenario, with the simulator's truth as references.");

  auto trainer = py::class_<AdalineTrainer>(m, "AdalineTrainer", "The Widrow-Hoff trainer, eq. (21).");
  trainer
      .def(py::init([](const py::object& options, const py::kwargs& fields) {
             return AdalineTrainer(options_from<TrainingOptions>(options, fields));
           }),
           py::arg("options") = py::none())
      .def(
          "train",
          [](const AdalineTrainer& t, const AdalineWeights& start, const TrainingSet& training,
             const TrainingSet& validation, const std::optional<std::function<void(py::dict)>>& progress) {
            AdalineWeights weights = start;
            ProgressCallback callback;
            if (progress) {
              callback = [&progress](const TrainingProgress& p) {
                py::gil_scoped_acquire acquire;
                (*progress)(progress_dict(p));
              };
            }
            TrainingResult r;
            {
              py::gil_scoped_release release;
              r = t.train(weights, training, validation, callback);
            }
            return py::make_tuple(weights, r);
          },
          py::arg("weights"), py::arg("training"), py::arg("validation"), py::arg("progress") = py::none(),
          "Trains a copy of `weights` (3 x K); returns (weights, TrainingResult). progress(dict) after each "
          "epoch.")
      .def_property_readonly("options", [](const AdalineTrainer& t) { return t.options(); });

  m.def(
       "mean_squared_error",
       [](const AdalineWeights& w, const TrainingSet& set, const py::iterable& neurons) {
         return mean_squared_error(w, set, parse_neurons(neurons, "neurons"));
       },
       py::arg("weights"), py::arg("set"),
       py::arg("neurons") = py::make_tuple("alpha_p", "alpha_c", "alpha_s"))
      .def(
          "noise_floor",
          [](const AdalineWeights& w, const py::iterable& neurons, double sigma, double reference_variance) {
            return noise_floor(w, parse_neurons(neurons, "neurons"), sigma, reference_variance);
          },
          py::arg("weights"), py::arg("neurons"), py::arg("sigma"), py::arg("reference_variance") = 0.0)
      .def(
          "oscillation_leakage",
          [](const Eigen::RowVectorXd& row, const OscillationBasis& basis, double dt) {
            return oscillation_leakage(row, basis, dt);
          },
          py::arg("row"), py::arg("basis"), py::arg("dt"),
          "Worst-case response of a weight row to a unit oscillation of `basis` (0 for the exact LS row).");

  auto file =
      py::class_<AdalineWeightsFile>(m, "WeightsFile", "An ADALINE weights file (formats/weights_json.hpp).");
  file.def(py::init([](const py::kwargs& fields) { return with_fields(AdalineWeightsFile{}, fields); }))
      .def_readwrite("nominal", &AdalineWeightsFile::nominal)
      .def_property(
          "init", [](const AdalineWeightsFile& f) { return std::string(to_string(f.init)); },
          [](AdalineWeightsFile& f, const std::string& v) { f.init = parse_weight_init(v, "init"); })
      .def_readwrite("training", &AdalineWeightsFile::training)
      .def_readwrite("training_windows", &AdalineWeightsFile::training_windows)
      .def_readwrite("validation_windows", &AdalineWeightsFile::validation_windows)
      .def_readwrite("result", &AdalineWeightsFile::result)
      .def_property(
          "weights", [](const AdalineWeightsFile& f) { return f.weights; },
          [](AdalineWeightsFile& f, const AdalineWeights& w) { f.weights = w; }, "3 x K")
      .def_property_readonly("window", &AdalineWeightsFile::window)
      .def("to_json", &weights_to_json)
      .def("save", &save_weights_json, py::arg("path"));
  declare_fields(
      file, {"nominal", "init", "training", "training_windows", "validation_windows", "result", "weights"});

  m.def(
       "load_weights",
       [](const std::filesystem::path& path, int window, double dt, double tolerance) {
         return load_weights_json(path, WeightsExpectation{window, dt, tolerance});
       },
       py::arg("path"), py::arg("window") = 0, py::arg("dt") = 0.0, py::arg("dt_relative_tolerance") = 1e-9,
       "Reads and checks a weights file (`accelid train -o`); window/dt = 0 accept any. WeightsFileError "
       "names "
       "the file and the field.")
      .def(
          "parse_weights",
          [](const std::string& text, const std::string& source, int window, double dt, double tolerance) {
            return parse_weights_json(text, source, WeightsExpectation{window, dt, tolerance});
          },
          py::arg("text"), py::arg("source") = "<string>", py::arg("window") = 0, py::arg("dt") = 0.0,
          py::arg("dt_relative_tolerance") = 1e-9)
      .def(
          "save_weights",
          [](const std::filesystem::path& path, const AdalineWeightsFile& f) { save_weights_json(path, f); },
          py::arg("path"), py::arg("file"), "Writes the file; the round trip through load_weights is exact.")
      .def("read_csv", &read_csv_columns, py::arg("path"), py::arg("columns") = py::none(),
           py::arg("skip_lines") = 0, py::arg("no_header") = false, py::arg("delimiter") = "auto",
           "Numeric CSV columns (all, or those named) as float64 arrays, read by the library's reader: empty "
           "cells are NaN, '#' lines are comments; CsvError names the file, line and column. skip_lines: "
           "leading lines skipped unread (a logger's preamble); no_header: no header line, the columns are "
           "'1', '2', ... or named in order by `columns`. delimiter: auto (detected on the first line: tab, "
           "';', "
           "',', else runs of spaces), comma, semicolon, tab or spaces; decimal commas are read under ';', "
           "tab "
           "and spaces. A column may be asked for by its 1-based number ('3') when no column has that name.")
      .def(
          "spectral_guess",
          [](const std::vector<double>& alpha, double dt, double min_periods) {
            SpectralGuessOptions o{.min_periods = min_periods};
            try {
              o.validate();
            } catch (const std::invalid_argument& e) { throw py::value_error(e.what()); }
            const SpectralGuess g = spectral_guess(alpha, dt, o);
            py::dict out;
            out["status"] = g.status;
            out["ok"] = g.ok();
            out["rate"] = g.rate;
            out["omega0"] = g.omega0;
            out["xi"] = g.xi;
            out["amplitude"] = g.amplitude;
            out["noise_std"] = g.noise_std;
            out["peak_ratio"] = g.peak_ratio;
            out["periods"] = g.periods;
            out["samples"] = g.samples;
            return out;
          },
          py::arg("alpha"), py::arg("dt"), py::arg("min_periods") = SpectralGuessOptions{}.min_periods,
          "The dominant oscillation of `alpha` (NaN = gap) from its periodogram, with no first guess "
          "(estimate/kernels/spectral_guess.hpp; the first guess of `accelid estimate --method adaptive` "
          "without --omega0): a dict of status, ok, rate, omega0, xi, amplitude, noise_std, peak_ratio, "
          "periods, "
          "samples.");
}

}  // namespace accelid::python
