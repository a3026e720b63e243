// accelid/evaluate/checkpoint.hpp: a resumable campaign's file of finished runs (`accelid evaluate
// --checkpoint FILE`).
//
// Format (text, one record per line, version 1):
//     accelid-checkpoint 1
//     setting KEY VALUE          one line per setting the per-run results depend on (campaign_settings)
//     end-of-header
//     run POINT R methods ...    one line per finished run: its RunResult (campaign.hpp, encode_run_text,
//                                doubles in hexadecimal floating point: exact), closed by " end"
// POINT is 0 for the main evaluation and 1..STEPS for a sweep's points; lines come in the order runs finished.
// The header is written to a temporary file and renamed, so a checkpoint either has a whole header or does not
// exist. Each run line is appended with one write and flushed, so a process killed at any moment leaves at
// most a last line without its newline: it is dropped (the file is cut back to the last newline) and that
// run is computed again. Any other malformed line is an error naming the line, found when the file is opened.
//
// Opening a checkpoint made for other settings is refused, naming the first setting that differs; the
// accelid version is one of the settings (another build may compute other numbers).
#pragma once

#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "accelid/evaluate/campaign.hpp"
#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/evaluate/sweep.hpp"

namespace accelid {

struct CampaignSetting {
  std::string key;
  std::string value;  ///< exact text (numbers in the shortest form that reads back exactly)
};

/// The settings the per-run results of `accelid evaluate` depend on: accelid version, every scenario key,
/// every method option, the methods, seed, runs, span, CRLB window and the sweep (if any). Thread and
/// process counts, outputs and the settling threshold are not among them: they change no per-run result.
std::vector<CampaignSetting> campaign_settings(const EvaluationSetup& setup,
                                               const std::vector<Method>& methods,
                                               const MonteCarloOptions& options, const SweepSpec* sweep);

/// The checkpoint cannot be created, read or written (the message names the file and the reason).
class CheckpointFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
/// The checkpoint belongs to other settings (the message names the first that differs).
class CheckpointMismatch : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};
/// A line of the checkpoint is malformed (the message names the file and the line).
class CheckpointFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Checkpoint final : public RunStore {
 public:
  /// Opens `path` for `settings`: reads it if it exists (checks the header, keeps its runs, drops a truncated
  /// last line), else creates it with the header. Throws the errors above.
  Checkpoint(std::filesystem::path path, std::vector<CampaignSetting> settings);
  ~Checkpoint() override;
  Checkpoint(const Checkpoint&) = delete;
  Checkpoint& operator=(const Checkpoint&) = delete;

  /// Runs read from the file when it was opened.
  std::size_t runs_read() const noexcept { return runs_read_; }
  /// True when a truncated last line was dropped on opening.
  bool dropped_truncated_line() const noexcept { return dropped_truncated_; }

  std::optional<RunResult> take(int point, int r) override;
  std::vector<int> stored_runs(int point) const override;
  void append(int point, int r, const RunResult& result) override;

 private:
  void read_existing(const std::string& content);
  void create();

  std::filesystem::path path_;
  std::vector<CampaignSetting> settings_;
  std::map<std::pair<int, int>, RunResult> stored_;  // read at opening: a bad line is found before any run
  std::FILE* file_ = nullptr;
  std::size_t runs_read_ = 0;
  bool dropped_truncated_ = false;
};

}  // namespace accelid
