// tests/cli_test_util.hpp: runs the built `accelid` executable end to end.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace accelid::test {

struct CommandResult {
  int exit_code = -1;
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

inline std::filesystem::path temp_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d =
        std::filesystem::temp_directory_path() / ("accelid-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

inline void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// Runs `accelid <args>` through the shell; stdout and stderr are captured via temporary files.
inline CommandResult run_accelid(const std::string& args, const std::string& stdin_text = "") {
  static int counter = 0;
  const auto base = temp_dir() / ("run" + std::to_string(counter++));
  const auto in = base.string() + ".in", out = base.string() + ".out", err = base.string() + ".err";
  write_file(in, stdin_text);
  const std::string command =
      std::string(ACCELID_CLI_PATH) + " " + args + " <" + in + " >" + out + " 2>" + err;
  const int status = std::system(command.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = read_file(out);
  result.err = read_file(err);
  return result;
}

inline std::size_t count_lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

/// The default element's flags for `estimate` (w0 = 0.1 rad/s, xi = 0.005 1/s).
inline const std::string kParams = " --omega0 0.1 --xi 0.005 ";

/// `accelid simulate FLAGS` into temp_dir() / name (the exit code is checked).
inline std::filesystem::path simulated(const std::string& name, const std::string& flags) {
  const auto file = temp_dir() / name;
  const CommandResult r = run_accelid("simulate " + flags + " -o " + file.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return file;
}

}  // namespace accelid::test
