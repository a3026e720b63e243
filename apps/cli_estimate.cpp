// accelid estimate: streams a CSV (t, alpha) through one estimator and writes one row per input row.
#include <sys/stat.h>

#include <fstream>
#include <iostream>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <type_traits>
#include <tuple>

#include "accel_options.hpp"
#include "cli_common.hpp"
#include "estimate_pipeline.hpp"
#include "option_owners.hpp"
#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/estimate/option_tables.hpp"
#include "accelid/estimate/registry.hpp"
#include "accelid/formats/weights_json.hpp"
#include "accelid/pipeline/checked_estimator.hpp"
#include "accelid/pipeline/run_checks.hpp"
#include "accelid/pipeline/signal_units.hpp"
#include "accelid/pipeline/startup_guess.hpp"

namespace accelid::cli {
namespace {

struct EstimateFlags {
  std::string method = "kalman";
  std::string input = "-";
  std::string output = "-";
  std::optional<double> omega0, xi, dt;
  double sigma_arcsec_default = 1.0;
  std::optional<double> sigma;
  std::string equilibrium = "stable";
  std::string units = "arcsec";
  std::optional<double> signal_scale;  // --units NAME: radians per NAME (scaled_estimator.hpp)
  double input_scale = 1.0;  // radians per unit of the input rows, for the start-up guess (in_radians)
  std::string time_col = "t", signal_col = "alpha";
  std::size_t skip_lines = 0;  // CSV layout (csv_reader.hpp): a logger's preamble, headerless data
  bool no_header = false;
  std::string delimiter = "auto";
  bool follow = false;
  double time_jitter = kDefaultTimeJitter;  // time stamps (sample_clock.hpp, docs/time-stamps.md)
  std::string sample_times = "actual";
  std::string stamp = "sample";
  std::string input_format = "auto", output_format = "auto";  // estimate_io.hpp
  bool summary = false, quiet = false;
  // The options of each method: every field of a table (estimate/option_tables.hpp) is a flag, set here by
  // the generated options (add_table_options); the flags below have a meaning of their own on the command
  // line and are applied by the *_options() builders.
  KalmanFilter::Options kalman;
  SlidingLsq::Options lsq;
  Adaline::Options adaline;
  AdaptiveEkf::Options adaptive;
  WindowFit::Options window_fit;
  // lsq, window-fit, adaline: the window in samples, seconds or periods (one of them)
  std::optional<int> window;
  std::optional<double> window_s, window_periods;
  // adaptive
  bool smooth = false;
  std::optional<double> memory_periods, memory_s;
  std::string memory = "finite";
  std::optional<double> startup_s;  // start-up window, s (default: startup_periods of the first guess)
  // adaline
  std::string weights;
  bool adapt = false;
  std::string reference_cols = "alpha_p_true,alpha_c_true,alpha_s_true";
  AccelerationSpec accel;  // every method: accel, accel_std columns (accel_options.hpp)
};

/// Flags of the tables declared by hand: their value is not the member's (--sigma's "not given" per
/// method, the window in samples, seconds or periods, the adaptive memory's exclusive forms).
const std::set<std::string> kFlagsByHand{"--sigma", "--window", "--window-periods", "--memory-periods",
                                         "--memory-s"};

std::array<std::string, 3> split_reference_columns(const std::string& text) {
  std::array<std::string, 3> out{};
  std::size_t i = 0, start = 0;
  while (i < 3) {
    const auto comma = text.find(',', start);
    out[i++] = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

OscillatorParameters parameters_from(const EstimateFlags& f, double dt) {
  if (!f.omega0 || !f.xi) {
    throw CliError(
        kExitUsage,
        "--method " + f.method + " needs --omega0 and --xi (the element's w0, rad/s, and xi, 1/s)");
  }
  OscillatorParameters p{.omega0 = *f.omega0,
                         .xi = *f.xi,
                         .dt = dt,
                         .equilibrium = parse_equilibrium(f.equilibrium, "--equilibrium"),
                         .units = parse_angle_unit(f.units, "--units")};
  p.validate();
  return p;
}

double sigma_in_units(const EstimateFlags& f, const OscillatorParameters& p) {
  return f.sigma ? *f.sigma : arcsec_to_units(f.sigma_arcsec_default, p.units);
}

int lsq_window(const EstimateFlags& f, const OscillatorParameters& p) {
  const int given = (f.window ? 1 : 0) + (f.window_s ? 1 : 0) + (f.window_periods ? 1 : 0);
  if (given > 1) throw CliError(kExitUsage, "give only one of --window, --window-s, --window-periods");
  if (f.window_s) return lsq_window_from_seconds(p, *f.window_s);
  if (f.window_periods) return lsq_window_from_periods(p, *f.window_periods);
  if (f.window) return *f.window;
  return lsq_window_from_periods(p, 2.0);  // docs/theory.md 4.2: a 2-period window
}

AdaptiveEkf::Options adaptive_options(const EstimateFlags& f) {
  AdaptiveEkf::Options o = f.adaptive;
  o.noise_std = f.sigma ? *f.sigma : 0.0;  // not given: the robust std of the start-up fit's residuals
  if (f.memory_periods && f.memory_s)
    throw CliError(kExitUsage, "give only one of --memory-periods, --memory-s");
  o.memory_whole = o.memory_whole || f.memory == "whole";
  if (o.memory_whole && (f.memory_periods || f.memory_s)) {
    throw CliError(kExitUsage, "--memory whole has no length: drop --memory-periods / --memory-s");
  }
  if (f.memory_periods) {
    if (!(*f.memory_periods > 0.0 && std::isfinite(*f.memory_periods)))
      throw CliError(kExitUsage, "--memory-periods must be > 0 (damped periods of the first guess)");
    o.memory_periods = *f.memory_periods;
  }
  if (f.memory_s) {
    if (!(*f.memory_s > 0.0 && std::isfinite(*f.memory_s)))
      throw CliError(kExitUsage, "--memory-s must be > 0 s");
    o.memory_s = *f.memory_s;
  }
  // Range errors name the flag through estimate_field_flags() (validate() names the field).
  return o;
}

KalmanFilter::Options kalman_options(const EstimateFlags& f, const OscillatorParameters& p,
                                     RunChecks& checks) {
  KalmanFilter::Options o = f.kalman;
  if (o.model == StateModel::kPrecessionAzimuth && p.equilibrium == Equilibrium::kUnstable) {
    checks.warn("model",
                "--model precession-azimuth near the unstable equilibrium is anti-damped "
                "(alpha'' - 2 xi alpha' - w0^2 alpha = 0), not equation (1); --model precession "
                "(damping in tilt) or ode fit equation (1)");
  }
  o.sigma = sigma_in_units(f, p);
  return o;
}

SlidingLsq::Options lsq_options(const EstimateFlags& f, const OscillatorParameters& p) {
  SlidingLsq::Options o = f.lsq;
  o.window = lsq_window(f, p);
  o.sigma = sigma_in_units(f, p);
  return o;
}

WindowFit::Options window_fit_options(const EstimateFlags& f, const OscillatorParameters& p) {
  WindowFit::Options o = f.window_fit;
  o.window = lsq_window(f, p);  // the LSQ's flags and default: 2 damped periods of the first guess
  return o;
}

/// Builds the estimator through the registry (estimate/registry.hpp) from the flags, once dt is known, and
/// tells the run checks the parameters, sigma and the method's memory.
EstimatorFactory make_factory(const EstimateFlags& f, const std::shared_ptr<RunChecks>& checks,
                              const std::shared_ptr<StartupGuess>& startup = nullptr) {
  const Method method = parse_method(f.method, "--method");
  if (method == Method::kAdaline && f.weights.empty())
    throw CliError(kExitUsage, "--method adaline needs --weights FILE (made by `accelid train`)");
  return [f, checks, method, startup](double dt) -> std::unique_ptr<Estimator> {
    EstimatorSettings settings;
    EstimateFlags guessed = f;  // --omega0/--xi, or the data's (startup_guess.hpp)
    if (startup) {
      std::tie(guessed.omega0, guessed.xi) = startup->first_guess(
          *checks, f.input_scale * radians_per_unit(parse_angle_unit(f.units, "--units")));
    }
    switch (method) {
      case Method::kKalman: {
        const OscillatorParameters p = parameters_from(f, dt);
        settings.kalman = kalman_options(f, p, *checks);
        return make_checked_estimator(method, p, settings, *checks);
      }
      case Method::kLsq: {
        const OscillatorParameters p = parameters_from(f, dt);
        settings.lsq = lsq_options(f, p);
        return make_checked_estimator(method, p, settings, *checks);
      }
      case Method::kAdaptive: {
        const OscillatorParameters p = parameters_from(guessed, dt);
        settings.adaptive = adaptive_options(f);
        if (startup)
          settings.adaptive.startup_periods = startup->window_periods(settings.adaptive.startup_periods);
        if (f.startup_s) settings.adaptive.startup_periods = startup_periods_from_seconds(*f.startup_s, p);
        return make_checked_estimator(method, p, settings, *checks, f.smooth);
      }
      case Method::kWindowFit: {
        const OscillatorParameters p = parameters_from(guessed, dt);
        settings.window_fit = window_fit_options(f, p);
        return make_checked_estimator(method, p, settings, *checks);
      }
      case Method::kAdaline: {
        require_readable_file(f.weights);
        // --window, if given, must match the file's K (a file made for another window is refused, naming it).
        const AdalineWeightsFile file =
            load_weights_json(f.weights, WeightsExpectation{.window = f.window.value_or(0), .dt = dt});
        Adaline::Options& o = settings.adaline;
        o = f.adaline;
        o.window = file.window();
        o.sigma = f.sigma ? *f.sigma : file.training.sigma_dk;
        if (f.units != to_string(file.nominal.units)) {
          throw CliError(kExitUsage,
                         "--units " + f.units + " differs from the weights file's units (" +
                             std::string(to_string(file.nominal.units)) + ")");
        }
        settings.adaline_weights = file.weights;
        return make_checked_estimator(method, file.nominal, settings, *checks);
      }
    }
    throw CliError(kExitUsage,
                   "--method '" + f.method + "': use kalman, lsq, adaline, adaptive or window-fit");
  };
}

// The library names its fields (q_r = -1 ...); the user typed flags (--q-r). A window given in seconds or
// periods is named by the flag that gave it.
[[noreturn]] void rethrow_with_flag_names(const EstimateFlags& f, const std::invalid_argument& e) {
  std::string message = with_flag_names(e.what(), estimate_field_flags());
  if (message.rfind("--window = ", 0) == 0 && (f.window_s || f.window_periods)) {
    message = (f.window_s ? "--window-s " + format_number(*f.window_s)
                          : "--window-periods " + format_number(*f.window_periods)) +
        " gives " + message.substr(2);
  }
  throw std::invalid_argument(message);
}

char parse_delimiter(const std::string& text, std::string_view flag) {
  if (text == "auto") return '\0';
  if (text == "comma") return ',';
  if (text == "semicolon") return ';';
  if (text == "tab") return '\t';
  if (text == "spaces") return ' ';
  throw CliError(kExitUsage,
                 std::string(flag) + " '" + text + "': use auto, comma, semicolon, tab or spaces");
}

/// The flags in signal units, in radians for a signal `radians_per_unit` times them (scaled_estimator.hpp).
EstimateFlags in_radians(const EstimateFlags& f, double radians_per_unit) {
  EstimateFlags g = f;
  g.units = "rad";
  g.input_scale = radians_per_unit;
  if (g.sigma) *g.sigma *= radians_per_unit;
  scale_signal_options(g.kalman, g.lsq, g.adaline, g.adaptive, g.window_fit, radians_per_unit);
  return g;
}

void run_estimate(const EstimateFlags& f) {
  refuse_output_over_input(f.output, {f.input, f.weights});
  // A regular file is read to its end and the run stops there: --follow would suggest it waits for more.
  struct stat st {};
  if (f.follow && f.input != "-" && ::stat(f.input.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    throw CliError(kExitUsage,
                   "--follow with a regular file ('" + f.input +
                       "'): a file is read to its end, not "
                       "followed; to follow a growing file use `tail -f " +
                       f.input + " | accelid estimate --follow ... -`");
  }
  auto checks = std::make_shared<RunChecks>(
      RunCheckSettings{.method = f.method,
                       .units = f.units == "linear" ? "(input units)" : f.units,
                       .linear_model = f.method != "adaptive",
                       .adaptive = f.method == "adaptive" || f.method == "window-fit"},
      stderr_warnings(f.quiet));
  // The start-up's first guess from the data (startup_guess.hpp): the first rows are held for it.
  // window-fit takes it when --omega0 or --xi is not given (with both, its first guess is theirs).
  const bool guessed = f.method == "adaptive" || (f.method == "window-fit" && !(f.omega0 && f.xi));
  const auto startup =
      guessed ? std::make_shared<StartupGuess>(f.omega0, f.xi, f.startup_s, f.method) : nullptr;
  try {
    check_signal_units(f.units, f.signal_scale, f.sigma.has_value(), f.method);
  } catch (const std::invalid_argument& e) { throw CliError(kExitUsage, e.what()); }
  const bool scaled = !is_angle_unit(f.units);
  // A signal that is not an angle: the estimator runs in radians, the rows stay in the input's units
  // (signal_units.hpp); --units linear takes its scale from the first rows.
  const auto scale = scaled ? std::make_shared<SignalScale>(f.units, f.signal_scale) : nullptr;
  const EstimatorFactory angle = scaled ? EstimatorFactory{} : make_factory(f, checks, startup);
  const EstimatorFactory factory = [&f, checks, startup, scale,
                                    angle](double dt) -> std::unique_ptr<Estimator> {
    try {
      if (!scale) return angle(dt);
      const EstimateFlags g = in_radians(f, scale->settle(*checks));
      return scale->wrap(make_factory(g, checks, startup)(dt), *checks);
    } catch (const std::invalid_argument& e) { rethrow_with_flag_names(f, e); }
  };
  PipelineOptions options;
  EstimateFiles files;
  files.input = f.input;
  files.output = f.output;
  files.follow = f.follow;
  files.smooth = f.smooth;
  options.checks = checks.get();
  // A live stream with a first guess is not held back (its rows are estimated as they arrive).
  options.prefix = held_rows_prefix(startup, !(f.follow && f.omega0), scale);
  files.columns.time = f.time_col;
  files.columns.signal = f.signal_col;
  files.columns.layout = {.skip_lines = f.skip_lines,
                          .no_header = f.no_header,
                          .delimiter = parse_delimiter(f.delimiter, "--delimiter")};
  files.dt = f.dt;
  if (!(f.time_jitter >= 0.0 && f.time_jitter < 0.5)) {
    throw CliError(kExitUsage,
                   "--time-jitter " + format_number(f.time_jitter) +
                       " is out of range: must be >= 0 and < 0.5 (a fraction of dt; 0 = strict)");
  }
  options.time_jitter = f.time_jitter;
  options.nominal_times = f.sample_times == "nominal";
  options.stamp_centroid = f.stamp == "centroid";
  files.input_format = parse_table_format(f.input_format, f.input, "--input-format");
  files.output_format = parse_table_format(f.output_format, f.output, "--output-format");
  if ((f.skip_lines > 0 || f.no_header || f.delimiter != "auto") && files.input_format != TableFormat::kCsv) {
    throw CliError(kExitUsage,
                   std::string(f.no_header            ? "--no-header"
                                   : f.skip_lines > 0 ? "--skip-lines"
                                                      : "--delimiter") +
                       " is for a CSV (text) input, not a binary one");
  }
  if (f.adapt && files.input_format != TableFormat::kCsv) {
    throw CliError(kExitUsage, "--adapt reads reference columns, which only a CSV input has");
  }
  options.accel = acceleration_model_from(f.accel, parse_angle_unit(scaled ? "rad" : f.units, "--units"));
  if (options.accel && scaled) {
    throw CliError(kExitUsage,
                   "--units " + f.units +
                       ": the acceleration columns need the signal as an angle "
                       "(--units rad, deg or arcsec)");
  }
  if (f.smooth) {
    if (f.method != "adaptive") throw CliError(kExitUsage, "--smooth is for --method adaptive");
  } else if (f.method == "adaline" && f.adapt) {
    files.columns.reference = split_reference_columns(f.reference_cols);
    options.reference_input = true;
  }
  run_estimate_until_sigint(files, factory, options);
  checks->finish();
  print_summary(*checks, f.summary, f.quiet);
}

}  // namespace

void add_estimate_command(CLI::App& app) {
  auto f = std::make_shared<EstimateFlags>();
  CLI::App* cmd =
      app.add_subcommand("estimate", "Estimate alpha_P, alpha_C, alpha_S sample by sample from a CSV");
  cmd->add_option("--method", f->method, "kalman | lsq | adaline | adaptive | window-fit")
      ->capture_default_str()
      ->check(CLI::IsMember({"kalman", "lsq", "adaline", "adaptive", "window-fit"}));
  cmd->add_option("input", f->input, "Input CSV ('-' = stdin)")->capture_default_str();
  cmd->add_option("-o,--output", f->output, "Output CSV ('-' = stdout)")->capture_default_str();
  cmd->add_option("--omega0", f->omega0, "w0 of the element, rad/s (adaptive: a first guess, optional)");
  cmd->add_option("--xi", f->xi, "Damping xi, 1/s (adaptive: a first guess, optional)");
  cmd->add_option("--dt", f->dt, "Sampling interval, s (default: from the time stamps)");
  cmd->add_option("--sigma", f->sigma, "Sensor noise std, signal units (default: 1 arcsec)");
  cmd->add_option("--equilibrium", f->equilibrium, "stable | unstable")
      ->capture_default_str()
      ->check(CLI::IsMember({"stable", "unstable"}));
  cmd->add_option(
         "--units", f->units,
         "Units of the signal: rad | deg | arcsec | linear (a sensor of unknown scale: small angles, "
         "no sin(alpha)) | NAME with --signal-scale (e.g. V)")
      ->capture_default_str();
  cmd->add_option("--signal-scale", f->signal_scale,
                  "--units NAME: radians per NAME, to give equation (1) its angle; outputs stay in NAME");
  cmd->add_option("--time-col", f->time_col, "Time column: its name, or its 1-based number")
      ->capture_default_str();
  cmd->add_option("--signal-col", f->signal_col,
                  "Signal column: its name, or its 1-based number (with --no-header and no --time-col: the "
                  "signal on the --dt grid)")
      ->capture_default_str();
  cmd->add_option("--time-jitter", f->time_jitter,
                  "Tolerance of the time stamps, a fraction of dt: a step within it of a whole number of "
                  "sampling intervals is accepted (0 = strict, 1e-3 of the step)")
      ->capture_default_str();
  cmd->add_option("--sample-times", f->sample_times,
                  "actual: methods that can (kalman) use each row's actual time step | nominal: every method "
                  "on the regular dt grid (time stamps that are noisy, sampling that is regular)")
      ->capture_default_str()
      ->check(CLI::IsMember({"actual", "nominal"}));
  cmd->add_option("--stamp", f->stamp,
                  "sample: the t column is the row's sample time | centroid: the time alpha_P refers to, "
                  "t_ref (lsq; NaN where there is no estimate)")
      ->capture_default_str()
      ->check(CLI::IsMember({"sample", "centroid"}));
  cmd->add_option("--skip-lines", f->skip_lines,
                  "CSV: skip this many leading lines, whatever they hold (a logger's preamble)")
      ->capture_default_str();
  cmd->add_flag("--no-header", f->no_header,
                "CSV without a header line: one column = the signal on the --dt grid, two = t, signal, more: "
                "choose with --time-col N --signal-col M");
  cmd->add_option(
         "--delimiter", f->delimiter,
         "CSV field delimiter: auto (detected on the first line: tab, ';', ',', else runs of spaces) | "
         "comma | semicolon | tab | spaces")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "comma", "semicolon", "tab", "spaces"}));
  cmd->add_flag("--follow", f->follow, "Flush every output row at once (live streams)");
  cmd->add_option(
         "--input-format", f->input_format,
         "csv | f64 (raw float64 samples, needs --dt) | npy ((N,) samples or (N, 2) t, alpha) | auto "
         "(by extension)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "csv", "f64", "npy"}));
  cmd->add_option("--output-format", f->output_format,
                  "csv | f64 | npy (the CSV columns as float64, status as its code) | auto (by extension)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "csv", "f64", "npy"}));
  cmd->add_flag(
      "--summary", f->summary,
      "End-of-run summary on stderr (rows per status, final alpha_P +- std, warnings); default: when "
      "stderr is a terminal");
  cmd->add_flag("--quiet", f->quiet, "No warnings and no summary on stderr");
  auto* kalman = cmd->add_option_group("kalman", "--method kalman");
  auto* lsq = cmd->add_option_group("lsq", "--method lsq");
  lsq->add_option("--window", f->window, "Window K, samples (default: 2 periods)");
  lsq->add_option("--window-s", f->window_s, "Window, seconds");
  lsq->add_option("--window-periods", f->window_periods, "Window, damped periods");
  auto* adaptive = cmd->add_option_group(
      "adaptive",
      "--method adaptive (--omega0/--xi are optional first guesses: without them the data decide)");
  adaptive->add_flag("--smooth", f->smooth, "Fixed-interval (RTS) smoothing of the whole record");
  adaptive
      ->add_option("--memory", f->memory,
                   "alpha_P memory: finite (follows changes) | whole (growing, stationary records)")
      ->capture_default_str()
      ->check(CLI::IsMember({"finite", "whole"}));
  adaptive->add_option("--memory-periods", f->memory_periods, "alpha_P memory, damped periods (default 2)");
  adaptive->add_option("--memory-s", f->memory_s, "alpha_P memory, seconds");
  adaptive->add_option("--startup-s", f->startup_s,
                       "Start-up window, s (default: 2 periods of the first guess, which without --omega0 "
                       "is the data's dominant frequency)");
  auto* window_fit = cmd->add_option_group(
      "window-fit",
      "--method window-fit (--omega0/--xi are first guesses; --window, --window-s, --window-periods, "
      "--outlier-gate as above)");
  auto* adaline = cmd->add_option_group("adaline", "--method adaline");
  adaline->add_option("--weights", f->weights, "Weights JSON from `accelid train`");
  adaline->add_flag("--adapt", f->adapt,
                    "Adapt the weights online from reference columns where they are present");
  adaline
      ->add_option("--reference-cols", f->reference_cols,
                   "Reference columns for --adapt (alpha_P,alpha_C,alpha_S)")
      ->capture_default_str();
  // Every other field of every method's Options: one flag each, from the option tables.
  TableOptions table_options;
  const std::map<std::string, CLI::App*> groups{{"kalman", kalman},
                                                {"lsq", lsq},
                                                {"adaline", adaline},
                                                {"adaptive", adaptive},
                                                {"window-fit", window_fit}};
  std::map<std::string, int> users;  // flag -> number of methods whose table has it
  visit_option_tables([&](Method, auto rows) {
    for (const auto& row : rows) ++users[std::string(row.flag)];
  });
  visit_option_tables([&](Method m, auto rows) {
    // A flag of every method is a general option; else it goes to the group of its first method.
    for (const auto& row : rows) {
      const bool general = users[std::string(row.flag)] == static_cast<int>(all_methods().size());
      table_options.add(rows.subspan(static_cast<std::size_t>(&row - rows.data()), 1), options_of(*f, rows),
                        kFlagsByHand, general ? "" : to_string(m));
    }
  });
  table_options.add(kAdaptiveFitNested, f->adaptive, "adaptive");
  table_options.add(kWindowFitSearchNested, f->window_fit, "window-fit");
  table_options.declare(*cmd, groups, {"--diffuse"});
  add_accel_options(*cmd, f->accel);
  cmd->callback([f, cmd] {
    refuse_foreign_options(*cmd, f->method, kEstimateOptionOwners);
    run_estimate(*f);
  });
}

}  // namespace accelid::cli
