// accelid: the command line. Thin: every subcommand parses flags, calls the library and writes files.
#include <csignal>
#include <cstdlib>
#include <cstring>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <iostream>

#include "cli_common.hpp"
#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid::cli {
namespace {
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_sigint(int) { g_interrupted = 1; }
}  // namespace

bool interrupted() noexcept { return g_interrupted != 0; }

// Why: glibc gives the free memory at the top of a heap back to the kernel as soon as it exceeds 128 KiB
// (M_TRIM_THRESHOLD), and every thread's arena is such a heap. `evaluate` and `demo` allocate and free about
// 1 MB per Monte Carlo run (a simulated record, the estimators' windows), so each run re-faulted its pages, and
// page faults of two threads serialise in the kernel: 8 runs on 2 threads ran 1.74x faster than on 1 instead of
// ~1.9x (bench/evaluate_bench.cpp). Keeping up to 32 MiB of freed memory per heap for reuse costs nothing else.
// Setting the trim threshold switches off glibc's adaptive mmap threshold, which would leave every block of
// 128 KiB or more to a fresh mmap (page faults again): blocks up to 32 MiB come from the heaps too.
// 32 MiB: glibc before 2.35 refuses an mmap threshold above HEAP_MAX_SIZE / 2 (32 MiB on 64-bit). Other C
// libraries have their own allocators (and no mallopt): nothing to do there.
void configure_allocator() {
#if defined(__GLIBC__)
  mallopt(M_TRIM_THRESHOLD, 32 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
#endif
}

void install_signal_handlers() {
  std::signal(SIGPIPE, SIG_IGN);  // a closed pipe shows up as EPIPE, handled quietly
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

OutputFile open_output(const std::string& path) {
  if (path.empty() || path == "-") return OutputFile(stdout);
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) throw CliError(kExitIo, "cannot write '" + path + "': " + std::strerror(errno));
  return OutputFile(file);
}

}  // namespace accelid::cli

int main(int argc, char** argv) {
  using namespace accelid::cli;
  std::ios::sync_with_stdio(false);
  configure_allocator();
  install_signal_handlers();
  CLI::App app{"accelid: high-precision linear acceleration from an oscillating sensitive element"};
  app.set_version_flag("--version", std::string("accelid ") + ACCELID_VERSION);
  app.require_subcommand(1);
  add_simulate_command(app);
  add_estimate_command(app);
  add_evaluate_command(app);
  add_demo_command(app);
  add_coefficients_command(app);
  add_train_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  } catch (const accelid::BrokenPipe&) {
    return kExitOk;  // the reader went away (e.g. `| head`): end quietly
  } catch (const accelid::CsvError& e) {
    // Stopped by SIGINT before a complete header or row arrived: the user asked to stop, not for a message.
    if (interrupted()) return kExitInterrupted;
    std::cerr << "accelid: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const CliError& e) {
    std::cerr << "accelid: " << e.what() << "\n";
    return e.code();
  } catch (const std::invalid_argument& e) {
    std::cerr << "accelid: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "accelid: " << e.what() << "\n";
    return kExitBadInput;
  }
  return interrupted() ? kExitInterrupted : kExitOk;
}
