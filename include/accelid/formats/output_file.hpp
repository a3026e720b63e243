// accelid/formats/output_file.hpp: how every output file is written without ever destroying one (docs/errors.md,
// "How outputs are written").
//
// A regular file (or a new name) is written to a temporary file in the same folder (".NAME.accelid-XXXXXX")
// and renamed over NAME by commit(), after a flush, fsync and close that all succeeded: a reader sees the old
// file or the complete new one, never a half-written one, and a run that fails (bad data, a full disk,
// SIGKILL aside) leaves an earlier file of that name untouched. The temporary file of a failed run is
// removed, and the command says so on stderr. A symlink is followed (the file it points to is replaced, the
// link kept). Standard output ('-'), and an existing FIFO, character device or socket (a live consumer:
// `-o /dev/stdout`, a named pipe), are written in place; so is everything opened with `in_place` (a follow
// mode, whose reader tails the file as it grows).
// An output that is one of the command's inputs (the same st_dev/st_ino: by a symlink, a hard link, ./x; or,
// for a name that does not exist yet, the same resolved folder and name) is refused before anything is
// opened for writing (OutputOverInputError), and an output that is a directory is refused (FileAccessError).
// Nothing here prints: the notes of a failed run are kept for the caller (take_output_notes()).
#pragma once

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/formats/temporaries.hpp"

namespace accelid {

/// A file that cannot be created, opened, read or written, naming it (the command line's exit 3).
class FileAccessError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output that is one of the inputs of the same run, naming both (the command line's exit 2).
class OutputOverInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class OutputFile {
 public:
  OutputFile() = default;
  /// '-' or "" = standard output. FileAccessError naming the path if it cannot be created.
  static OutputFile open(const std::string& path, bool in_place = false);
  ~OutputFile();
  OutputFile(OutputFile&& other) noexcept;
  OutputFile& operator=(OutputFile&& other) noexcept;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::FILE* get() const noexcept { return file_; }
  /// The path as given, or "standard output".
  const std::string& name() const noexcept { return name_; }
  /// Flushes and closes (and renames the temporary file into place). FileAccessError naming the path on
  /// failure. Without commit(), the destructor discards the temporary file.
  void commit();

 private:
  void discard() noexcept;

  std::FILE* file_ = nullptr;
  std::string name_;  // as given
  std::string target_;  // the file to replace (symlinks resolved)
  std::string temp_;  // "" = written in place
  Temporary registration_;  // removes temp_ on SIGINT/SIGTERM/SIGHUP
  bool committed_ = false;
};

/// A folder `.LABEL.accelid-XXXXXX` created in `parent`, for files that are made as a set or by another
/// program (gnuplot): they are written there and moved into `parent` (or next to it) by publish() once all of
/// them are complete. Until then nothing under a final name changes; the destructor removes the folder with
/// whatever is left in it (and notes it when nothing was published), and so does SIGINT/SIGTERM/SIGHUP.
class StagingFolder {
 public:
  /// `what` names the output in messages (e.g. "the report in 'out/'"). FileAccessError naming `parent`
  /// when the folder cannot be created.
  StagingFolder(const std::filesystem::path& parent, const std::string& label, std::string what);
  ~StagingFolder();
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;

  const std::filesystem::path& path() const noexcept { return path_; }
  /// Moves `name` (a file in the folder) over `target` after an fsync; `target` keeps its mode if it exists
  /// and a symlink `target` is followed. FileAccessError naming `target` on failure.
  void publish(const std::string& name, const std::filesystem::path& target);
  /// Every published file is in place: the folder is removed, no note.
  void finish() noexcept;

 private:
  std::filesystem::path path_;
  std::string what_;
  Temporary registration_;
  int published_ = 0;
  bool finished_ = false;
};

/// Where an output file named `path` really is (a symlink followed), for renaming a file over it.
std::filesystem::path rename_target(const std::filesystem::path& path);

/// The name of the output `stream` was opened as ("standard output" for stdout), for write-error messages.
std::string output_name(std::FILE* stream);

/// Refuses (OutputOverInputError, naming `flag`) an output path that is one of `inputs` ("-" = standard
/// input: the file or FIFO it is redirected from). "" and "-" outputs are never refused.
void refuse_output_over_input(const std::string& output, const std::vector<std::string>& inputs,
                              const std::string& flag = "-o");

/// Notes for stderr about outputs that a failed run did not write (the caller prints them after the error).
std::vector<std::string> take_output_notes();

/// Refuses (FileAccessError naming `path`) a path that is a directory or cannot be opened for reading.
void require_readable_file(const std::string& path);

/// Writes `text` to `path` through an OutputFile (temporary file + rename).
void write_file_atomically(const std::string& path, const std::string& text);

/// Flushes std::cout: FileAccessError "cannot write standard output: ..." on a write error, BrokenPipe when
/// the reader has gone away.
void flush_standard_output();

}  // namespace accelid
