// `accelid evaluate` campaigns end to end: the same report from one process and from `mpirun -n 1, 2, 3`
// (when MPI is built), and `--checkpoint`: killed and resumed, other options refused, a truncated last line.
#include <gtest/gtest.h>

#include <csignal>
#include <chrono>
#include <filesystem>
#include <sstream>
#include <thread>

#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

namespace fs = std::filesystem;

// Short records (dt = 0.5 s, 150 s) so Debug and ASan runs stay quick; a sweep of 3 points.
const std::string kCampaign =
    "evaluate --runs 7 --seed 11 --methods kalman,lsq --set dt=0.5 --set duration=150 --sweep "
    "sigma=0.5:1.5:3";

/// A text file without its timings (cost per sample, wall time) and thread counts, which may differ.
std::string without_timings(const std::string& text) {
  std::istringstream in(text);
  std::string out, line;
  while (std::getline(in, line)) {
    if (line.find("cost_ns_per_sample") != std::string::npos ||
        line.find("wall_seconds") != std::string::npos || line.find("threads") != std::string::npos) {
      continue;
    }
    // The main table's last column is the measured ns/sample.
    if (line.rfind("| kalman |", 0) == 0 || line.rfind("| lsq |", 0) == 0) {
      line = line.substr(0, line.rfind('|', line.size() - 2));
    }
    out += line + "\n";
  }
  return out;
}

/// Every output of a campaign but its timings: stdout and each file of the output directory.
void expect_same_outputs(const CommandResult& a, const fs::path& dir_a, const CommandResult& b,
                         const fs::path& dir_b) {
  EXPECT_EQ(without_timings(a.out), without_timings(b.out));
  for (const char* file :
       {"evaluation.json", "report.md", "curves.csv", "sweep.csv", "figures.gp", "sweep.gp"}) {
    SCOPED_TRACE(file);
    ASSERT_TRUE(fs::exists(dir_a / file));
    EXPECT_EQ(without_timings(read_file(dir_a / file)), without_timings(read_file(dir_b / file)));
  }
}

fs::path fresh(const std::string& name) {
  const fs::path p = temp_dir() / name;
  fs::remove_all(p);
  return p;
}

std::string mpirun(int ranks) {
  // As root (CI) mpirun needs --allow-run-as-root; shared memory and self only, so no network is needed.
  // Under AddressSanitizer, OpenMPI's runtime holds allocations until exit that LeakSanitizer would report
  // as leaks of ours: leak checking is off for the ranks (the single-process runs keep it).
  return "ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 " + std::string(ACCELID_MPIEXEC) +
      " --allow-run-as-root --oversubscribe --mca btl self,vader -n " + std::to_string(ranks) + " " +
      ACCELID_CLI_PATH + " ";
}

CommandResult run_shell(const std::string& command) {
  static int counter = 0;
  const fs::path base = temp_dir() / ("campaign" + std::to_string(counter++));
  const std::string out = base.string() + ".out", err = base.string() + ".err";
  const int status = std::system((command + " </dev/null >" + out + " 2>" + err).c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

std::size_t run_lines(const fs::path& checkpoint) {
  const std::string text = read_file(checkpoint);
  std::size_t n = 0;
  for (std::size_t at = text.find("\nrun "); at != std::string::npos; at = text.find("\nrun ", at + 1)) ++n;
  return n;
}

TEST(CliCampaign, SameReportForOneProcessAndOneTwoThreeMpiRanks) {
  if (std::string(ACCELID_MPIEXEC).empty()) GTEST_SKIP() << "built without MPI";
  const fs::path single = fresh("single");
  const CommandResult one = run_accelid(kCampaign + " --threads 2 -o " + single.string());
  ASSERT_EQ(one.exit_code, 0) << one.err;
  for (const int ranks : {1, 2, 3}) {
    SCOPED_TRACE("mpirun -n " + std::to_string(ranks));
    const fs::path dir = fresh("ranks" + std::to_string(ranks));
    // --progress: rank 0 draws its progress line although its stderr is mpirun's pipe.
    const CommandResult r =
        run_shell(mpirun(ranks) + kCampaign + " --threads 1 --progress -o " + dir.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    expect_same_outputs(one, single, r, dir);
    EXPECT_NE(r.err.find("evaluate [##############################] 7/7 runs"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("21/21 runs"), std::string::npos) << r.err;  // the sweep: 3 points x 7 runs
    EXPECT_NE(r.err.find("runs/s"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(" s left"), std::string::npos) << r.err;
  }
}

TEST(CliCampaign, MpiCheckpointResumesAndRefusesOtherOptions) {
  if (std::string(ACCELID_MPIEXEC).empty()) GTEST_SKIP() << "built without MPI";
  const fs::path single = fresh("mpi-single"), dir = fresh("mpi-resumed"), checkpoint = fresh("mpi.ckpt");
  const CommandResult one = run_accelid(kCampaign + " -o " + single.string());
  ASSERT_EQ(one.exit_code, 0) << one.err;
  // A checkpoint written by one process, cut after its fifth line, finished by two ranks.
  ASSERT_EQ(run_accelid(kCampaign + " --checkpoint " + checkpoint.string()).exit_code, 0);
  const std::string full = read_file(checkpoint);
  std::size_t at = full.find("end-of-header\n");
  for (int k = 0; k < 6; ++k) at = full.find('\n', at) + 1;
  write_file(checkpoint, full.substr(0, at));
  const CommandResult r =
      run_shell(mpirun(2) + kCampaign + " --checkpoint " + checkpoint.string() + " -o " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_same_outputs(one, single, r, dir);
  const CommandResult other =
      run_shell(mpirun(2) + kCampaign + " --set xi=0.006 --checkpoint " + checkpoint.string());
  EXPECT_EQ(other.exit_code, 2) << other.err;
  EXPECT_NE(other.err.find("scenario.xi = 0.005 there, 0.006 here"), std::string::npos) << other.err;
}

TEST(CliCampaign, KilledCampaignResumesToTheUninterruptedReport) {
  // Enough runs that the kill lands part-way: 30 for the evaluation and each of 3 points, one thread.
  const std::string campaign =
      "evaluate --runs 30 --seed 3 --methods kalman,lsq --set dt=0.5 --set duration=150 "
      "--sweep sigma=0.5:1.5:3 --threads 1";
  const fs::path whole = fresh("whole"), resumed = fresh("resumed"), checkpoint = fresh("killed.ckpt");
  const CommandResult uninterrupted = run_accelid(campaign + " -o " + whole.string());
  ASSERT_EQ(uninterrupted.exit_code, 0) << uninterrupted.err;

  const fs::path pid_file = temp_dir() / "killed.pid";
  ASSERT_EQ(std::system((std::string(ACCELID_CLI_PATH) + " " + campaign + " --checkpoint " +
                         checkpoint.string() + " >/dev/null 2>&1 & echo $! > " + pid_file.string())
                            .c_str()),
            0);
  const int pid = std::stoi(read_file(pid_file));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (run_lines(checkpoint) < 5 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ::kill(pid, SIGKILL);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::size_t done = run_lines(checkpoint);
  std::cout << "killed after " << done << " of 120 runs were in the checkpoint\n";
  ASSERT_GE(done, 5u);
  ASSERT_LT(done, 120u) << "the campaign finished before the kill: nothing was tested";

  const CommandResult r =
      run_accelid(campaign + " --checkpoint " + checkpoint.string() + " -o " + resumed.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_same_outputs(uninterrupted, whole, r, resumed);
  EXPECT_EQ(run_lines(checkpoint), 120u);
}

TEST(CliCampaign, CheckpointErrorsAreNamed) {
  const fs::path checkpoint = fresh("errors.ckpt");
  ASSERT_EQ(run_accelid(kCampaign + " --checkpoint " + checkpoint.string()).exit_code, 0);
  std::string more_runs = kCampaign;
  more_runs.replace(more_runs.find("--runs 7"), 8, "--runs 8");
  CommandResult r = run_accelid(more_runs + " --checkpoint " + checkpoint.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--checkpoint"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("runs = 7 there, 8 here"), std::string::npos) << r.err;
  r = run_accelid(kCampaign + " --checkpoint " + (temp_dir() / "no-such-dir" / "x.ckpt").string());
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("no-such-dir"), std::string::npos) << r.err;
  // A truncated last line is dropped (that run is redone) and said so on stderr.
  const std::string full = read_file(checkpoint);
  write_file(checkpoint, full.substr(0, full.size() - 50));
  r = run_accelid(kCampaign + " --checkpoint " + checkpoint.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
  EXPECT_EQ(run_lines(checkpoint), 4u * 7u);  // every run of the evaluation and the 3 sweep points, once
}

}  // namespace
}  // namespace accelid::test
