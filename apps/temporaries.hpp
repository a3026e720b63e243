// apps/temporaries.hpp: the temporary files and folders of the outputs being written, removed when SIGINT,
// SIGTERM or SIGHUP ends the program (docs/errors.md, "What a signal leaves behind").
//
// A signal handler may only call async-signal-safe functions, so the paths are kept in a fixed table of
// fixed-size slots (no allocation, no lock): the handler ends a running gnuplot (running_figure_process(),
// which would otherwise go on writing into a folder being removed), unlinks every registered file, empties
// and removes every registered folder (flat: open, getdents64, unlinkat, rmdir), and ends the process with
// the signal's default action, so the shell sees the signal (130 for SIGINT).
// `estimate` replaces the SIGINT action with its own (stop_on_sigint(): it ends cleanly and commits its
// output); SIGTERM and SIGHUP still remove its temporary file.
#pragma once

#include <string>

namespace accelid::cli {

/// One registered temporary path; unregistered (not removed) by the destructor or release().
class Temporary {
 public:
  Temporary() = default;
  /// Registers `path` (a file, or a folder that holds only files). A path too long for a slot, or a full
  /// table, is not registered: the output still works, only a signal may then leave it behind.
  Temporary(const std::string& path, bool folder) noexcept;
  ~Temporary() { release(); }
  Temporary(Temporary&& other) noexcept;
  Temporary& operator=(Temporary&& other) noexcept;
  Temporary(const Temporary&) = delete;
  Temporary& operator=(const Temporary&) = delete;
  void release() noexcept;

  /// mkstemp / mkdtemp of `pattern` (ending in XXXXXX; replaced by the name made) inside a slot, so that
  /// the path is registered before the file or folder exists: a signal at any moment finds it. The file's
  /// descriptor in `fd`, or -1 with errno set; a folder: false with errno set.
  static Temporary make_file(std::string& pattern, int& fd) noexcept;
  static Temporary make_folder(std::string& pattern, bool& made) noexcept;

 private:
  static Temporary make(std::string& pattern, bool folder, int& fd) noexcept;

  int slot_ = -1;
};

/// Installs the SIGINT, SIGTERM and SIGHUP handler described above (main, before any command runs).
void remove_temporaries_on_signals();

}  // namespace accelid::cli
