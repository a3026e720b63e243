// apps/cli_common.hpp: what the subcommands share (output files, the exit-code convention).
#pragma once

#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "accelid/formats/output_file.hpp"
#include "signals.hpp"

namespace accelid::cli {

/// Exit codes (docs/errors.md): 0 ok, 1 bad input data (file, line named), 2 bad usage or parameter,
/// 3 I/O failure (cannot open or write a file), 130 (128 + SIGINT) stopped by SIGINT after flushing.
enum ExitCode : int { kExitOk = 0, kExitBadInput = 1, kExitUsage = 2, kExitIo = 3, kExitInterrupted = 130 };

/// An error the command line reports with a given exit code.
class CliError : public std::runtime_error {
 public:
  CliError(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const noexcept { return code_; }

 private:
  int code_;
};

/// "-" or "" = stdout; otherwise a temporary file renamed into place by commit() (output_file.hpp).
inline OutputFile open_output(const std::string& path, bool in_place = false) {
  return OutputFile::open(path, in_place);
}

/// A random seed: a whole number 0 .. 2^64 - 1 written in digits ("-1" would wrap to 2^64 - 1 and "1e23"
/// round, aliasing other seeds). For CLI::Option::check.
CLI::Validator seed_check();
/// A whole number >= `minimum` (a short message, not CLI11's range of doubles). For CLI::Option::check.
CLI::Validator at_least(long long minimum);

void add_simulate_command(CLI::App& app);
void add_estimate_command(CLI::App& app);
void add_evaluate_command(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_coefficients_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_calibrate_command(CLI::App& app);
void add_gravity_command(CLI::App& app);
void add_response_command(CLI::App& app);

}  // namespace accelid::cli
