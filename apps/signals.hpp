// apps/signals.hpp: what the command line does on SIGPIPE, SIGINT, SIGTERM and SIGHUP (docs/cli.md, "Live
// streams, SIGINT and closed pipes"; docs/errors.md, "What a signal leaves behind").
#pragma once

#include <string>

#include "accelid/formats/input_stream.hpp"

namespace accelid::cli {

/// Set by SIGINT once stop_on_sigint() ran: the input ends (InputFile below), every row read is written
/// and flushed, and main returns kExitInterrupted.
bool interrupted() noexcept;
/// Ignores SIGPIPE (a closed output shows up as EPIPE: BrokenPipe, ended quietly). SIGINT, SIGTERM and
/// SIGHUP end a running gnuplot, remove the temporary files of the outputs being written
/// (accelid/formats/temporaries.hpp) and end the program by the signal, so the shell sees it (130 for SIGINT).
void install_signal_handlers();
/// Streaming commands: from now on SIGINT sets interrupted() instead of killing the process.
void stop_on_sigint();

/// The library's input file ('-' = stdin), ending at SIGINT once stop_on_sigint() ran.
class InputFile : public accelid::InputFile {
 public:
  explicit InputFile(const std::string& path) : accelid::InputFile(path, [] { return interrupted(); }) {}
};

}  // namespace accelid::cli
