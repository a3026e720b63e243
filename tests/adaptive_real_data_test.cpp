// Real data nobody on the team generated (../shared/data/pendulum-free-swing/, see its README): three free
// swings of one rig, released at 90, 135 and 45 degrees, 1000 Hz, 5000 samples each, in degrees, quantised
// to ~0.09 deg, with friction that is not viscous. Each file is raw: two lines of the logger's own preamble,
// then one angle per line, and each record starts while a hand still lifts the pendulum (|alpha| grows for
// the first 120-240 ms). The small-amplitude w0 and the equilibrium alpha_P are the same physical
// quantities in all three.
//
// The test runs exactly what a user runs (docs/real-data.md): the built CLI on the raw files, no trimming,
//     accelid estimate --method adaptive --omega0 10 --xi 0.2 --sigma 0.05 --units deg
//                      --skip-lines 2 --no-header --dt 0.001 FILE
// and checks the targets: final w0 of the three within 0.3 % of each other and each within 1 % of the
// record's own batch fit; final alpha_P within the record's friction dead band of that fit's; no `ok` row of
// the second half whose w0 is more than 1 % off that fit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_fit.hpp"
#include "cli_test_util.hpp"

namespace accelid {
namespace {

using test::run_accelid;

// ACCELID_DATA_DIR points at the records when the shared data folder is elsewhere.
std::filesystem::path data_folder() {
  const char* dir = std::getenv("ACCELID_DATA_DIR");
  return std::filesystem::path(dir != nullptr && *dir != '\0' ? dir : ACCELID_SHARED_DATA_DIR) /
      "pendulum-free-swing";
}
const std::filesystem::path kFolder = data_folder();
const std::string kUserOptions =
    "estimate --method adaptive --omega0 10 --xi 0.2 --sigma 0.05 --units deg --skip-lines 2 --no-header "
    "--dt 0.001 ";

// The angles (degrees) after the two preamble lines: for the reference fit and the dead band only.
std::vector<double> read_angles(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  std::vector<double> angles;
  double value = 0.0;
  while (in >> value) angles.push_back(value);
  return angles;
}

// Coulomb friction of deceleration c takes 2 c / w0^2 off the amplitude per half swing and lets the
// pendulum stop anywhere within c / w0^2 of the equilibrium: the equilibrium is a physical quantity only to
// within that dead band, i.e. half the amplitude lost per half swing. Measured from the turning points of
// the record's second half (small amplitudes, where the friction is most nearly Coulomb).
double dead_band(const std::vector<double>& angles) {
  std::vector<double> turning;
  for (std::size_t k = angles.size() / 2; k + 1 < angles.size(); ++k) {
    const bool peak =
        std::abs(angles[k]) > std::abs(angles[k - 1]) && std::abs(angles[k]) >= std::abs(angles[k + 1]);
    if (peak && (turning.empty() || std::abs(angles[k]) < 0.99 * turning.back()))
      turning.push_back(std::abs(angles[k]));
  }
  std::vector<double> losses;
  for (std::size_t i = 1; i < turning.size(); ++i) losses.push_back(turning[i - 1] - turning[i]);
  std::sort(losses.begin(), losses.end());
  return losses.empty() ? 0.0 : 0.5 * losses[losses.size() / 2];
}

struct Row {
  double omega0 = 0.0, alpha_p = 0.0;
  std::string status;
};

// The CLI's output: the omega0, alpha_p and status columns.
std::vector<Row> parse_output(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::stringstream header(line); std::getline(header, line, ',');) names.push_back(line);
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  const std::size_t w = column("omega0"), p = column("alpha_p"), s = column("status");
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    for (std::stringstream row(line); std::getline(row, line, ',');) fields.push_back(line);
    // An empty field is NaN (warmup rows).
    const auto number = [](const std::string& text) { return text.empty() ? std::nan("") : std::stod(text); };
    rows.push_back({number(fields.at(w)), number(fields.at(p)), fields.at(s)});
  }
  return rows;
}

struct Result {
  Row last;
  double reference_omega0, reference_alpha_p, band;
  long warmup, ok_off_second_half, ok_second_half;
};

TEST(AdaptiveRealData, RawRecordsThroughTheCliFindOneOmega0AndAlphaP) {
  if (!std::filesystem::exists(kFolder)) {
    GTEST_SKIP() << "real data not found: " << kFolder
                 << " (set ACCELID_DATA_DIR to the folder that holds pendulum-free-swing/)";
  }
  std::vector<Result> results;
  for (const char* name : {"pendulum_free_swing_data_01.txt", "pendulum_free_swing_data_02.txt",
                           "pendulum_free_swing_data_03.txt"}) {
    const auto file = kFolder / name;
    const test::CommandResult r = run_accelid(kUserOptions + file.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::vector<Row> rows = parse_output(r.out);
    const std::vector<double> angles = read_angles(file);
    ASSERT_EQ(rows.size(), angles.size()) << name << ": one output row per input sample";
    // The record's own reference: the batch fit of equation (1) (constant w0, xi, alpha_P) to its second
    // half, long after the hand let go.
    const OscillatorParameters guess{.omega0 = 10.0, .xi = 0.2, .dt = 1e-3, .units = AngleUnit::kDeg};
    AdaptiveFitOptions fit_options;
    fit_options.estimate_drift = false;
    const std::span<const double> half = std::span<const double>(angles).subspan(angles.size() / 2);
    const AdaptiveFit fit = AdaptiveFitter(guess, fit_options, half.size()).fit(half);
    ASSERT_TRUE(fit.ok()) << name;
    Result result{rows.back(),
                  fit.x0(adaptive::kOmega0),
                  fit.x0(adaptive::kOffset) * 180.0 / std::numbers::pi,
                  dead_band(angles),
                  0,
                  0,
                  0};
    for (std::size_t k = 0; k < rows.size(); ++k) {
      if (rows[k].status == "warmup") ++result.warmup;
      if (k < rows.size() / 2 || rows[k].status != "ok") continue;
      ++result.ok_second_half;
      if (std::abs(rows[k].omega0 / result.reference_omega0 - 1.0) > 0.01) ++result.ok_off_second_half;
    }
    std::printf(
        "%s: %ld warmup rows; final w0 = %.4f rad/s (%s), batch fit of the second half %.4f; final alpha_P "
        "= %.3f deg, fit %.3f, dead band %.2f deg; second half: %ld ok rows, %ld of them > 1 %% off in w0\n",
        name, result.warmup, result.last.omega0, result.last.status.c_str(), result.reference_omega0,
        result.last.alpha_p, result.reference_alpha_p, result.band, result.ok_second_half,
        result.ok_off_second_half);
    EXPECT_LE(std::abs(result.last.omega0 / result.reference_omega0 - 1.0), 0.01) << name;
    EXPECT_LE(std::abs(result.last.alpha_p - result.reference_alpha_p), result.band) << name;
    EXPECT_EQ(result.ok_off_second_half, 0) << name;
    // The hand-lift is warmup, not estimates: each record starts with one.
    EXPECT_GT(result.warmup, 0) << name;
    results.push_back(result);
  }
  const auto [low, high] =
      std::minmax_element(results.begin(), results.end(),
                          [](const Result& a, const Result& b) { return a.last.omega0 < b.last.omega0; });
  const double spread = (high->last.omega0 - low->last.omega0) / low->last.omega0;
  std::printf("spread of the final w0: %.3f %% (target 0.3 %%)\n", 100.0 * spread);
  EXPECT_LE(spread, 0.003);
  // The first guess was 10 rad/s; the swing's own small-amplitude rate is ~10.96 rad/s.
  EXPECT_GT(low->last.omega0, 10.5);
}

// The same raw files through `--smooth`: the smoother starts where the filter last started, so its `ok` rows
// (all of them, both halves) have the w0 of the record's batch fit within 1 %.
TEST(AdaptiveRealData, RawRecordsThroughTheCliSmoother) {
  if (!std::filesystem::exists(kFolder)) {
    GTEST_SKIP() << "real data not found: " << kFolder
                 << " (set ACCELID_DATA_DIR to the folder that holds pendulum-free-swing/)";
  }
  for (const char* name : {"pendulum_free_swing_data_01.txt", "pendulum_free_swing_data_02.txt",
                           "pendulum_free_swing_data_03.txt"}) {
    const auto file = kFolder / name;
    const test::CommandResult r = run_accelid(kUserOptions + "--smooth " + file.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::vector<Row> rows = parse_output(r.out);
    const std::vector<double> angles = read_angles(file);
    ASSERT_EQ(rows.size(), angles.size()) << name;
    const OscillatorParameters guess{.omega0 = 10.0, .xi = 0.2, .dt = 1e-3, .units = AngleUnit::kDeg};
    AdaptiveFitOptions fit_options;
    fit_options.estimate_drift = false;
    const std::span<const double> half = std::span<const double>(angles).subspan(angles.size() / 2);
    const AdaptiveFit fit = AdaptiveFitter(guess, fit_options, half.size()).fit(half);
    ASSERT_TRUE(fit.ok()) << name;
    long ok = 0, off = 0;
    double worst = 0.0;
    for (const Row& row : rows) {
      if (row.status != "ok") continue;
      ++ok;
      const double error = std::abs(row.omega0 / fit.x0(adaptive::kOmega0) - 1.0);
      worst = std::max(worst, error);
      if (error > 0.01) ++off;
    }
    std::printf("%s, smoothed: %ld ok rows, largest w0 error %.3f %% of the batch fit's %.4f\n", name, ok,
                100.0 * worst, fit.x0(adaptive::kOmega0));
    EXPECT_GT(ok, static_cast<long>(rows.size() / 2)) << name;
    EXPECT_EQ(off, 0) << name;
  }
}

// The summary's final "w0 = X +- S" of an adaptive run.
std::pair<double, double> summary_omega0(const std::string& err) {
  const auto at = err.find(", w0 = ");
  if (at == std::string::npos) return {std::nan(""), std::nan("")};
  const auto pm = err.find(" +- ", at);
  return {std::stod(err.substr(at + 7)),
          pm == std::string::npos ? std::nan("") : std::stod(err.substr(pm + 4))};
}

// The start-up from first guesses of w0 0.5x and 2x the records' w0 (10.96 rad/s, the batch fits'), or
// none, ends at the w0 a start from 10.96 ends at: within 0.1 % (the target; none: 0.3 %), and (with the same --xi)
// within a tenth of the final w0's own std, so that the first guess adds at most 0.5 % to its rms error
// (sqrt(1 + 0.1^2)). Starts a few samples apart end 0.2 % apart on record 02 (the first start on its
// 135 deg swings loses the oscillation, and whether and where it is re-acquired depends on the window):
// the start must be the data's.
TEST(AdaptiveRealData, FinalOmega0DoesNotDependOnTheFirstGuess) {
  if (!std::filesystem::exists(kFolder)) {
    GTEST_SKIP() << "real data not found: " << kFolder
                 << " (set ACCELID_DATA_DIR to the folder that holds pendulum-free-swing/)";
  }
  const std::string options =
      "estimate --method adaptive --sigma 0.05 --units deg --skip-lines 2 --no-header --dt 0.001 --summary ";
  const double truth = 10.96;
  for (const char* name : {"pendulum_free_swing_data_01.txt", "pendulum_free_swing_data_02.txt",
                           "pendulum_free_swing_data_03.txt"}) {
    const auto file = kFolder / name;
    const auto final_w0 = [&](const std::string& guess) {
      const test::CommandResult r = run_accelid(options + guess + " " + file.string() + " -o " +
                                                (test::temp_dir() / "real-guess.csv").string());
      EXPECT_EQ(r.exit_code, 0) << r.err;
      return summary_omega0(r.err);
    };
    const auto [reference, reference_std] = final_w0("--omega0 " + std::to_string(truth) + " --xi 0.2");
    ASSERT_TRUE(std::isfinite(reference) && reference_std > 0.0) << name;
    for (const std::string guess : {"--omega0 " + std::to_string(0.5 * truth) + " --xi 0.2",
                                    "--omega0 " + std::to_string(2.0 * truth) + " --xi 0.2", std::string()}) {
      const auto [w0, w0_std] = final_w0(guess);
      std::printf("%s: %s: final w0 %.6f +- %.6f, from %.2f: %.6f +- %.6f\n", name,
                  guess.empty() ? "no guess" : guess.c_str(), w0, w0_std, truth, reference, reference_std);
      if (!guess.empty()) {
        EXPECT_LE(std::abs(w0 / reference - 1.0), 1e-3) << name << " " << guess;
        EXPECT_LE(std::abs(w0 - reference), 0.1 * reference_std) << name << " " << guess;
      } else {
        // Without --xi, xi's first guess is the data's: another start of the fit, which on record 02 (the
        // first start loses the swing) ends elsewhere; held to the records' spread target (0.3 %).
        EXPECT_LE(std::abs(w0 / reference - 1.0), 3e-3) << name << " (no guess)";
      }
    }
  }
}

}  // namespace
}  // namespace accelid
