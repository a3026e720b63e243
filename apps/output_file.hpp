// apps/output_file.hpp: how every command writes a file without ever destroying one (docs/errors.md, "How
// outputs are written").
//
// A regular file (or a new name) is written to a temporary file in the same folder (".NAME.accelid-XXXXXX")
// and renamed over NAME by commit(), after a flush, fsync and close that all succeeded: a reader sees the old
// file or the complete new one, never a half-written one, and a run that fails (bad data, a full disk,
// SIGKILL aside) leaves an earlier file of that name untouched. The temporary file of a failed run is
// removed, and the command says so on stderr. A symlink is followed (the file it points to is replaced, the
// link kept). Standard output ('-'), and an existing FIFO, character device or socket (a live consumer:
// `-o /dev/stdout`, a named pipe), are written in place; so is everything opened with `in_place` (--follow,
// whose reader tails the file as it grows).
// An output that is one of the command's inputs (the same st_dev/st_ino: by a symlink, a hard link, ./x; or,
// for a name that does not exist yet, the same resolved folder and name) is refused before anything is
// opened for writing (exit 2), and an output that is a directory is refused (exit 3).
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace accelid::cli {

class OutputFile {
 public:
  OutputFile() = default;
  /// '-' or "" = standard output. CliError kExitIo naming the path if it cannot be created.
  static OutputFile open(const std::string& path, bool in_place = false);
  ~OutputFile();
  OutputFile(OutputFile&& other) noexcept;
  OutputFile& operator=(OutputFile&& other) noexcept;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::FILE* get() const noexcept { return file_; }
  /// The path as given, or "standard output".
  const std::string& name() const noexcept { return name_; }
  /// Flushes and closes (and renames the temporary file into place). CliError kExitIo naming the path on
  /// failure. Without commit(), the destructor discards the temporary file.
  void commit();

 private:
  void discard() noexcept;

  std::FILE* file_ = nullptr;
  std::string name_;  // as given
  std::string target_;  // the file to replace (symlinks resolved)
  std::string temp_;  // "" = written in place
  bool committed_ = false;
};

/// The name of the output `stream` was opened as ("standard output" for stdout), for write-error messages.
std::string output_name(std::FILE* stream);

/// Refuses (CliError kExitUsage, naming `flag`) an output path that is one of `inputs` ("-" = standard
/// input: the file or FIFO it is redirected from). "" and "-" outputs are never refused.
void refuse_output_over_input(const std::string& output, const std::vector<std::string>& inputs,
                              const std::string& flag = "-o");

/// Notes for stderr about outputs that a failed run did not write (printed by main after the error).
std::vector<std::string> take_output_notes();

/// Writes `text` to `path` through an OutputFile (temporary file + rename).
void write_file_atomically(const std::string& path, const std::string& text);

/// Flushes std::cout: CliError kExitIo "cannot write standard output: ..." on a write error, BrokenPipe when
/// the reader has gone away.
void flush_standard_output();

}  // namespace accelid::cli
