// apps/signals.hpp: what the command line does on SIGPIPE, SIGINT, SIGTERM and SIGHUP (docs/cli.md, "Live
// streams, SIGINT and closed pipes"; docs/errors.md, "What a signal leaves behind").
#pragma once

namespace accelid::cli {

/// Set by SIGINT once stop_on_sigint() ran: the input ends (input_stream.hpp), every row read is written
/// and flushed, and main returns kExitInterrupted.
bool interrupted() noexcept;
/// Ignores SIGPIPE (a closed output shows up as EPIPE: BrokenPipe, ended quietly). SIGINT, SIGTERM and
/// SIGHUP remove the temporary files of the outputs being written and end the program (temporaries.hpp).
void install_signal_handlers();
/// Streaming commands: from now on SIGINT sets interrupted() instead of killing the process.
void stop_on_sigint();

}  // namespace accelid::cli
