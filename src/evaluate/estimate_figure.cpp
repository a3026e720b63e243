#include "accelid/evaluate/estimate_figure.hpp"

#include <sys/stat.h>

#include <fstream>
#include <optional>
#include <system_error>
#include <vector>

#include "accelid/formats/output_file.hpp"
#include "accelid/io/number_parse.hpp"

namespace accelid {

void draw_estimate_figure(const std::filesystem::path& figure, const std::string& keep_data,
                          const EstimatePlotData& data, const EstimatePlotOptions& options) {
  // The data and the script are made in a staging folder: in /tmp, removed at the end, or in --keep-data DIR,
  // whose files are renamed into DIR when complete. gnuplot draws the figure into a staging folder next to it,
  // renamed over the figure only when gnuplot succeeded: an earlier figure is never lost to a failed run.
  namespace fs = std::filesystem;
  const bool keep = !keep_data.empty();
  if (keep) {
    std::error_code ec;
    if (fs::exists(keep_data, ec) && !fs::is_directory(keep_data, ec))
      throw FileAccessError("--keep-data '" + keep_data + "': it is not a folder");
    fs::create_directories(keep_data, ec);
    if (ec) throw FileAccessError("--keep-data '" + keep_data + "': " + ec.message());
  }
  StagingFolder work(keep ? fs::path(keep_data) : fs::temp_directory_path(), "plot",
                     keep ? "the --keep-data folder '" + keep_data + "'" : "the plot's data");
  if (!keep) work.finish();  // nothing of it is kept: no note when it is removed
  const fs::path target = rename_target(figure);
  struct stat st {};
  const bool exists = ::stat(target.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode))
    throw FileAccessError("cannot write '" + figure.string() + "': it is a directory");
  const bool in_place =
      exists && !S_ISREG(st.st_mode);  // a FIFO or device: a live consumer, nothing to rename
  std::optional<StagingFolder> drawing;
  fs::path draw_to = figure;
  if (!in_place) {
    drawing.emplace(target.has_parent_path() ? target.parent_path() : fs::path("."),
                    target.filename().string(), "'" + figure.string() + "'");
    draw_to = drawing->path() / target.filename();
  }
  FigureResult result;
  try {
    result = write_estimate_figure(work.path(), figure, data, options, draw_to);
  } catch (const std::runtime_error& e) { throw FileAccessError(e.what()); }
  if (keep) {
    std::vector<std::string> names = result.data_files;
    if (fs::exists(work.path() / "gnuplot.log")) names.push_back("gnuplot.log");
    for (const std::string& name : names) work.publish(name, fs::path(keep_data) / name);
    work.finish();
  }
  if (!result.rendered && !keep) {
    // The log goes with the temporary folder: its first line is the message (80 bytes at most).
    std::ifstream log(work.path() / "gnuplot.log");
    std::string line;
    while (std::getline(log, line) && line.find_first_not_of(" \t\r") == std::string::npos) {}
    throw FileAccessError("no figure written to '" + figure.string() + "': gnuplot ('" + options.gnuplot +
                          "') failed" + (line.empty() ? std::string() : ": " + excerpt(line)) +
                          " (give --keep-data DIR to keep the script and its log)");
  }
  if (!result.rendered) {
    std::string message = result.message;
    if (keep) {  // gnuplot's message names the staging folder; its files are now in DIR
      const std::string staged = (work.path() / "").string(),
                        final_prefix = (fs::path(keep_data) / "").string();
      for (std::size_t at = 0; (at = message.find(staged, at)) != std::string::npos;
           at += final_prefix.size())
        message.replace(at, staged.size(), final_prefix);
    }
    throw FileAccessError("no figure written to '" + figure.string() + "': " + message +
                          (keep ? "" : " (give --keep-data DIR to keep the script and its log)"));
  }
  if (drawing) {
    drawing->publish(target.filename().string(), figure);
    drawing->finish();
  }
}

}  // namespace accelid
