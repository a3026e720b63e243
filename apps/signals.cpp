#include "signals.hpp"

#include <csignal>

#include "temporaries.hpp"

namespace accelid::cli {
namespace {
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_sigint(int) { g_interrupted = 1; }
}  // namespace

bool interrupted() noexcept { return g_interrupted != 0; }

void install_signal_handlers() {
  std::signal(SIGPIPE, SIG_IGN);  // a closed pipe shows up as EPIPE, handled quietly
  remove_temporaries_on_signals();  // temporaries.hpp: no .NAME.accelid-* file is left behind by a signal
}

void stop_on_sigint() {
  struct sigaction action {};
  action.sa_handler = on_sigint;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  // SIGINT stays blocked except while the input waits for data (input_stream.cpp, ppoll): a write can
  // then never be interrupted half-way (EINTR), and a wait on a silent stream still ends at once.
  sigset_t sigint;
  sigemptyset(&sigint);
  sigaddset(&sigint, SIGINT);
  sigprocmask(SIG_BLOCK, &sigint, nullptr);
}

}  // namespace accelid::cli
