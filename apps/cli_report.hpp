// apps/cli_report.hpp: what `accelid evaluate` and `accelid demo` share: the terminal progress line and the
// report directory (figures, JSON, report.md).
#pragma once

#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "accelid/evaluate/report.hpp"

namespace accelid::cli {

/// A progress callback that redraws one line on stderr and clears it when done == total; empty (no
/// output) when stderr is not a terminal, so logs and pipes stay clean.
/// `always` draws it even when stderr is not a terminal (under mpirun, whose ranks write to pipes).
std::function<void(int, int)> terminal_progress(const std::string& label, bool always = false);

/// CliError kExitIo when `dir` exists and is not a folder (a file, a FIFO, a device): checked before the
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
/// when complete (report.md last). File-system failures become CliError(kExitIo) naming the final path, with
/// a note that the earlier files are untouched; a figure problem (no gnuplot) is a note on stderr.
void write_report_directory(const std::filesystem::path& dir, EvaluationReport& report,
                            std::span<const std::string> evaluation_prefixes, const std::string& sweep_prefix,
                            const std::string& json_name, const std::string& extra_markdown = {});

}  // namespace accelid::cli
