#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "cli_test_util.hpp"

namespace accelid::test {
namespace {

// alpha_p of the estimator output against alpha_p_true of the record, rows with status ok.
double rmse(const std::string& estimate_csv, const std::string& record_csv) {
  std::istringstream est(estimate_csv), rec(record_csv);
  std::string e, r;
  std::getline(est, e);
  std::getline(rec, r);
  double sum = 0.0;
  int n = 0;
  while (std::getline(est, e) && std::getline(rec, r)) {
    if (e.find(",ok") == std::string::npos) continue;
    std::stringstream ef(e), rf(r);
    std::string t, alpha_p, tr, alpha, truth;
    std::getline(ef, t, ',');
    std::getline(ef, alpha_p, ',');
    std::getline(rf, tr, ',');
    std::getline(rf, alpha, ',');
    std::getline(rf, truth, ',');
    const double d = std::stod(alpha_p) - std::stod(truth);
    sum += d * d;
    ++n;
  }
  return n > 0 ? std::sqrt(sum / n) : INFINITY;
}

// The ADALINE's purpose (docs/theory.md 3.5): trained on a calibration record of the real element, it removes the
// bias that LSQ coefficients for a 2 %-wrong w0 leave (about |eps| A ~ 0.02 x 1800" at the start, docs/theory.md 3.4).
TEST(CliTrain, TrainedAdalineRemovesTheMismatchBiasOfTheNominalLsq) {
  const std::string sim = "simulate --set dt=0.5 --set duration=2000 --set xi=0.001 --set assumed_xi=0.001 ";
  const auto calibration = temp_dir() / "calibration.csv", record = temp_dir() / "record.csv";
  ASSERT_EQ(run_accelid(sim + "--seed 1 -o " + calibration.string()).exit_code, 0);
  ASSERT_EQ(run_accelid(sim + "--seed 2 --phase 2.0 -o " + record.string()).exit_code, 0);
  const auto weights = temp_dir() / "w.json";
  const CommandResult train =
      run_accelid("train --calibration " + calibration.string() +
                  " --omega0 0.098 --xi 0.001 --window 251 --stride 2 -o " + weights.string());
  ASSERT_EQ(train.exit_code, 0) << train.err;
  EXPECT_NE(train.err.find("trained"), std::string::npos);
  const CommandResult adaline =
      run_accelid("estimate --method adaline --weights " + weights.string() + " " + record.string());
  ASSERT_EQ(adaline.exit_code, 0) << adaline.err;
  const CommandResult lsq =
      run_accelid("estimate --method lsq --omega0 0.098 --xi 0.001 --window 251 " + record.string());
  ASSERT_EQ(lsq.exit_code, 0) << lsq.err;
  const std::string truth = read_file(record);
  const double adaline_rmse = rmse(adaline.out, truth), lsq_rmse = rmse(lsq.out, truth);
  EXPECT_LT(adaline_rmse, lsq_rmse / 20.0) << "adaline " << adaline_rmse << " lsq " << lsq_rmse;
  EXPECT_LT(adaline_rmse, 0.5);  // noise floor sigma ||l_P|| = 1/sqrt(251) = 0.063": well within 8x
}

TEST(CliTrain, WeightsFileProblemsAreReported) {
  const auto record = temp_dir() / "r.csv";
  ASSERT_EQ(run_accelid("simulate --duration 20 -o " + record.string()).exit_code, 0);
  CommandResult r = run_accelid("estimate --method adaline " + record.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--weights"), std::string::npos);
  const auto broken = temp_dir() / "broken.json";
  write_file(broken, "{\"format\": \"accelid-adaline-weights\", \"version\": 1, ");
  r = run_accelid("estimate --method adaline --weights " + broken.string() + " " + record.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("broken.json"), std::string::npos) << r.err;
  // A file made for dt = 0.5 s is refused on a 10 Hz record.
  const auto calibration = temp_dir() / "c.csv", weights = temp_dir() / "w05.json";
  ASSERT_EQ(run_accelid("simulate --set dt=0.5 --duration 400 -o " + calibration.string()).exit_code, 0);
  ASSERT_EQ(run_accelid("train --calibration " + calibration.string() +
                        " --omega0 0.1 --xi 0.005 --window 30 -o " + weights.string())
                .exit_code,
            0);
  r = run_accelid("estimate --method adaline --weights " + weights.string() + " " + record.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("dt"), std::string::npos) << r.err;
  r = run_accelid("train --calibration " + calibration.string() +
                  " --omega0 0.1 --xi 0.005 --gamma 1.5 -o x.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("gamma"), std::string::npos) << r.err;
  r = run_accelid("train --omega0 0.1 --xi 0.005 -o x.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--calibration"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace accelid::test
