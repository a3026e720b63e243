// tests/cli_stream_test.cpp: `accelid estimate` on live streams: --follow, SIGINT, a closed output pipe.
//
// The CLI runs as a child process with POSIX pipes for stdin and stdout (stderr goes to a file). Every wait is
// a poll() with a generous timeout (kHangGuard) that only catches a hang: no timing is asserted.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

constexpr int kHangGuardMs = 10'000;

/// `accelid <args>` with its stdin and stdout connected to pipes held by the test.
class Child {
 public:
  explicit Child(const std::vector<std::string>& args) {
    static int counter = 0;
    err_path_ = (temp_dir() / ("stream" + std::to_string(counter++) + ".err")).string();
    int to_child[2], from_child[2];
    if (::pipe(to_child) != 0 || ::pipe(from_child) != 0) throw std::runtime_error("pipe failed");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(to_child[0], STDIN_FILENO);
      ::dup2(from_child[1], STDOUT_FILENO);
      const int err = ::open(err_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(err, STDERR_FILENO);
      for (const int fd : {to_child[0], to_child[1], from_child[0], from_child[1], err}) ::close(fd);
      std::signal(SIGINT, SIG_DFL);  // whatever the test runner ignores, the child starts from the defaults
      std::signal(SIGPIPE, SIG_DFL);
      std::vector<char*> argv{const_cast<char*>(ACCELID_CLI_PATH)};
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(ACCELID_CLI_PATH, argv.data());
      ::_exit(127);
    }
    ::close(to_child[0]);
    ::close(from_child[1]);
    in_ = to_child[1];
    out_ = from_child[0];
  }
  ~Child() {
    close_stdin();
    close_stdout();
    if (pid_ > 0 && !exit_code_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  pid_t pid() const noexcept { return pid_; }

  void write(const std::string& text) {
    std::size_t done = 0;
    while (done < text.size()) {
      const ssize_t n = ::write(in_, text.data() + done, text.size() - done);
      ASSERT_GT(n, 0) << std::strerror(errno);
      done += static_cast<std::size_t>(n);
    }
  }
  void close_stdin() {
    if (in_ >= 0) ::close(in_);
    in_ = -1;
  }
  void close_stdout() {
    if (out_ >= 0) ::close(out_);
    out_ = -1;
  }

  /// The next complete output line (without '\n'), or nullopt if none arrives within the hang guard.
  std::optional<std::string> read_line() {
    while (true) {
      const auto newline = pending_.find('\n');
      if (newline != std::string::npos) {
        std::string line = pending_.substr(0, newline);
        pending_.erase(0, newline + 1);
        return line;
      }
      if (!read_some()) return std::nullopt;
    }
  }
  /// Everything until the child closes stdout (end of file).
  std::string read_to_end() {
    while (read_some()) {}
    std::string all;
    all.swap(pending_);
    return all;
  }

  /// Waits (hang guard) until the child has read every byte written to its stdin.
  bool wait_until_input_consumed() {
    for (int waited = 0; waited < kHangGuardMs; waited += 5) {
      int queued = -1;
      if (::ioctl(in_, FIONREAD, &queued) == 0 && queued == 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

  /// The exit code, or minus the signal number if a signal killed it; nullopt if it does not exit within the
  /// hang guard.
  std::optional<int> wait_exit() {
    for (int waited = 0; waited < kHangGuardMs; waited += 5) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
        return exit_code_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return std::nullopt;
  }

  std::string err() const { return read_file(err_path_); }

 private:
  bool read_some() {
    if (out_ < 0) return false;
    pollfd p{out_, POLLIN, 0};
    if (::poll(&p, 1, kHangGuardMs) <= 0) return false;
    char buffer[65536];
    const ssize_t n = ::read(out_, buffer, sizeof buffer);
    if (n <= 0) return false;
    pending_.append(buffer, static_cast<std::size_t>(n));
    return true;
  }

  pid_t pid_ = -1;
  int in_ = -1, out_ = -1;
  std::string pending_;
  std::string err_path_;
  std::optional<int> exit_code_;
};

/// Data row i of a 10 Hz record: t = i dt, an oscillation around 100".
std::string row(int i) {
  const double t = 0.1 * i;
  // Shortest round-trip form, as the CLI writes its t column.
  char text[64];
  char* end = std::to_chars(text, text + 30, t).ptr;
  *end++ = ',';
  // The free motion of the element the estimators are told (w0 0.1, xi 0.005), so that its rows are consistent.
  end = std::to_chars(
            end, text + 62,
            100.0 + 1800.0 * std::exp(-0.005 * t) * std::sin(std::sqrt(0.01 - 0.005 * 0.005) * t + 0.7))
            .ptr;
  *end++ = '\n';
  return std::string(text, end);
}
std::string time_of(const std::string& output_line) { return output_line.substr(0, output_line.find(',')); }
std::string expected_time(int i) {
  const std::string r = row(i);
  return r.substr(0, r.find(','));
}

class CliStream : public ::testing::Test {
 protected:
  void SetUp() override { std::signal(SIGPIPE, SIG_IGN); }  // writing to a child that ended must not kill us
};

const std::vector<std::string> kEstimate{"estimate", "--method", "kalman", "--omega0", "0.1",
                                         "--xi",     "0.005",    "--dt",   "0.1"};

std::vector<std::string> with(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

TEST_F(CliStream, FollowWritesEachRowBeforeTheNextInputRow) {
  Child child(with(kEstimate, {"--follow", "-"}));
  child.write("t,alpha\n");
  const auto header = child.read_line();
  ASSERT_TRUE(header) << "no header within the hang guard; stderr: " << child.err();
  EXPECT_EQ(header->substr(0, 10), "t,alpha_p,");
  for (int i = 0; i < 20; ++i) {
    child.write(row(i));
    const auto line = child.read_line();  // the row must arrive while the next input row is not yet written
    ASSERT_TRUE(line) << "row " << i << " not written before the next input row; stderr: " << child.err();
    EXPECT_EQ(time_of(*line), expected_time(i));
    EXPECT_EQ(line->substr(line->rfind(',') + 1), "ok");
  }
  child.close_stdin();
  EXPECT_EQ(child.read_to_end(), "");
  const auto code = child.wait_exit();
  ASSERT_TRUE(code) << "did not exit after stdin closed";
  EXPECT_EQ(*code, 0);
  EXPECT_EQ(child.err(), "");
}

TEST_F(CliStream, WithoutFollowEveryRowIsWrittenAtEndOfInput) {
  for (const std::string method : {"kalman", "lsq", "adaptive-smooth"}) {
    SCOPED_TRACE(method);
    std::vector<std::string> args{"estimate", "--omega0", "0.1", "--xi", "0.005", "-"};
    if (method == "kalman") args.insert(args.end(), {"--method", "kalman"});
    if (method == "lsq") args.insert(args.end(), {"--method", "lsq", "--window", "50"});
    if (method == "adaptive-smooth") args.insert(args.end(), {"--method", "adaptive", "--smooth"});
    Child child(args);
    constexpr int kRows = 3000;
    std::string input = "t,alpha\n";
    for (int i = 0; i < kRows; ++i) input += row(i);
    std::thread writer([&] {
      child.write(input);
      child.close_stdin();
    });
    const std::string output = child.read_to_end();
    writer.join();
    const auto code = child.wait_exit();
    ASSERT_TRUE(code);
    EXPECT_EQ(*code, 0) << child.err();
    ASSERT_EQ(count_lines(output), 1u + kRows);
    EXPECT_EQ(output.back(), '\n');
    EXPECT_EQ(time_of(output.substr(output.rfind('\n', output.size() - 2) + 1)), expected_time(kRows - 1));
  }
}

TEST_F(CliStream, SigintWhileWaitingForInputEndsAfterEveryRowWithFollow) {
  Child child(with(kEstimate, {"--follow", "-"}));
  child.write("t,alpha\n");
  ASSERT_TRUE(child.read_line());
  constexpr int kRows = 25;
  for (int i = 0; i < kRows; ++i) child.write(row(i));
  for (int i = 0; i < kRows; ++i) {
    const auto line = child.read_line();
    ASSERT_TRUE(line) << "row " << i;
    EXPECT_EQ(time_of(*line), expected_time(i));
  }
  // The child now blocks reading stdin, which stays open: only SIGINT can end it.
  ASSERT_EQ(::kill(child.pid(), SIGINT), 0);
  const auto code = child.wait_exit();
  ASSERT_TRUE(code) << "SIGINT did not end a read blocked on stdin";
  EXPECT_EQ(*code, 130);  // 128 + SIGINT, after flushing (docs/errors.md)
  EXPECT_EQ(child.read_to_end(), "");  // nothing more, nothing partial
  EXPECT_EQ(child.err(), "");
}

TEST_F(CliStream, SigintWithoutFollowFlushesEveryRowRead) {
  for (const std::string method : {"kalman", "adaptive-smooth"}) {
    SCOPED_TRACE(method);
    std::vector<std::string> args = method == "kalman"
        ? kEstimate
        : std::vector<std::string>{"estimate", "--method", "adaptive", "--smooth", "--omega0",
                                   "0.1",      "--xi",     "0.005",    "--dt",     "0.1"};
    args.push_back("-");
    Child child(args);
    constexpr int kRows =
        2000;  // ~80 KB in, ~200 KB out: more than a pipe holds, so both are drained as we go
    std::string input = "t,alpha\n";
    for (int i = 0; i < kRows; ++i) input += row(i);
    std::string output;
    std::thread reader([&] { output = child.read_to_end(); });
    child.write(input);
    // stdin stays open: wait until the child has read every byte, then stop it.
    ASSERT_TRUE(child.wait_until_input_consumed());
    ASSERT_EQ(::kill(child.pid(), SIGINT), 0);
    const auto code = child.wait_exit();
    reader.join();
    ASSERT_TRUE(code) << "SIGINT did not end a read blocked on stdin";
    EXPECT_EQ(*code, 130) << child.err();
    ASSERT_EQ(count_lines(output), 1u + kRows) << "every row read before SIGINT gets its output row";
    EXPECT_EQ(output.back(), '\n');  // the last line is complete
    EXPECT_EQ(time_of(output.substr(output.rfind('\n', output.size() - 2) + 1)), expected_time(kRows - 1));
    EXPECT_EQ(child.err(), "");
  }
}

TEST_F(CliStream, SigintEndsOtherCommandsAtOnce) {
  // Only the streaming estimate catches SIGINT; a long evaluation is simply ended by it (default action).
  Child child({"evaluate", "--runs", "1000000", "--methods", "kalman", "--threads", "1"});
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // not a timing assertion: any moment will do
  ASSERT_EQ(::kill(child.pid(), SIGINT), 0);
  const auto code = child.wait_exit();
  ASSERT_TRUE(code) << "evaluate ignored SIGINT";
  EXPECT_EQ(*code, -SIGINT);
}

TEST_F(CliStream, ClosedOutputPipeEndsQuietly) {
  // `accelid estimate big.csv | head -n 2`: the reader goes away after two lines.
  const auto big = temp_dir() / "big.csv";
  {
    std::string text = "t,alpha\n";
    for (int i = 0; i < 200'000; ++i) text += row(i);  // ~9 MB of output: far more than a pipe holds
    write_file(big, text);
  }
  Child child(with(kEstimate, {big.string()}));
  ASSERT_TRUE(child.read_line());
  ASSERT_TRUE(child.read_line());
  child.close_stdout();
  const auto code = child.wait_exit();
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 0);
  EXPECT_EQ(child.err(), "");
  // The same through a shell pipeline, as a user would type it.
  const std::string script = "bash -c 'set -o pipefail; " + std::string(ACCELID_CLI_PATH) +
      " estimate --method kalman --omega0 0.1 --xi 0.005 " + big.string() + " 2>" +
      (temp_dir() / "head.err").string() + " | head -n 2 >/dev/null; echo ${PIPESTATUS[0]}'";
  std::FILE* pipe = ::popen(script.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buffer[64] = {};
  const std::size_t n = std::fread(buffer, 1, sizeof buffer - 1, pipe);
  ::pclose(pipe);
  EXPECT_EQ(std::string(buffer, n), "0\n");
  EXPECT_EQ(read_file(temp_dir() / "head.err"), "");
  std::filesystem::remove(big);
}

// A row is a line that has ended: a fragment cut off by SIGINT ("0.2,12" of "0.2,123.4\n", or "0.2,") is not
// estimated as a row (it would give alpha_p 489 for 12, or a gap), while a file whose last line lacks its
// newline at EOF is still read (CliBadInput).
TEST_F(CliStream, SigintInTheMiddleOfARowDropsTheFragment) {
  for (const std::string fragment : {"0.2,12", "0.2,", "0."}) {
    Child child(with(kEstimate, {"--follow", "-"}));
    child.write("t,alpha\n");
    ASSERT_TRUE(child.read_line());
    child.write("0,100\n0.1,101\n");
    ASSERT_TRUE(child.read_line());
    ASSERT_TRUE(child.read_line());
    child.write(fragment);
    ASSERT_TRUE(child.wait_until_input_consumed());
    ASSERT_EQ(::kill(child.pid(), SIGINT), 0);
    const auto code = child.wait_exit();
    ASSERT_TRUE(code) << fragment;
    EXPECT_EQ(*code, 130) << fragment;
    EXPECT_EQ(child.read_to_end(), "") << "the fragment '" << fragment << "' was estimated as a row";
  }
}

}  // namespace
}  // namespace accelid::test
