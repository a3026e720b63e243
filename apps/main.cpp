// accelid: the command line. Thin: every subcommand parses flags, calls the library and writes files.
#include <csignal>
#include <cstring>
#include <iostream>

#include "accelid/evaluate/allocator.hpp"
#include "cli_common.hpp"
#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid::cli {
namespace {
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_sigint(int) { g_interrupted = 1; }
}  // namespace

bool interrupted() noexcept { return g_interrupted != 0; }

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
  accelid::keep_freed_memory_in_heaps();  // evaluate/allocator.hpp: Monte Carlo runs scale across threads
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
  add_plot_command(app);
  add_calibrate_command(app);
  // `accelid SUBCOMMAND --version` too (help2man and scripts ask any command for its version).
  for (CLI::App* sub : app.get_subcommands({})) sub->set_version_flag("--version", std::string("accelid ") + ACCELID_VERSION);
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
  } catch (const accelid::ScenarioFileError& e) {
    std::cerr << "accelid: " << e.what() << "\n";
    return kExitIo;
  } catch (const std::invalid_argument& e) {
    std::cerr << "accelid: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "accelid: " << e.what() << "\n";
    return kExitBadInput;
  }
  return interrupted() ? kExitInterrupted : kExitOk;
}
