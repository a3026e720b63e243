// accelid/evaluate/report_directory.hpp: the report directory of an evaluation (figures, JSON, report.md),
// written as a set so that a failed run leaves an earlier report as it was.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "accelid/evaluate/report.hpp"

namespace accelid {

/// FileAccessError (formats/output_file.hpp) when `dir` exists and is not a folder (a file, a FIFO, a device): checked before the
/// run, so that the user does not wait for a report that cannot be written.
void require_report_folder(const std::filesystem::path& dir);

/// Every file write_report_directory() may write (relative to the folder), for refusing an output over an
/// input before the run.
std::vector<std::string> report_directory_files(std::span<const std::string> evaluation_prefixes,
                                                const std::string& sweep_prefix, bool sweep,
                                                const std::string& json_name);

/// Writes the figures of each evaluation (file-name prefix `evaluation_prefixes[k]` for evaluation k), the
/// sweep's figures (prefix `sweep_prefix`), `json_name` and report.md into `dir`, recording the figures in
/// `report`. Everything is made in a staging folder `dir/.report.accelid-XXXXXX` and renamed into `dir`
/// when complete (report.md last). File-system failures are FileAccessError naming the final path, with
/// a note that the earlier files are untouched; a figure problem (no gnuplot) is
/// left in `report.figure_message` (naming the final paths) for the caller to show.
void write_report_directory(const std::filesystem::path& dir, EvaluationReport& report,
                            std::span<const std::string> evaluation_prefixes, const std::string& sweep_prefix,
                            const std::string& json_name, const std::string& extra_markdown = {});

}  // namespace accelid
