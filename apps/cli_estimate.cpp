// accelid estimate: streams a CSV (t, alpha) through one estimator and writes one row per input row.
#include <sys/stat.h>

#include <array>
#include <map>
#include <optional>
#include <set>

#include "accel_options.hpp"
#include "cli_common.hpp"
#include "estimate_pipeline.hpp"
#include "option_owners.hpp"
#include "accelid/estimate/option_tables.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/pipeline/estimator_recipe.hpp"

namespace accelid::cli {
namespace {

struct EstimateFlags {
  std::string method = "kalman";
  std::string input = "-";
  std::string output = "-";
  std::optional<double> dt;
  std::string equilibrium = "stable";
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
  // The estimator (pipeline/estimator_recipe.hpp): every field of a table (estimate/option_tables.hpp) is a
  // flag, set in recipe.settings by the generated options (add_table_options); the recipe's own members are
  // the flags with a meaning of their own on the command line.
  EstimatorRecipe recipe;
  // adaline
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

char parse_delimiter(const std::string& text, std::string_view flag) {
  if (text == "auto") return '\0';
  if (text == "comma") return ',';
  if (text == "semicolon") return ';';
  if (text == "tab") return '\t';
  if (text == "spaces") return ' ';
  throw CliError(kExitUsage,
                 std::string(flag) + " '" + text + "': use auto, comma, semicolon, tab or spaces");
}

void run_estimate(const EstimateFlags& f) {
  refuse_output_over_input(f.output, {f.input, f.recipe.weights});
  // A regular file is read to its end and the run stops there: --follow would suggest it waits for more.
  struct stat st {};
  if (f.follow && f.input != "-" && ::stat(f.input.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    throw CliError(kExitUsage,
                   "--follow with a regular file ('" + f.input +
                       "'): a file is read to its end, not "
                       "followed; to follow a growing file use `tail -f " +
                       f.input + " | accelid estimate --follow ... -`");
  }
  EstimatorRecipe recipe = f.recipe;
  recipe.method = parse_method(f.method, "--method");
  recipe.equilibrium = parse_equilibrium(f.equilibrium, "--equilibrium");
  check_signal_units(recipe.units, recipe.signal_scale, recipe.sigma.has_value(), f.method);
  if (recipe.method == Method::kAdaline && recipe.weights.empty())
    throw CliError(kExitUsage, "--method adaline needs --weights FILE (made by `accelid train`)");
  // The start-up's first guess from the data (startup_guess.hpp) holds the first rows; a signal that is not
  // an angle runs in radians, its rows in the input's units (signal_units.hpp).
  const RecipeRun run = prepare_estimator(recipe, stderr_warnings(f.quiet));
  const EstimatorFactory factory = [&recipe, &run](double dt) -> std::unique_ptr<Estimator> {
    if (recipe.method == Method::kAdaline) require_readable_file(recipe.weights);
    try {
      return run.factory(dt);
    } catch (const std::invalid_argument& e) {
      // The library names its fields (q_r = -1 ...); the user typed flags (--q-r).
      throw std::invalid_argument(with_flag_names(e.what(), estimate_field_flags()));
    }
  };
  PipelineOptions options;
  EstimateFiles files;
  files.input = f.input;
  files.output = f.output;
  files.follow = f.follow;
  files.smooth = recipe.smooth;
  options.checks = run.checks.get();
  options.prefix = run.held_rows(f.follow);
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
  options.accel = acceleration_model_from(f.accel, recipe.angle_units());
  if (options.accel && run.scale) {
    throw CliError(kExitUsage,
                   "--units " + recipe.units +
                       ": the acceleration columns need the signal as an angle "
                       "(--units rad, deg or arcsec)");
  }
  if (recipe.smooth) {
    if (f.method != "adaptive") throw CliError(kExitUsage, "--smooth is for --method adaptive");
  } else if (f.method == "adaline" && f.adapt) {
    files.columns.reference = split_reference_columns(f.reference_cols);
    options.reference_input = true;
  }
  run_estimate_until_sigint(files, factory, options);
  run.checks->finish();
  print_summary(*run.checks, f.summary, f.quiet);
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
  cmd->add_option("--omega0", f->recipe.omega0,
                  "w0 of the element, rad/s (adaptive: a first guess, optional)");
  cmd->add_option("--xi", f->recipe.xi, "Damping xi, 1/s (adaptive: a first guess, optional)");
  cmd->add_option("--dt", f->dt, "Sampling interval, s (default: from the time stamps)");
  cmd->add_option("--sigma", f->recipe.sigma, "Sensor noise std, signal units (default: 1 arcsec)");
  cmd->add_option("--equilibrium", f->equilibrium, "stable | unstable")
      ->capture_default_str()
      ->check(CLI::IsMember({"stable", "unstable"}));
  cmd->add_option(
         "--units", f->recipe.units,
         "Units of the signal: rad | deg | arcsec | linear (a sensor of unknown scale: small angles, "
         "no sin(alpha)) | NAME with --signal-scale (e.g. V)")
      ->capture_default_str();
  cmd->add_option("--signal-scale", f->recipe.signal_scale,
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
  lsq->add_option("--window", f->recipe.window, "Window K, samples (default: 2 periods)");
  lsq->add_option("--window-s", f->recipe.window_s, "Window, seconds");
  lsq->add_option("--window-periods", f->recipe.window_periods, "Window, damped periods");
  auto* adaptive = cmd->add_option_group(
      "adaptive",
      "--method adaptive (--omega0/--xi are optional first guesses: without them the data decide)");
  adaptive->add_flag("--smooth", f->recipe.smooth, "Fixed-interval (RTS) smoothing of the whole record");
  adaptive
      ->add_option("--memory", f->recipe.memory,
                   "alpha_P memory: finite (follows changes) | whole (growing, stationary records)")
      ->capture_default_str()
      ->check(CLI::IsMember({"finite", "whole"}));
  adaptive->add_option("--memory-periods", f->recipe.memory_periods,
                       "alpha_P memory, damped periods (default 2)");
  adaptive->add_option("--memory-s", f->recipe.memory_s, "alpha_P memory, seconds");
  adaptive->add_option("--startup-s", f->recipe.startup_s,
                       "Start-up window, s (default: 2 periods of the first guess, which without --omega0 "
                       "is the data's dominant frequency)");
  auto* window_fit = cmd->add_option_group(
      "window-fit",
      "--method window-fit (--omega0/--xi are first guesses; --window, --window-s, --window-periods, "
      "--outlier-gate as above)");
  auto* adaline = cmd->add_option_group("adaline", "--method adaline");
  adaline->add_option("--weights", f->recipe.weights, "Weights JSON from `accelid train`");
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
      table_options.add(rows.subspan(static_cast<std::size_t>(&row - rows.data()), 1),
                        options_of(f->recipe.settings, rows), kFlagsByHand, general ? "" : to_string(m));
    }
  });
  table_options.add(kAdaptiveFitNested, f->recipe.settings.adaptive, "adaptive");
  table_options.add(kWindowFitSearchNested, f->recipe.settings.window_fit, "window-fit");
  table_options.declare(*cmd, groups, {"--diffuse"});
  add_accel_options(*cmd, f->accel);
  cmd->callback([f, cmd] {
    refuse_foreign_options(*cmd, f->method, kEstimateOptionOwners);
    run_estimate(*f);
  });
}

}  // namespace accelid::cli
