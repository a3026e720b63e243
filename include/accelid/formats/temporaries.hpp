// accelid/formats/temporaries.hpp: the temporary files and folders of the outputs being written, kept where a
// signal handler can remove them when SIGINT, SIGTERM or SIGHUP ends the program (docs/errors.md, "What a
// signal leaves behind").
//
// A signal handler may only call async-signal-safe functions, so the paths are kept in a fixed table of
// fixed-size slots (no allocation, no lock). remove_temporaries_now() unlinks every registered file and
// empties and removes every registered folder (flat: open, getdents64, unlinkat, rmdir); the command line's
// handler (apps/signals.cpp) calls it and then ends the process with the signal's default action.
#pragma once

#include <string>

namespace accelid {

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

/// Removes every registered file and folder now. Async-signal-safe: for a signal handler.
void remove_temporaries_now() noexcept;

}  // namespace accelid
