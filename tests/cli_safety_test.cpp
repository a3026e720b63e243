// tests/cli_safety_test.cpp: the CLI never destroys a file, never loses a report quietly, and refuses what is
// wrong (docs/errors.md). Each case runs the built `accelid` end to end.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "../apps/option_owners.hpp"
#include "cli_test_util.hpp"

extern char** environ;

namespace accelid::test {
namespace {

namespace fs = std::filesystem;

const std::string kKalman = "estimate --method kalman --omega0 0.1 --xi 0.005 ";

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// A fresh folder per test, so that leftover temporary files can be counted.
fs::path folder(const std::string& name) {
  const fs::path d = temp_dir() / ("safety-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::size_t files_in(const fs::path& d) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++n;
  return n;
}

/// A small regular record (t, alpha) of `rows` rows.
std::string record(int rows) {
  std::string text = "t,alpha\n";
  for (int i = 0; i < rows; ++i)
    text += std::to_string(i / 10.0) + "," + std::to_string(100 + (i % 7)) + "\n";
  return text;
}

/// `accelid <args>` with stdout sent to `stdout_path` (e.g. /dev/full); stderr captured.
CommandResult run_to(const std::string& args, const std::string& stdout_path) {
  static int counter = 0;
  const auto err = temp_dir() / ("safety" + std::to_string(counter++) + ".err");
  const std::string command =
      std::string(ACCELID_CLI_PATH) + " " + args + " </dev/null >" + stdout_path + " 2>" + err.string();
  const int status = std::system(command.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_file(err);
  return r;
}

TEST(CliSafety, AnOutputThatIsTheInputByAnyNameIsRefusedAndTheInputKept) {
  const fs::path d = folder("same");
  const std::string input = (d / "same.csv").string();
  const std::string data = record(200);
  write_file(input, data);
  fs::create_symlink(input, d / "link.csv");
  fs::create_hard_link(input, d / "hard.csv");
  const std::string dir = d.string();
  for (const std::string& output :
       {input, dir + "/./same.csv", dir + "/link.csv", dir + "/hard.csv", dir + "/nothing/../same.csv"}) {
    const auto r = run_accelid(kKalman + input + " -o " + output);
    EXPECT_EQ(r.exit_code, 2) << output << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "is the input")) << r.err;
    EXPECT_EQ(read_file(input), data) << "the input was changed through " << output;
  }
  // Standard input redirected from the file that -o names.
  const int status = std::system(
      (std::string(ACCELID_CLI_PATH) + " " + kKalman + "- -o " + input + " <" + input + " 2>/dev/null")
          .c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_EQ(read_file(input), data);
  // The other commands' inputs: a scenario file, a calibration record, a weights file.
  const std::string toml = (d / "s.toml").string();
  write_file(toml, "duration = 10\n");
  auto r = run_accelid("simulate --scenario " + toml + " -o " + toml);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(read_file(toml), "duration = 10\n");
  r = run_accelid("train --calibration " + input + " --omega0 0.1 --xi 0.005 -o " + input);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(read_file(input), data);
  EXPECT_EQ(files_in(d), 4u) << "no temporary file left behind";
}

TEST(CliSafety, AFailedRunLeavesTheEarlierFileUntouchedAndSaysSo) {
  const fs::path d = folder("failed");
  const std::string out = (d / "out.csv").string(), bad = (d / "bad.csv").string();
  write_file(out, "an earlier result\n");
  write_file(bad, record(50) + "5.0,x\n");
  // --dt: the output is opened before the bad row is read.
  const auto r = run_accelid(kKalman + "--dt 0.1 " + bad + " -o " + out);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "bad.csv:52:")) << r.err;
  EXPECT_TRUE(contains(r.err, "was not written")) << r.err;
  EXPECT_EQ(read_file(out), "an earlier result\n");
  EXPECT_EQ(files_in(d), 2u) << "the temporary file was removed";
  // A successful run replaces it whole, with the usual permissions, through a symlink that stays a symlink.
  fs::create_symlink(out, d / "link.csv");
  const std::string good = (d / "good.csv").string();
  write_file(good, record(50));
  const auto ok = run_accelid(kKalman + good + " -o " + (d / "link.csv").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(count_lines(read_file(out)), 51u);
  EXPECT_TRUE(fs::is_symlink(d / "link.csv"));
  struct stat st {};
  ASSERT_EQ(::stat(out.c_str(), &st), 0);
  EXPECT_NE(st.st_mode & 0044, 0u) << "the replaced file kept readable permissions";
}

TEST(CliSafety, EveryWriteErrorNamesTheOutputAndExits3) {
  const fs::path d = folder("full");
  const std::string input = (d / "in.csv").string();
  write_file(input, record(100));
  const std::string commands[] = {
      kKalman + input,
      "simulate --duration 20",
      "coefficients --omega0 0.1 --xi 0.005 --window 50",
      "evaluate --runs 1 --methods kalman --set duration=60",
      "demo --runs 1 --sweep-runs 0 --set duration=200 -o " + (d / "demo").string(),
  };
  for (const std::string& command : commands) {
    const auto to_stdout = run_to(command, "/dev/full");
    EXPECT_EQ(to_stdout.exit_code, 3) << command << ": " << to_stdout.err;
    EXPECT_TRUE(contains(to_stdout.err, "cannot write standard output")) << command << ": " << to_stdout.err;
    if (command.rfind("evaluate", 0) == 0 || command.rfind("demo", 0) == 0) continue;  // files go to a folder
    const auto to_file = run_accelid(command + " -o /dev/full");
    EXPECT_EQ(to_file.exit_code, 3) << command << ": " << to_file.err;
    EXPECT_TRUE(contains(to_file.err, "cannot write '/dev/full'")) << command << ": " << to_file.err;
  }
  const std::string calibration = (d / "c.csv").string();
  ASSERT_EQ(run_accelid("simulate --duration 30 -o " + calibration).exit_code, 0);
  const auto weights = run_accelid("train --calibration " + calibration +
                                   " --omega0 0.1 --xi 0.005 --window 20 "
                                   "--max-epochs 1 -o /dev/full");
  EXPECT_EQ(weights.exit_code, 3) << weights.err;
  EXPECT_TRUE(contains(weights.err, "/dev/full")) << weights.err;
}

TEST(CliSafety, DirectoriesWhereAFileIsNeededAreRefusedNamingThem) {
  const fs::path d = folder("dirs");
  const std::string dir = d.string();
  const std::string input = (d / "in.csv").string();
  write_file(input, record(100));
  const std::string commands[] = {
      "simulate --scenario " + dir,
      "evaluate --runs 1 --scenario " + dir,
      "train --scenario " + dir + " -o " + dir + "/w.json",
      "estimate --method adaline --weights " + dir + " " + input,
      kKalman + dir,
      kKalman + input + " -o " + dir,
      "train --calibration " + dir + " --omega0 0.1 --xi 0.005 -o " + dir + "/w.json",
  };
  for (const std::string& command : commands) {
    const auto r = run_accelid(command);
    EXPECT_EQ(r.exit_code, 3) << command << ": " << r.err;
    EXPECT_TRUE(contains(r.err, dir)) << command << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "directory")) << command << ": " << r.err;
  }
}

TEST(CliSafety, MessagesQuoteAShortExcerptOfTheInput) {
  const fs::path d = folder("excerpt");
  const std::string wide = (d / "wide.csv").string(), endless = (d / "endless.csv").string();
  write_file(wide, "t,alpha\n0," + std::string(100000, '7') + "x\n");
  auto r = run_accelid(kKalman + wide);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "is not a number")) << r.err.substr(0, 300);
  EXPECT_LT(r.err.size(), 300u) << "the field was echoed";
  // A line without an end, larger than the reader's bound (1 MiB): refused without echo, memory bounded.
  write_file(endless, "t,alpha\n0," + std::string(3u << 20, '1'));
  r = run_accelid(kKalman + endless);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "longer than 1 MiB")) << r.err.substr(0, 300);
  EXPECT_LT(r.err.size(), 300u);
}

TEST(CliSafety, AnOptionOfAnotherMethodIsRefusedNamingItsMethod) {
  const fs::path d = folder("options");
  const std::string input = (d / "in.csv").string();
  write_file(input, record(100));
  const std::map<std::string, std::string> values{
      {"--equilibrium", "stable"},   {"--model", "ode"},      {"--phi", "closed"},
      {"--form", "direct"},          {"--gaps", "flag"},      {"--weights", input},
      {"--reference-cols", "a,b,c"}, {"--window", "100"},     {"--memory", "whole"},
      {"--change-memory", "0.5"},    {"--step-budget", "64"}, {"--sweep-budget", "4"}};
  const std::set<std::string> switches{"--diffuse", "--smooth", "--adapt"};
  for (const cli::OptionOwner& row : cli::kEstimateOptionOwners) {
    std::string method;
    for (const char* m : {"kalman", "lsq", "adaline", "adaptive", "window-fit"}) {
      if (std::string(row.methods).find(m) == std::string::npos) {
        method = m;
        break;
      }
    }
    ASSERT_FALSE(method.empty()) << row.flag << " belongs to every method: remove its row";
    const std::string flag(row.flag);
    const std::string value = switches.count(flag) ? "" : (values.count(flag) ? values.at(flag) : "1");
    const std::string weights = method == "adaline" && flag != "--weights" ? " --weights " + input : "";
    const std::string base = method == "adaline" ? "" : " --omega0 0.1 --xi 0.005";
    const auto refused =
        run_accelid("estimate --method " + method + base + weights + " " + flag + " " + value + " " + input);
    EXPECT_EQ(refused.exit_code, 2) << flag << " with " << method << ": " << refused.err;
    EXPECT_TRUE(contains(refused.err, flag + " is an option of --method ")) << refused.err;
    EXPECT_TRUE(contains(refused.err, "--method " + method + " does not use it")) << refused.err;
  }
}

TEST(CliSafety, TrainRefusesOptionsOfTheOtherSourceOfTrainingData) {
  const fs::path d = folder("train-options");
  const std::string calibration = (d / "c.csv").string(), weights = (d / "w.json").string();
  ASSERT_EQ(run_accelid("simulate --duration 30 -o " + calibration).exit_code, 0);
  auto r = run_accelid("train --calibration " + calibration + " --omega0 0.1 --xi 0.005 --records 5 -o " +
                       weights);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--records is an option of --scenario; --calibration does not use it"))
      << r.err;
  r = run_accelid("train --scenario default --dt 0.1 -o " + weights);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--dt is an option of --calibration; --scenario does not use it")) << r.err;
  EXPECT_FALSE(fs::exists(weights));
}

TEST(CliSafety, InvalidValuesNameTheFlag) {
  const fs::path d = folder("flags");
  const std::string input = (d / "in.csv").string();
  write_file(input, record(100));
  const std::pair<std::string, std::string> cases[] = {
      {kKalman + "--q-r -1 " + input, "--q-r = -1"},
      {kKalman + "--gate -2 " + input, "--gate = -2"},
      {"estimate --method adaptive --omega0 0.1 --xi 0.005 --outlier-gate 0 " + input, "--outlier-gate = 0"},
      {"estimate --method lsq --omega0 0.1 --xi 0.005 --window-s 0.1 " + input,
       "--window-s = 0.1 is out of range"},
      {"simulate --seed -1", "--seed: '-1' is not a seed"},
      {"simulate --seed 1e23", "--seed: '1e23' is not a seed"},
      {"evaluate --runs 0", "--runs: '0': must be a whole number >= 1"},
      {"train --scenario default --equilibrium sideways -o w.json", "--equilibrium"},
  };
  for (const auto& [command, message] : cases) {
    const auto r = run_accelid(command);
    EXPECT_EQ(r.exit_code, 2) << command << ": " << r.err;
    EXPECT_TRUE(contains(r.err, message)) << command << ": " << r.err;
    EXPECT_FALSE(contains(r.err, "q_r") || contains(r.err, "gate_chi2") || contains(r.err, "outlier_gate"))
        << r.err;
    EXPECT_LT(r.err.size(), 400u) << r.err;
  }
}

TEST(CliSafety, TrainUsesEquilibriumAndUnitsWithAScenario) {
  const fs::path d = folder("train");
  const std::string weights = (d / "w.json").string();
  const auto r = run_accelid(
      "train --scenario default --equilibrium unstable --units deg --window 50 --records 1 "
      "--max-epochs 1 -o " +
      weights);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string json = read_file(weights);
  EXPECT_TRUE(contains(json, "\"equilibrium\": \"unstable\"")) << json.substr(0, 600);
  EXPECT_TRUE(contains(json, "\"units\": \"deg\"")) << json.substr(0, 600);
}

TEST(CliSafety, TrainSkipsCalibrationWindowsOverWhichTheReferenceChanges) {
  const fs::path d = folder("step");
  const std::string calibration = (d / "c.csv").string(), weights = (d / "w.json").string();
  // A sharp 10" step of alpha_P at 100 s (tanh of width 1 ms: exactly constant on either side in doubles).
  auto r = run_accelid(
      "simulate --duration 200 --set alpha_p_step=10 --set step_time=100 --set step_width=0.001 -o " +
      calibration);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_accelid("train --calibration " + calibration +
                  " --omega0 0.1 --xi 0.005 --window 300 --stride 10 "
                  "--max-epochs 2 -o " +
                  weights);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Windows of 300 samples ending every 10th sample contain the step for 300 of the 2000 ends: 30 windows.
  EXPECT_TRUE(contains(r.err, "30 training windows skipped: the reference alpha_p_true changes")) << r.err;
}

TEST(CliSafety, SmallerCases) {
  const fs::path d = folder("small");
  const std::string input = (d / "in.csv").string();
  write_file(input, record(2000));
  // --window-periods 1 is one period (rounded to the nearest sample), not "shorter than one period".
  auto r = run_accelid("estimate --method lsq --omega0 0.1 --xi 0.005 --window-periods 1 " + input + " -o " +
                       (d / "o.csv").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(contains(r.err, "shorter than one period")) << r.err;
  // --follow with a regular file is refused (it would not be followed), naming the way that works.
  r = run_accelid(kKalman + "--follow " + input);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "tail -f")) << r.err;
  // Spreadsheet exports are read as they are: the delimiter is detected, quotes are dropped.
  const std::pair<std::string, std::string> headers[] = {{"t;alpha\n0;1\n0,1;2\n", "semicolon"},
                                                         {"t\talpha\n0\t1\n0.1\t2\n", "tab"},
                                                         {"\"t\",\"alpha\"\n0,1\n0.1,2\n", "comma"}};
  for (const auto& [text, name] : headers) {
    r = run_accelid(kKalman + "--summary -", text);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(contains(r.err, "fields separated by " + name)) << r.err;
  }
  r = run_accelid(kKalman + "-", "t,alpha,t\n0,1,2\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "column name 't' appears twice")) << r.err;
  // Times as written in the file, and no "give --dt" when --dt was given.
  r = run_accelid(kKalman + "--dt 0.1 -", "t,alpha\n0,1\n0.1,2\n0.25,3\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "time step 0.15 s is not a whole multiple of dt = 0.1 s, the dt given"))
      << r.err;
  EXPECT_FALSE(contains(r.err, "give --dt")) << r.err;
}

/// The names in `d` of accelid's temporary files and folders (".NAME.accelid-XXXXXX").
std::vector<std::string> temporaries_in(const fs::path& d) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(d)) {
    const std::string name = e.path().filename().string();
    if (contains(name, ".accelid-")) out.push_back(name);
  }
  return out;
}

bool gnuplot_installed() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

TEST(CliSafety, EvaluateAndDemoStageTheirFiguresAndKeepTheEarlierReportOnFailure) {
  const fs::path d = folder("report");
  const fs::path out = d / "out";
  const std::string evaluate =
      "evaluate --runs 1 --methods kalman --set duration=200 --output " + out.string();
  auto r = run_accelid(evaluate);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string report = read_file(out / "report.md"), curves = read_file(out / "curves.csv");
  EXPECT_TRUE(temporaries_in(out).empty()) << "the staging folder was removed";
  if (gnuplot_installed()) {
    for (const char* figure : {"signal.png", "error.png", "rmse.png"}) {
      EXPECT_TRUE(fs::file_size(out / figure) > 0) << figure;
      EXPECT_TRUE(contains(report, figure)) << figure;
    }
    EXPECT_TRUE(fs::file_size(out / "error.svg") > 0);
  }
  // A file of the report that cannot be replaced (here a folder in its way) fails the run before any file
  // is replaced: exit 3 naming it, the earlier report untouched, no staging folder left.
  fs::remove(out / "evaluation.json");
  fs::create_directories(out / "evaluation.json");
  r = run_accelid(evaluate + " --seed 9");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(contains(r.err, "cannot write '" + (out / "evaluation.json").string() + "': it is a directory"))
      << r.err;
  EXPECT_TRUE(contains(r.err, "was not written")) << r.err;
  // The error names the final path; only the note names the temporary folder it removed.
  EXPECT_FALSE(contains(r.err.substr(0, r.err.find('\n')), ".report.accelid-")) << r.err;
  EXPECT_EQ(read_file(out / "report.md"), report);
  EXPECT_EQ(read_file(out / "curves.csv"), curves);
  EXPECT_TRUE(temporaries_in(out).empty());
  fs::remove(out / "evaluation.json");
  // An input among the files the report would write is refused before the run (exit 2), kept as it was.
  const std::string scenario = "name = \"mine\"\nduration = 100\n";
  write_file(out / "figures.gp", scenario);
  r = run_accelid("evaluate --runs 1 --methods kalman --scenario " + (out / "figures.gp").string() +
                  " --output " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "is the input")) << r.err;
  EXPECT_EQ(read_file(out / "figures.gp"), scenario);
  // A report folder that is a file, a FIFO or a device is refused naming it (exit 3).
  write_file(d / "file", "keep\n");
  ASSERT_EQ(::mkfifo((d / "fifo").c_str(), 0600), 0);
  for (const std::string& folder_path :
       {(d / "file").string(), (d / "fifo").string(), std::string("/dev/full")}) {
    for (const std::string& command : {"evaluate --runs 1 --methods kalman --set duration=60 --output ",
                                       "demo --runs 1 --sweep-runs 0 -o "}) {
      r = run_accelid(command + folder_path);
      EXPECT_EQ(r.exit_code, 3) << command << folder_path << ": " << r.err;
      EXPECT_TRUE(contains(r.err, "'" + folder_path + "': it is not a folder")) << r.err;
    }
  }
  EXPECT_EQ(read_file(d / "file"), "keep\n");
}

TEST(CliSafety, PlotDrawsIntoATemporaryFileAndKeepsTheEarlierFigureOnFailure) {
  if (!gnuplot_installed()) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path d = folder("plot");
  const std::string input = (d / "in.csv").string(), estimate = (d / "est.csv").string();
  write_file(input, record(300));
  ASSERT_EQ(run_accelid(kKalman + input + " -o " + estimate).exit_code, 0);
  const std::string figure = (d / "est.png").string();
  write_file(figure, "an earlier figure");
  // gnuplot failing (here `false`) leaves the earlier figure as it was, and no temporary file.
  auto r = run_accelid("plot " + estimate + " -o " + figure + " --gnuplot false");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(contains(r.err, "no figure written to '" + figure + "'")) << r.err;
  EXPECT_TRUE(contains(r.err, "was not written")) << r.err;
  EXPECT_EQ(read_file(figure), "an earlier figure");
  EXPECT_TRUE(temporaries_in(d).empty());
  // Success replaces it whole; --keep-data's script still names the figure, so it redraws it there.
  const fs::path keep = d / "keep";
  r = run_accelid("plot " + estimate + " -o " + figure + " --keep-data " + keep.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file(figure).substr(1, 3), "PNG");
  EXPECT_TRUE(contains(read_file(keep / "plot.gp"), figure));
  EXPECT_TRUE(fs::exists(keep / "plot_alpha_p.csv"));
  EXPECT_TRUE(temporaries_in(d).empty());
  EXPECT_TRUE(temporaries_in(keep).empty());
  // A symlink (here dangling) is followed: the file it names is written, the link kept.
  fs::create_symlink("target.png", d / "link.png");
  r = run_accelid("plot " + estimate + " -o " + (d / "link.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(d / "link.png"));
  EXPECT_EQ(read_file(d / "target.png").substr(1, 3), "PNG");
  // The figure may not be an input (exit 2), nor a folder (exit 3).
  const std::string estimate_png = (d / "est-as.png").string();
  fs::copy_file(estimate, estimate_png);
  r = run_accelid("plot --format csv " + estimate_png + " -o " + estimate_png);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "is the input")) << r.err;
  EXPECT_EQ(read_file(estimate_png), read_file(estimate));
  fs::create_directories(d / "dir.png");
  r = run_accelid("plot " + estimate + " -o " + (d / "dir.png").string());
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(contains(r.err, "it is a directory")) << r.err;
}

/// Starts `accelid args...` with the default signal actions, stdout and stderr to /dev/null, stdin from
/// `stdin_fd` (or /dev/null).
pid_t start_accelid(const std::vector<std::string>& args, int stdin_fd = -1) {
  std::vector<std::string> argv{ACCELID_CLI_PATH};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> pointers;
  for (auto& a : argv) pointers.push_back(a.data());
  pointers.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (stdin_fd >= 0)
    posix_spawn_file_actions_adddup2(&actions, stdin_fd, STDIN_FILENO);
  else
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t defaults, none;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  sigemptyset(&none);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setsigmask(&attributes, &none);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
  pid_t pid = -1;
  const int error = posix_spawn(&pid, pointers[0], &actions, &attributes, pointers.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  return error == 0 ? pid : -1;
}

/// Waits (at most 120 s: ASan is slow) until a temporary of accelid's appears in `d`, then sends `signal`;
/// returns waitpid's status.
int signal_once_writing(pid_t pid, const fs::path& d, int signal) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (temporaries_in(d).empty() && std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return status;  // ended before it wrote anything
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(pid, signal);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

TEST(CliSafety, SigintAndSigtermRemoveTheTemporaryFilesAndKeepTheEarlierOnes) {
  const fs::path d = folder("signal");
  const std::string earlier = "an earlier file\n";
  // simulate writing a large record (about 35 MB: it is stopped long before it ends).
  const std::string record_path = (d / "big.csv").string();
  for (const int signal : {SIGINT, SIGTERM}) {
    write_file(record_path, earlier);
    const pid_t pid = start_accelid({"simulate", "--duration", "50000", "-o", record_path});
    ASSERT_GT(pid, 0);
    const int status = signal_once_writing(pid, d, signal);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == signal)
        << "simulate ended by signal " << signal << " (status " << status << ")";
    EXPECT_EQ(temporaries_in(d), std::vector<std::string>{}) << "signal " << signal;
    EXPECT_EQ(read_file(record_path), earlier);
  }
  // estimate keeps SIGINT for its clean stop; SIGTERM ends it like the others: a live stream that has sent
  // some rows and then stays silent, the output's temporary file removed, the earlier file untouched.
  {
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const std::string estimate_out = (d / "est.csv").string();
    write_file(estimate_out, earlier);
    const pid_t est = start_accelid({"estimate", "--method", "kalman", "--omega0", "0.1", "--xi", "0.005",
                                     "--dt", "0.1", "-", "-o", estimate_out},
                                    fds[0]);
    ASSERT_GT(est, 0);
    ::close(fds[0]);
    const std::string rows = record(100);
    ASSERT_EQ(::write(fds[1], rows.data(), rows.size()), static_cast<ssize_t>(rows.size()));
    const int est_status = signal_once_writing(est, d, SIGTERM);
    ::close(fds[1]);
    EXPECT_TRUE(WIFSIGNALED(est_status) && WTERMSIG(est_status) == SIGTERM) << "status " << est_status;
    EXPECT_EQ(temporaries_in(d), std::vector<std::string>{});
    EXPECT_EQ(read_file(estimate_out), earlier);
  }
  // evaluate while it writes its report folder (the staging folder, gnuplot perhaps running in it).
  const fs::path out = d / "out";
  fs::create_directories(out);
  write_file(out / "report.md", earlier);
  const pid_t pid = start_accelid(
      {"evaluate", "--runs", "1", "--methods", "lsq", "--set", "duration=5000", "--output", out.string()});
  ASSERT_GT(pid, 0);
  const int status = signal_once_writing(pid, out, SIGINT);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) << "status " << status;
  EXPECT_EQ(temporaries_in(out), std::vector<std::string>{});
  EXPECT_EQ(read_file(out / "report.md"), earlier);
  // A gnuplot still running would write its figures into a folder it re-creates: none appears.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(temporaries_in(out), std::vector<std::string>{});
  EXPECT_EQ(files_in(out), 1u);
}

TEST(CliSafety, HelpVersionAndEveryInputOfEveryCommandAreCheckedToo) {
  const fs::path d = folder("review");
  // --help and --version are output: lost to a full disk is exit 3, not a silent 0.
  for (const std::string& command : {"--help", "--version", "plot --help", "simulate --version"}) {
    const auto r = run_to(command, "/dev/full");
    EXPECT_EQ(r.exit_code, 3) << command << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "cannot write standard output")) << command << ": " << r.err;
  }
  EXPECT_EQ(run_accelid("--help").exit_code, 0);
  // A folder as calibrate's input or as evaluate's checkpoint: exit 3 naming it (was exit 1 with
  // libstdc++'s "basic_filebuf::underflow" or a checkpoint format message).
  const std::string dir = d.string();
  for (const std::string& command :
       {"calibrate --omega0 0.1 --xi 0.005 --known-col k " + dir + " -o " + dir + "/c.json",
        "evaluate --runs 1 --methods kalman --set duration=60 --checkpoint " + dir}) {
    const auto r = run_accelid(command);
    EXPECT_EQ(r.exit_code, 3) << command << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "'" + dir + "'") && contains(r.err, "irectory")) << command << ": " << r.err;
  }
  // plot options that would change nothing are refused naming them (exit 2), as estimate's are.
  const std::string input = (d / "in.csv").string(), estimate = (d / "est.csv").string();
  write_file(input, record(300));
  ASSERT_EQ(run_accelid(kKalman + input + " -o " + estimate).exit_code, 0);
  const std::string figure = " -o " + (d / "f.png").string();
  auto r = run_accelid("plot " + estimate + " --columns kalman" + figure);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--columns is an option of a binary estimate")) << r.err;
  for (const char* flag : {"--time-col", "--signal-col"}) {
    r = run_accelid("plot " + estimate + " " + flag + " x" + figure);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, std::string(flag) + " is an option of --input")) << r.err;
  }
  // evaluate: a method key of a method it does not run is refused (it would change nothing).
  r = run_accelid("evaluate --runs 1 --methods lsq --set kalman_q_r=1e-6 --set duration=60");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--set kalman_q_r is a key of --methods kalman")) << r.err;
  // --gnuplot by a relative path is the caller's file, and its failure message is quoted (80 bytes at most).
  const std::string fake = (d / "fake-gnuplot").string();
  write_file(fake, "#!/bin/sh\necho 'line 3: the fault of a fake gnuplot' >&2\nexit 1\n");
  fs::permissions(fake, fs::perms::owner_all);
  r = run_accelid("plot " + estimate + figure + " --gnuplot " + fs::relative(fake).string());
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(contains(r.err, "failed: line 3: the fault of a fake gnuplot")) << r.err;
  EXPECT_FALSE(fs::exists(d / "f.png"));
  EXPECT_TRUE(temporaries_in(d).empty());
}

}  // namespace
}  // namespace accelid::test
