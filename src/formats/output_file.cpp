#include "accelid/formats/output_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <utility>

#include "accelid/io/csv_writer.hpp"

namespace accelid {
namespace {

namespace fs = std::filesystem;

// Which name each stream was opened as, so that a WriteError (which carries the FILE*) can name it after the
// OutputFile is gone. The last registration of a FILE* wins (a FILE* is reused after fclose).
std::vector<std::pair<std::FILE*, std::string>>& names() {
  static std::vector<std::pair<std::FILE*, std::string>> registry;
  return registry;
}

std::vector<std::string>& notes() {
  static std::vector<std::string> pending;
  return pending;
}

void register_name(std::FILE* file, const std::string& name) { names().emplace_back(file, name); }

std::string in_quotes(const std::string& path) { return "'" + path + "'"; }

mode_t new_file_mode() {
  const mode_t mask = ::umask(0);
  ::umask(mask);
  return 0666 & ~mask;
}

[[noreturn]] void fail_write(const std::string& name, int error, const char* what) {
  throw FileAccessError("cannot write " + name + ": " + what + std::strerror(error));
}

}  // namespace

std::string output_name(std::FILE* stream) {
  if (stream == stdout) return "standard output";
  const auto& r = names();
  for (auto it = r.rbegin(); it != r.rend(); ++it)
    if (it->first == stream) return in_quotes(it->second);
  return "the output";
}

OutputFile OutputFile::open(const std::string& path, bool in_place) {
  OutputFile out;
  if (path.empty() || path == "-") {
    out.file_ = stdout;
    out.name_ = "standard output";
    return out;
  }
  out.name_ = path;
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode))
    throw FileAccessError("cannot write " + in_quotes(path) + ": it is a directory");
  if (in_place || (exists && !S_ISREG(st.st_mode))) {
    // A live consumer (FIFO, device, --follow): it needs the data as it comes, so there is nothing to rename.
    out.file_ = std::fopen(path.c_str(), "wb");
    if (out.file_ == nullptr)
      throw FileAccessError("cannot write " + in_quotes(path) + ": " + std::strerror(errno));
    register_name(out.file_, path);
    return out;
  }
  std::error_code ec;
  out.target_ = exists ? fs::canonical(path, ec).string() : path;
  if (ec) out.target_ = path;
  const fs::path target(out.target_);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string temp = (folder / ("." + target.filename().string() + ".accelid-XXXXXX")).string();
  int fd = -1;
  out.registration_ = Temporary::make_file(temp, fd);
  if (fd < 0) throw FileAccessError("cannot write " + in_quotes(path) + ": " + std::strerror(errno));
  // mkstemp makes the file 0600; the output gets the mode of the file it replaces, or the usual one.
  (void)::fchmod(fd, exists ? (st.st_mode & 07777) : new_file_mode());
  out.file_ = ::fdopen(fd, "wb");
  if (out.file_ == nullptr) {
    const int error = errno;
    ::close(fd);
    ::unlink(temp.c_str());
    throw FileAccessError("cannot write " + in_quotes(path) + ": " + std::strerror(error));
  }
  out.temp_ = std::move(temp);
  register_name(out.file_, path);
  return out;
}

OutputFile::OutputFile(OutputFile&& other) noexcept
    : file_(std::exchange(other.file_, nullptr)),
      name_(std::move(other.name_)),
      target_(std::move(other.target_)),
      temp_(std::move(other.temp_)),
      registration_(std::move(other.registration_)),
      committed_(other.committed_) {
  other.temp_.clear();
}

OutputFile& OutputFile::operator=(OutputFile&& other) noexcept {
  if (this != &other) {
    discard();
    file_ = std::exchange(other.file_, nullptr);
    name_ = std::move(other.name_);
    target_ = std::move(other.target_);
    temp_ = std::move(other.temp_);
    other.temp_.clear();
    registration_ = std::move(other.registration_);
    committed_ = other.committed_;
  }
  return *this;
}

OutputFile::~OutputFile() { discard(); }

void OutputFile::discard() noexcept {
  if (file_ == nullptr || committed_) return;
  if (file_ == stdout) {
    file_ = nullptr;
    return;
  }
  std::fclose(file_);
  file_ = nullptr;
  try {
    if (!temp_.empty()) {
      ::unlink(temp_.c_str());
      registration_.release();
      notes().push_back(in_quotes(name_) +
                        " was not written: the partial output (a temporary file next to it) was "
                        "removed; an earlier file of that name is untouched");
    } else {
      notes().push_back(in_quotes(name_) + " was written in place and is incomplete");
    }
  } catch (...) {
    // Out of memory for a note: the output is still discarded.
  }
}

void OutputFile::commit() {
  if (file_ == nullptr || committed_) return;
  if (file_ == stdout) {
    if (std::fflush(stdout) != 0) {
      if (errno == EPIPE) throw BrokenPipe();
      fail_write("standard output", errno, "");
    }
    committed_ = true;
    return;
  }
  std::FILE* file = std::exchange(file_, nullptr);
  int error = 0;
  const char* what = "";
  if (std::fflush(file) != 0) {
    error = errno;
  } else if (!temp_.empty() && ::fsync(::fileno(file)) != 0 && errno != EINVAL) {
    error = errno;  // durable before the rename, so that a crash cannot leave an empty file under the name
  }
  if (std::fclose(file) != 0 && error == 0) error = errno;
  if (error == 0 && !temp_.empty() && std::rename(temp_.c_str(), target_.c_str()) != 0) {
    error = errno;
    what = "cannot rename the temporary file into place: ";
  }
  if (error != 0) {
    if (!temp_.empty()) {
      ::unlink(temp_.c_str());
      registration_.release();
      throw FileAccessError("cannot write " + in_quotes(name_) + ": " + what + std::strerror(error) +
                            " (nothing was written under that name; an earlier file is untouched)");
    }
    fail_write(in_quotes(name_), error, what);
  }
  registration_.release();
  committed_ = true;
}

fs::path rename_target(const fs::path& path) {
  // Followed link by link (a dangling link too: its target is where the file goes), as rename(2) does not.
  fs::path at = path;
  std::error_code ec;
  for (int depth = 0; depth < 40 && fs::is_symlink(fs::symlink_status(at, ec)); ++depth) {
    const fs::path link = fs::read_symlink(at, ec);
    if (ec) break;
    at = link.is_absolute() ? link : at.parent_path() / link;
  }
  return at;
}

StagingFolder::StagingFolder(const fs::path& parent, const std::string& label, std::string what)
    : what_(std::move(what)) {
  std::string pattern =
      ((parent.empty() ? fs::path(".") : parent) / ("." + label + ".accelid-XXXXXX")).string();
  bool made = false;
  registration_ = Temporary::make_folder(pattern, made);
  if (!made) {
    throw FileAccessError("cannot write " + what_ + ": cannot create a temporary folder in " +
                          in_quotes(parent.empty() ? "." : parent.string()) + ": " + std::strerror(errno));
  }
  path_ = pattern;
}

StagingFolder::~StagingFolder() {
  std::error_code ec;
  fs::remove_all(path_, ec);
  registration_.release();
  if (finished_) return;
  try {
    if (published_ == 0) {
      notes().push_back(what_ + " was not written: the partial output (the temporary folder " +
                        in_quotes(path_.string()) + ") was removed; what was there before is untouched");
    } else {
      notes().push_back(what_ + " is incomplete: " + std::to_string(published_) +
                        " of its files were replaced before the failure, the others are as they were");
    }
  } catch (...) {
    // Out of memory for a note: the folder is still removed.
  }
}

void StagingFolder::publish(const std::string& name, const fs::path& target_path) {
  const fs::path from = path_ / name;
  const fs::path target = rename_target(target_path);
  const auto fail = [&](int error) {
    throw FileAccessError("cannot write " + in_quotes(target_path.string()) + ": " + std::strerror(error));
  };
  struct stat st {};
  if (::stat(target.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode))
      throw FileAccessError("cannot write " + in_quotes(target_path.string()) + ": it is a directory");
    if (S_ISREG(st.st_mode)) (void)::chmod(from.c_str(), st.st_mode & 07777);
  }
  const int fd = ::open(from.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(errno);
  // Durable before the rename, so that a crash cannot leave an empty file under the name.
  const bool synced = ::fsync(fd) == 0 || errno == EINVAL;
  const int sync_error = errno;
  ::close(fd);
  if (!synced) fail(sync_error);
  if (std::rename(from.c_str(), target.c_str()) != 0) fail(errno);
  ++published_;
}

void StagingFolder::finish() noexcept { finished_ = true; }

void refuse_output_over_input(const std::string& output, const std::vector<std::string>& inputs,
                              const std::string& flag) {
  if (output.empty() || output == "-") return;
  struct stat out {};
  const bool exists = ::stat(output.c_str(), &out) == 0;
  for (const std::string& input : inputs) {
    if (input.empty()) continue;
    struct stat in {};
    const bool is_stdin = input == "-";
    if ((is_stdin ? ::fstat(STDIN_FILENO, &in) : ::stat(input.c_str(), &in)) != 0 || !S_ISREG(in.st_mode))
      continue;
    bool same = exists && out.st_dev == in.st_dev && out.st_ino == in.st_ino;
    if (!exists && !is_stdin) {
      std::error_code ec1, ec2;
      const fs::path a = fs::weakly_canonical(output, ec1), b = fs::weakly_canonical(input, ec2);
      same = !ec1 && !ec2 && a == b;
    }
    if (same) {
      throw OutputOverInputError(
          flag + " " + in_quotes(output) + " is the input " +
          (is_stdin ? std::string("(the file standard input reads)") : in_quotes(input)) +
          ": writing it would destroy the input; choose another output file");
    }
  }
}

void require_readable_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    throw FileAccessError("cannot read " + in_quotes(path) + ": it is a directory, not a file");
  }
  const int fd =
      ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);  // O_NONBLOCK: a FIFO does not hang here
  if (fd < 0) throw FileAccessError("cannot read " + in_quotes(path) + ": " + std::strerror(errno));
  ::close(fd);
}

std::vector<std::string> take_output_notes() { return std::exchange(notes(), {}); }

void write_file_atomically(const std::string& path, const std::string& text) {
  OutputFile out = OutputFile::open(path);
  if (std::fwrite(text.data(), 1, text.size(), out.get()) != text.size()) {
    if (errno == EPIPE) throw BrokenPipe();
    fail_write(out.name() == "standard output" ? out.name() : in_quotes(path), errno, "");
  }
  out.commit();
}

void flush_standard_output() {
  std::cout.flush();
  if (!std::cout) {
    const int error = errno;
    if (error == EPIPE) throw BrokenPipe();
    fail_write("standard output", error, "");
  }
}

}  // namespace accelid
