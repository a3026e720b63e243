#include "accelid/pipeline/estimate_files.hpp"

#include "accelid/formats/input_stream.hpp"
#include "accelid/formats/output_file.hpp"

namespace accelid {
namespace {

/// The table written to an output file that is put in place when the last row is written.
class TableFile final : public EstimateRowSink {
 public:
  TableFile(const EstimateFiles& files, const std::vector<std::string>& columns)
      : file_(OutputFile::open(files.output, /*in_place=*/files.follow)),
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
                        const PipelineOptions& options, const std::function<bool()>& stop) {
  InputFile file(files.input, stop);
  SampleSource reader(file.stream(), file.name(), files.input_format, files.columns, files.dt, stop);
  const RowSinkFactory output = [&files](const std::vector<std::string>& columns) {
    return std::make_unique<TableFile>(files, columns);
  };
  if (files.smooth) {
    run_batch_pipeline(reader, factory, output, options);
  } else {
    run_pipeline(reader, factory, output, options);
  }
}

}  // namespace accelid
