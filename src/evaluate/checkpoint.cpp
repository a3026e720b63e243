#include "accelid/evaluate/checkpoint.hpp"

#include <cerrno>
#include <cmath>
#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>

#include "accelid/evaluate/report.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid {
namespace {

constexpr std::string_view kMagic = "accelid-checkpoint";
constexpr int kVersion = 2;
constexpr std::string_view kEndOfHeader = "end-of-header";
constexpr std::string_view kRunEnd = " end";

std::string join_methods(const std::vector<Method>& methods) {
  std::string out;
  for (const Method m : methods) {
    if (!out.empty()) out += ',';
    out += to_string(m);
  }
  return out;
}

std::string number_text(double value) {
  return std::isnan(value) ? std::string("default") : format_number(value);
}

bool parse_int(std::string_view text, int& value) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc{} && end == text.data() + text.size();
}

std::string_view next_token(std::string_view& rest) {
  const std::size_t space = rest.find(' ');
  const std::string_view token = rest.substr(0, space);
  rest = space == std::string_view::npos ? std::string_view{} : rest.substr(space + 1);
  return token;
}

}  // namespace

std::vector<CampaignSetting> campaign_settings(const EvaluationSetup& setup,
                                               const std::vector<Method>& methods,
                                               const MonteCarloOptions& options, const SweepSpec* sweep) {
  std::vector<CampaignSetting> out;
  out.push_back({"accelid_version", ACCELID_VERSION});
  for (const ScenarioSetting& s : scenario_settings(setup.scenario)) {
    out.push_back({"scenario." + s.key, s.text.empty() ? format_number(s.number) : s.text});
  }
  const MethodOptions& m = setup.methods;
  out.push_back({"method.window_periods", format_number(m.window_periods)});
  out.push_back({"method.kalman_q_r", format_number(m.kalman_q_r)});
  out.push_back({"method.adaptive_alpha_p_walk", format_number(m.adaptive_alpha_p_walk)});
  out.push_back({"method.adaline_records", std::to_string(m.adaline_records)});
  out.push_back({"method.adaline_stride", std::to_string(m.adaline_stride)});
  out.push_back({"method.adaline_epochs", std::to_string(m.adaline_epochs)});
  out.push_back({"method.adaline_gamma", format_number(m.adaline_gamma)});
  out.push_back({"method.adaline_validation", format_number(m.adaline_validation)});
  out.push_back({"method.adaline_seed", std::to_string(m.adaline_seed)});
  // The options of the methods' tables only where they differ from the default (sweep.hpp).
  for (const auto& [key, value] : changed_table_keys(m)) out.push_back({"method." + key, value});
  out.push_back({"methods", join_methods(methods)});
  out.push_back({"seed", std::to_string(options.base_seed)});
  out.push_back({"runs", std::to_string(options.runs)});
  out.push_back({"span_begin", number_text(options.span_begin)});
  out.push_back({"span_end", number_text(options.span_end)});
  out.push_back({"crlb_window_periods", format_number(options.crlb_window_periods)});
  out.push_back({"sweep",
                 sweep == nullptr ? std::string("none")
                                  : sweep->key + "=" + format_number(sweep->from) + ":" +
                         format_number(sweep->to) + ":" + std::to_string(sweep->steps)});
  return out;
}

Checkpoint::Checkpoint(std::filesystem::path path, std::vector<CampaignSetting> settings)
    : path_(std::move(path)), settings_(std::move(settings)) {
  std::error_code ec;
  const bool exists = std::filesystem::exists(path_, ec);
  if (exists) {
    std::ifstream in(path_, std::ios::binary);
    if (!in)
      throw CheckpointFileError("cannot read checkpoint '" + path_.string() + "': " + std::strerror(errno));
    std::ostringstream text;
    text << in.rdbuf();
    read_existing(text.str());
  } else {
    create();
  }
  file_ = std::fopen(path_.c_str(), "ab");
  if (file_ == nullptr) {
    throw CheckpointFileError("cannot append to checkpoint '" + path_.string() +
                              "': " + std::strerror(errno));
  }
}

Checkpoint::~Checkpoint() {
  if (file_ != nullptr) std::fclose(file_);
}

void Checkpoint::create() {
  std::string header = std::string(kMagic) + " " + std::to_string(kVersion) + "\n";
  for (const CampaignSetting& s : settings_) header += "setting " + s.key + " " + s.value + "\n";
  header += std::string(kEndOfHeader) + "\n";
  // Written aside and renamed: a checkpoint never exists with half a header.
  const std::filesystem::path temporary = path_.string() + ".tmp";
  std::FILE* f = std::fopen(temporary.c_str(), "wb");
  if (f == nullptr) {
    throw CheckpointFileError("cannot create checkpoint '" + path_.string() + "': " + std::strerror(errno));
  }
  const bool written = std::fwrite(header.data(), 1, header.size(), f) == header.size();
  const bool closed = std::fclose(f) == 0;
  std::error_code ec;
  if (written && closed) std::filesystem::rename(temporary, path_, ec);
  if (!written || !closed || ec) {
    std::filesystem::remove(temporary, ec);
    throw CheckpointFileError("cannot write checkpoint '" + path_.string() + "'");
  }
}

void Checkpoint::read_existing(const std::string& content) {
  const std::string where = "checkpoint '" + path_.string() + "'";
  std::size_t usable = content.size();
  if (!content.empty() && content.back() != '\n') {
    usable = content.rfind('\n');
    usable = usable == std::string::npos ? 0 : usable + 1;
  }
  std::size_t at = 0, line_number = 0;
  std::size_t setting = 0;
  bool header_done = false;
  while (at < usable) {
    const std::size_t end = content.find('\n', at);
    std::string_view line(content.data() + at, end - at);
    at = end + 1;
    ++line_number;
    const std::string line_where = where + " line " + std::to_string(line_number);
    if (line_number == 1) {
      std::string_view rest = line;
      int version = 0;
      if (next_token(rest) != kMagic || !parse_int(rest, version)) {
        throw CheckpointFormatError(line_where + ": not an accelid checkpoint (expected '" +
                                    std::string(kMagic) + " " + std::to_string(kVersion) + "')");
      }
      if (version != kVersion) {
        throw CheckpointMismatch(where + ": format version " + std::to_string(version) +
                                 ", this accelid reads " + std::to_string(kVersion));
      }
      continue;
    }
    if (!header_done) {
      if (line == kEndOfHeader) {
        if (setting < settings_.size()) {
          throw CheckpointMismatch(where + " was made for other options: it has no setting " +
                                   settings_[setting].key + " (here " + settings_[setting].value + ")");
        }
        header_done = true;
        continue;
      }
      std::string_view rest = line;
      if (next_token(rest) != "setting")
        throw CheckpointFormatError(line_where + ": expected 'setting KEY VALUE'");
      const std::string_view key = next_token(rest);
      if (setting >= settings_.size() || key != settings_[setting].key) {
        throw CheckpointMismatch(where + " was made for other options: setting " + std::string(key) +
                                 (setting < settings_.size()
                                      ? " where " + settings_[setting].key + " was expected"
                                      : " is not known here"));
      }
      if (rest != settings_[setting].value) {
        throw CheckpointMismatch(where + " was made for other options: " + std::string(key) + " = " +
                                 std::string(rest) + " there, " + settings_[setting].value + " here");
      }
      ++setting;
      continue;
    }
    std::string_view rest = line;
    int point = 0, r = 0;
    if (next_token(rest) != "run" || !parse_int(next_token(rest), point) || !parse_int(next_token(rest), r) ||
        point < 0 || r < 0 || rest.size() < kRunEnd.size() || !rest.ends_with(kRunEnd)) {
      throw CheckpointFormatError(line_where + ": expected 'run POINT R methods ... end'");
    }
    rest.remove_suffix(kRunEnd.size());
    // A run stored twice (two invocations on one file at once) keeps its first, identical, copy.
    RunResult run;
    try {
      run = decode_run_text(rest);
    } catch (const std::runtime_error& e) { throw CheckpointFormatError(line_where + ": " + e.what()); }
    if (stored_.emplace(std::pair{point, r}, std::move(run)).second) ++runs_read_;
  }
  if (!header_done)
    throw CheckpointFormatError(where + ": the header ends before '" + std::string(kEndOfHeader) + "'");
  if (usable < content.size()) {
    std::error_code ec;
    std::filesystem::resize_file(path_, usable, ec);
    if (ec) throw CheckpointFileError("cannot cut the truncated last line of " + where + ": " + ec.message());
    dropped_truncated_ = true;
  }
}

std::optional<RunResult> Checkpoint::take(int point, int r) {
  const auto it = stored_.find({point, r});
  if (it == stored_.end()) return std::nullopt;
  RunResult run = std::move(it->second);
  stored_.erase(it);
  return run;
}

std::vector<int> Checkpoint::stored_runs(int point) const {
  std::vector<int> out;
  for (auto it = stored_.lower_bound({point, 0}); it != stored_.end() && it->first.first == point; ++it) {
    out.push_back(it->first.second);
  }
  return out;
}

void Checkpoint::append(int point, int r, const RunResult& result) {
  std::string line = "run " + std::to_string(point) + " " + std::to_string(r) + " " + encode_run_text(result);
  line += kRunEnd;
  line += '\n';
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0) {
    throw CheckpointFileError("cannot append to checkpoint '" + path_.string() +
                              "': " + std::strerror(errno));
  }
}

}  // namespace accelid
