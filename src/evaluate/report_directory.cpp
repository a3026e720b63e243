#include "accelid/evaluate/report_directory.hpp"

#include <algorithm>
#include <cassert>

#include "accelid/evaluate/figures.hpp"
#include "accelid/formats/output_file.hpp"

namespace accelid {

namespace {

void add_figures(EvaluationReport& report, const FigureResult& figures) {
  report.figures.insert(report.figures.end(), figures.figures.begin(), figures.figures.end());
  if (report.figure_message.empty()) report.figure_message = figures.message;
}

}  // namespace

void require_report_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec)) {
    throw FileAccessError("cannot write the report into '" + dir.string() + "': it is not a folder");
  }
}

std::vector<std::string> report_directory_files(std::span<const std::string> evaluation_prefixes,
                                                const std::string& sweep_prefix, bool sweep,
                                                const std::string& json_name) {
  std::vector<std::string> out;
  for (const std::string& prefix : evaluation_prefixes) {
    for (auto& f : evaluation_figure_files(prefix)) out.push_back(std::move(f));
  }
  if (sweep) {
    for (auto& f : sweep_figure_files(sweep_prefix)) out.push_back(std::move(f));
  }
  out.push_back(json_name);
  out.push_back("report.md");
  return out;
}

void write_report_directory(const std::filesystem::path& dir, EvaluationReport& report,
                            std::span<const std::string> evaluation_prefixes, const std::string& sweep_prefix,
                            const std::string& json_name, const std::string& extra_markdown) {
  namespace fs = std::filesystem;
  assert(evaluation_prefixes.size() >= report.evaluations.size());
  const std::string shown = "'" + dir.string() + "'";
  std::error_code ec;
  require_report_folder(dir);
  std::string staged;  // the staging folder's path + '/', named as `dir` in messages
  const auto as_final = [&](std::string text) {
    const std::string final_prefix = (dir / "").string();
    for (std::size_t at = 0; !staged.empty() && (at = text.find(staged, at)) != std::string::npos;) {
      text.replace(at, staged.size(), final_prefix);
      at += final_prefix.size();
    }
    return text;
  };
  try {
    fs::create_directories(dir);
    // Everything is made in a staging folder inside `dir` (gnuplot too) and renamed into place once all of
    // it is complete: a failed or interrupted run leaves the earlier report as it was.
    StagingFolder staging(dir, "report", "the report in " + shown);
    staged = (staging.path() / "").string();
    for (std::size_t k = 0; k < report.evaluations.size(); ++k) {
      add_figures(report,
                  write_evaluation_figures(staging.path(), evaluation_prefixes[k], report.evaluations[k]));
    }
    if (report.sweep) add_figures(report, write_sweep_figures(staging.path(), sweep_prefix, *report.sweep));
    report.figure_message = as_final(report.figure_message);
    write_text_file(staging.path() / json_name, report_json(report));
    write_text_file(staging.path() / "report.md", markdown_report(report) + extra_markdown);
    // report.md last (the JSON before it): a report.md in place lists files that are all in place.
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(staging.path())) {
      const std::string name = entry.path().filename().string();
      if (name != json_name && name != "report.md") names.push_back(name);
    }
    std::sort(names.begin(), names.end());
    names.push_back(json_name);
    names.push_back("report.md");
    // A folder in the way fails before any file is replaced, not half-way.
    for (const std::string& name : names) {
      if (fs::is_directory(dir / name, ec))
        throw FileAccessError("cannot write '" + (dir / name).string() + "': it is a directory");
    }
    for (const std::string& name : names) staging.publish(name, dir / name);
    staging.finish();
    // A figure of an earlier run that this run did not draw (no gnuplot, no sweep now) would pass for this
    // run's: it goes. Only the names this command writes are touched.
    for (const std::string& name : report_directory_files(
             evaluation_prefixes.first(report.evaluations.size()), sweep_prefix, true, json_name)) {
      const bool figure = name.ends_with(".png") || name.ends_with(".svg");
      if (figure && std::find(names.begin(), names.end(), name) == names.end() &&
          fs::is_regular_file(fs::symlink_status(dir / name, ec)))
        fs::remove(dir / name, ec);
    }
  } catch (const std::runtime_error& e) { throw FileAccessError(as_final(e.what())); }
}

}  // namespace accelid
