#include "estimate_pipeline.hpp"

#include <unistd.h>

#include <iostream>

#include "cli_common.hpp"

namespace accelid::cli {
namespace {

/// The table written to an output file that is put in place when the last row is written.
class TableFile final : public EstimateRowSink {
 public:
  TableFile(const EstimateFiles& files, const std::vector<std::string>& columns)
      : file_(open_output(files.output, /*in_place=*/files.follow)),
        table_(file_.get(), files.output_format, files.follow, columns) {}
  void add(double value) override { table_.add(value); }
  void add(Status status) override { table_.add(status); }
  void end_row() override { table_.end_row(); }
  void finish() override {
    table_.finish();
    file_.commit();
  }

 private:
  OutputFile file_;
  EstimateTableWriter table_;
};

}  // namespace

void run_estimate_files(const EstimateFiles& files, const EstimatorFactory& factory,
                        const PipelineOptions& options) {
  stop_on_sigint();
  InputFile file(files.input);
  SampleSource reader(file.stream(), file.name(), files.input_format, files.columns, files.dt,
                      [] { return interrupted(); });
  const RowSinkFactory output = [&files](const std::vector<std::string>& columns) {
    return std::make_unique<TableFile>(files, columns);
  };
  if (files.smooth) {
    run_batch_pipeline(reader, factory, output, options);
  } else {
    run_pipeline(reader, factory, output, options);
  }
}

RunChecks::Listener stderr_warnings(bool quiet) {
  return [quiet](const std::string& text, bool counted) {
    if (!counted || !quiet) std::cerr << "accelid: warning: " << text << "\n";
  };
}

void print_summary(const RunChecks& checks, bool summary_flag, bool quiet) {
  if (quiet || !(summary_flag || ::isatty(STDERR_FILENO) == 1)) return;
  std::string text;
  for (const std::string& line : checks.summary_lines()) text += "accelid: summary: " + line + "\n";
  std::cerr << text;
}

}  // namespace accelid::cli
