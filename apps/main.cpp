// accelid: the command line. Thin: every subcommand parses flags, calls the library and writes files.
#include <charconv>
#include <cstdint>
#include <cstring>
#include <iostream>

#include "accelid/formats/scenario_toml.hpp"
#include "accelid/evaluate/heap_tuning.hpp"
#include "cli_common.hpp"
#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/io/number_parse.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid::cli {

CLI::Validator seed_check() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::string problem = "'" + accelid::excerpt(text, 40) +
            "' is not a seed: give a whole number from 0 to 18446744073709551615";
        if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) return problem;
        std::uint64_t value = 0;
        const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
        return error == std::errc() && end == text.data() + text.size() ? std::string() : problem;
      },
      "SEED");
}

CLI::Validator at_least(long long minimum) {
  return CLI::Validator(
      [minimum](std::string& text) -> std::string {
        long long value = 0;
        const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (error != std::errc() || end != text.data() + text.size() || value < minimum) {
          return "'" + accelid::excerpt(text, 40) + "': must be a whole number >= " + std::to_string(minimum);
        }
        return {};
      },
      "INT>=" + std::to_string(minimum));
}

}  // namespace accelid::cli

namespace {

int report(const std::string& message, int code) {
  std::cerr << "accelid: " << message << "\n";
  for (const std::string& note : accelid::take_output_notes()) std::cerr << "accelid: note: " << note << "\n";
  return code;
}

/// --help and --version are output too: a failed write is exit 3, not a silent 0.
int help_written(int code) {
  try {
    accelid::flush_standard_output();
  } catch (const accelid::BrokenPipe&) { return code; } catch (const accelid::FileAccessError& e) {
    return report(e.what(), accelid::cli::kExitIo);
  }
  return code;
}

int run(int argc, char** argv) {
  using namespace accelid::cli;
  std::ios::sync_with_stdio(false);
  accelid::keep_freed_memory_in_heaps();  // evaluate/heap_tuning.hpp: Monte Carlo runs scale across threads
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
  add_gravity_command(app);
  add_response_command(app);
  // `accelid SUBCOMMAND --version` too (help2man and scripts ask any command for its version).
  for (CLI::App* sub : app.get_subcommands({}))
    sub->set_version_flag("--version", std::string("accelid ") + ACCELID_VERSION);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return help_written(app.exit(e));
  } catch (const CLI::CallForAllHelp& e) {
    return help_written(app.exit(e));
  } catch (const CLI::CallForVersion& e) {
    return help_written(app.exit(e));
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  } catch (const accelid::BrokenPipe&) {
    return kExitOk;  // the reader went away (e.g. `| head`): end quietly
  } catch (const accelid::WriteError& e) {
    return report("cannot write " + accelid::output_name(e.stream()) + ": " + std::strerror(e.error()),
                  kExitIo);
  } catch (const accelid::CsvError& e) {
    // Stopped by SIGINT before a complete header or row arrived: the user asked to stop, not for a message.
    if (interrupted()) return kExitInterrupted;
    return report(e.what(), kExitBadInput);
  } catch (const CliError& e) {
    return report(e.what(), e.code());
  } catch (const accelid::FileAccessError& e) {
    return report(e.what(), kExitIo);
  } catch (const accelid::OutputOverInputError& e) {
    return report(e.what(), kExitUsage);
  } catch (const accelid::ScenarioFileError& e) {
    return report(e.what(), kExitIo);
  } catch (const std::invalid_argument& e) {
    return report(e.what(), kExitUsage);
  } catch (const std::exception& e) { return report(e.what(), kExitBadInput); }
  return interrupted() ? kExitInterrupted : kExitOk;
}

}  // namespace

int main(int argc, char** argv) { return run(argc, argv); }
