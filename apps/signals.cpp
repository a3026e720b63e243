#include "signals.hpp"

#include <sys/types.h>
#include <sys/wait.h>

#include <cerrno>
#include <csignal>

#include "accelid/evaluate/figures.hpp"
#include "accelid/formats/temporaries.hpp"

namespace accelid::cli {
namespace {
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_sigint(int) { g_interrupted = 1; }

extern "C" void remove_temporaries_and_end(int signal_number) {
  const int saved_errno = errno;
  // gnuplot would otherwise go on writing into a folder being removed.
  const int child = running_figure_process();
  if (child > 0) {
    ::kill(child, SIGKILL);
    ::waitpid(child, nullptr, 0);
  }
  remove_temporaries_now();
  // The default action once the handler returns (the signal is blocked until then): the process ends by
  // the signal, as it would have without this handler.
  ::signal(signal_number, SIG_DFL);
  ::raise(signal_number);
  errno = saved_errno;
}

void remove_temporaries_on_signals() {
  struct sigaction action {};
  action.sa_handler = remove_temporaries_and_end;
  sigemptyset(&action.sa_mask);
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&action.sa_mask, s);
  action.sa_flags = 0;
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction previous {};
    // A signal the caller ignores (nohup, a background job's SIGINT) stays ignored.
    if (sigaction(s, nullptr, &previous) == 0 && previous.sa_handler == SIG_IGN) continue;
    sigaction(s, &action, nullptr);
  }
}
}  // namespace

bool interrupted() noexcept { return g_interrupted != 0; }

void install_signal_handlers() {
  std::signal(SIGPIPE, SIG_IGN);  // a closed pipe shows up as EPIPE, handled quietly
  remove_temporaries_on_signals();  // no .NAME.accelid-* file is left behind by a signal
}

void stop_on_sigint() {
  struct sigaction action {};
  action.sa_handler = on_sigint;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  // SIGINT stays blocked except while the input waits for data (FdInputBuffer, ppoll): a write can
  // then never be interrupted half-way (EINTR), and a wait on a silent stream still ends at once.
  sigset_t sigint;
  sigemptyset(&sigint);
  sigaddset(&sigint, SIGINT);
  sigprocmask(SIG_BLOCK, &sigint, nullptr);
}

}  // namespace accelid::cli
