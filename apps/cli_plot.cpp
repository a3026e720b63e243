// accelid plot: the figure of one `accelid estimate` output (evaluate/estimate_plot.hpp), drawn by gnuplot.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <system_error>

#include "accelid/evaluate/estimate_plot.hpp"
#include "cli_common.hpp"
#include "estimate_io.hpp"
#include "estimate_pipeline.hpp"
#include "input_stream.hpp"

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
};

/// The column layouts `accelid estimate --method M` writes (estimate_pipeline.hpp's estimate_columns).
std::vector<std::string> method_layout(const std::string& method) {
  return estimate_columns(PipelineOptions{}, method_outputs(parse_method(method)));
}

constexpr const char* kMethods[] = {"kalman", "lsq", "adaline", "adaptive"};

std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    out.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (out.back().empty()) throw CliError(kExitUsage, "--columns '" + text + "': an empty column name");
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

/// --columns: a method name (its layout) or NAME,NAME,... For .npy without --columns, the layout whose
/// column count is the file's, when exactly one has it.
std::vector<std::string> binary_columns(const PlotFlags& f, TableFormat format) {
  if (!f.columns.empty()) {
    for (const char* m : kMethods)
      if (f.columns == m) return method_layout(m);
    return split_names(f.columns);
  }
  if (format == TableFormat::kF64) {
    throw CliError(kExitUsage,
                   f.estimate +
                       ": a raw float64 file does not say how many columns it has: give "
                       "--columns (kalman, lsq, adaline, adaptive, or the names, e.g. t,alpha_p,...,status)");
  }
  InputFile file(f.estimate);
  const std::size_t count = read_npy_header(file.stream(), file.name()).columns;
  std::vector<std::string> match;
  std::string known;
  for (const char* m : kMethods) {
    const auto layout = method_layout(m);
    known += std::string(known.empty() ? "" : ", ") + m + " " + std::to_string(layout.size());
    if (layout.size() == count && (match.empty() || match == layout)) {
      match = layout;
    } else if (layout.size() == count) {
      match = {};
      break;
    }
  }
  if (match.empty()) {
    throw CliError(kExitUsage,
                   f.estimate + ": " + std::to_string(count) +
                       " columns match no single layout of "
                       "`accelid estimate` (" +
                       known + " columns): give --columns");
  }
  return match;
}

/// A private directory for the data and the script, removed at the end (unless --keep-data names one).
class WorkDirectory {
 public:
  explicit WorkDirectory(const std::string& keep) {
    if (!keep.empty()) {
      path_ = keep;
      return;
    }
    std::string pattern = (std::filesystem::temp_directory_path() / "accelid-plot-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw CliError(
          kExitIo,
          "cannot create a temporary directory in " + std::filesystem::temp_directory_path().string());
    }
    path_ = pattern;
    remove_ = true;
  }
  ~WorkDirectory() {
    std::error_code ec;
    if (remove_) std::filesystem::remove_all(path_, ec);
  }
  WorkDirectory(const WorkDirectory&) = delete;
  WorkDirectory& operator=(const WorkDirectory&) = delete;
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
  bool remove_ = false;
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
  if (!program_available(options.gnuplot)) {
    throw CliError(kExitIo,
                   "gnuplot ('" + options.gnuplot +
                       "') was not found, so the figure cannot be drawn: "
                       "install it (Debian: apt-get install gnuplot-nox) or give --gnuplot PROGRAM");
  }

  const TableFormat format = parse_table_format(f.format, f.estimate, "--format");
  EstimateTable table;
  if (format == TableFormat::kCsv) {
    InputFile file(f.estimate);
    table = read_estimate_csv(file.stream(), file.name());
  } else {
    const std::vector<std::string> names = binary_columns(f, format);
    InputFile file(f.estimate);
    table =
        read_estimate_binary(file.stream(), file.name(),
                             format == TableFormat::kNpy ? BinaryLayout::kNpy : BinaryLayout::kRawF64, names);
  }
  std::optional<PlotRecord> record;
  if (!f.input.empty()) {
    InputFile file(f.input);
    record = read_plot_record(file.stream(), file.name(), f.time_col, f.signal_col);
  }
  const EstimatePlotData data = estimate_plot_data(table, record ? &*record : nullptr, options);
  WorkDirectory work(f.keep_data);
  FigureResult result;
  try {
    result = write_estimate_figure(work.path(), figure, data, options);
  } catch (const std::runtime_error& e) { throw CliError(kExitIo, e.what()); }
  if (!result.rendered) {
    throw CliError(kExitIo,
                   "no figure written to '" + figure.string() + "': " + result.message +
                       (f.keep_data.empty() ? " (give --keep-data DIR to keep the script and its log)" : ""));
  }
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
  cmd->callback([f] { run_plot(*f); });
}

}  // namespace accelid::cli
