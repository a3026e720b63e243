// accelid plot: the figure of one `accelid estimate` output (evaluate/estimate_plot.hpp), drawn by gnuplot.
#include <filesystem>
#include <optional>

#include "accelid/evaluate/estimate_figure.hpp"
#include "cli_common.hpp"
#include "accelid/formats/estimate_file.hpp"

namespace accelid::cli {
namespace {

struct PlotFlags {
  std::string estimate;
  std::string input;
  std::string output;
  std::string units = "arcsec";
  std::string format = "auto";
  std::string columns;
  std::string time_col = "t", signal_col = "alpha";
  std::string title;
  std::string keep_data;
  std::string gnuplot = "gnuplot";
  int width = 1000;
  int height = 0;
  bool time_col_given = false, signal_col_given = false;  // not their defaults: given on the command line
};

void run_plot(const PlotFlags& f) {
  EstimatePlotOptions options;
  options.units = parse_angle_unit(f.units, "--units");
  options.width = f.width;
  options.height = f.height;
  options.title = f.title;
  options.gnuplot = f.gnuplot;
  try {
    options.validate();
  } catch (const std::invalid_argument& e) { throw CliError(kExitUsage, std::string("--") + e.what()); }
  std::filesystem::path figure = f.output;
  if (figure.empty()) figure = std::filesystem::path(f.estimate).replace_extension(".png");
  if (figure.extension() != ".png" && figure.extension() != ".svg") {
    throw CliError(kExitUsage, "-o '" + figure.string() + "': the figure's name must end in .png or .svg");
  }
  refuse_output_over_input(figure.string(), {f.estimate, f.input});
  if (!f.keep_data.empty()) {
    for (const char* name : {"plot.gp", "gnuplot.log"})
      refuse_output_over_input((std::filesystem::path(f.keep_data) / name).string(), {f.estimate, f.input},
                               "--keep-data");
  }
  if (!program_available(options.gnuplot)) {
    throw CliError(kExitIo,
                   "gnuplot ('" + options.gnuplot +
                       "') was not found, so the figure cannot be drawn: "
                       "install it (Debian: apt-get install gnuplot-nox) or give --gnuplot PROGRAM");
  }

  const TableFormat format = parse_table_format(f.format, f.estimate, "--format");
  // Options that would change nothing are refused, as estimate refuses another method's (option_owners.hpp).
  if (format == TableFormat::kCsv && !f.columns.empty()) {
    throw CliError(
        kExitUsage,
        "--columns is an option of a binary estimate (.npy, .f64); a CSV estimate names its columns "
        "in its header (remove it)");
  }
  for (const auto& [given, flag] :
       {std::pair{f.time_col_given, "--time-col"}, {f.signal_col_given, "--signal-col"}}) {
    if (given && f.input.empty())
      throw CliError(kExitUsage,
                     std::string(flag) +
                         " is an option of --input; without --input it is not used "
                         "(remove it, or give --input RECORD)");
  }
  const EstimateTable table = read_estimate_file(f.estimate, format, f.columns, [] { return interrupted(); });
  std::optional<PlotRecord> record;
  if (!f.input.empty()) {
    InputFile file(f.input);
    record = read_plot_record(file.stream(), file.name(), f.time_col, f.signal_col);
  }
  const EstimatePlotData data = estimate_plot_data(table, record ? &*record : nullptr, options);

  draw_estimate_figure(figure, f.keep_data, data, options);
}

}  // namespace

void add_plot_command(CLI::App& app) {
  auto f = std::make_shared<PlotFlags>();
  CLI::App* cmd = app.add_subcommand(
      "plot", "Draw an estimate (CSV, .npy, .f64): signal, alpha_P +-2 std, status strip, omega0/xi, accel");
  cmd->add_option("estimate", f->estimate, "The output of `accelid estimate` (.csv, .npy or .f64)")
      ->required();
  cmd->add_option("--input", f->input,
                  "The record the estimate was made from (CSV): adds the measured signal "
                  "and its alpha_p_true column");
  cmd->add_option("-o,--output", f->output,
                  "Figure file, .png or .svg (default: the estimate's name with .png)");
  cmd->add_option("--units", f->units, "Units of the angles (axis labels): rad | deg | arcsec")
      ->capture_default_str()
      ->check(CLI::IsMember({"rad", "deg", "arcsec"}));
  cmd->add_option("--format", f->format, "Format of the estimate: csv | npy | f64 | auto (by extension)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "csv", "f64", "npy"}));
  cmd->add_option(
      "--columns", f->columns,
      "Columns of a binary estimate: kalman | lsq | adaline | adaptive (the layout estimate writes for "
      "that method) or NAME,NAME,... (required for .f64)");
  cmd->add_option("--time-col", f->time_col, "Time column of the --input record")->capture_default_str();
  cmd->add_option("--signal-col", f->signal_col, "Signal column of the --input record")
      ->capture_default_str();
  cmd->add_option("--title", f->title, "Figure title (default: the estimate's file name)");
  cmd->add_option("--width", f->width,
                  "Figure width, pixels (also the decimation: min and max per pixel column)")
      ->capture_default_str();
  cmd->add_option("--height", f->height, "Figure height, pixels (default: by the number of panels)");
  cmd->add_option("--keep-data", f->keep_data,
                  "Keep the plotted data (plot_*.csv) and the script (plot.gp) in DIR");
  cmd->add_option("--gnuplot", f->gnuplot, "The gnuplot program")->capture_default_str();
  cmd->callback([f, cmd] {
    f->time_col_given = cmd->count("--time-col") > 0;
    f->signal_col_given = cmd->count("--signal-col") > 0;
    run_plot(*f);
  });
}

}  // namespace accelid::cli
