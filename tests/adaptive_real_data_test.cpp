// Real data nobody on the team generated (../shared/data/pendulum-free-swing/, see its README): three free
// swings of one rig, released at 90, 135 and 45 degrees, 1000 Hz, 5000 samples each, in degrees, quantised
// to ~0.09 deg, with friction that is not viscous. The small-amplitude w0 and the equilibrium alpha_P are the
// same physical quantities in all three, so the self-calibrating estimator, started from a first guess of
// 10 rad/s, must find the same w0 (spread <= 0.5 %) and the same alpha_P in each.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/adaptive/adaptive_smoother.hpp"

namespace accelid {
namespace {

const std::filesystem::path kFolder = std::filesystem::path(ACCELID_SHARED_DATA_DIR) / "pendulum-free-swing";

// Two header lines, then one angle (degrees) per line.
std::vector<double> read_record(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  std::vector<double> angles;
  double value = 0.0;
  while (in >> value) angles.push_back(value);
  return angles;
}

// Each record starts while the pendulum is still being lifted by hand: |alpha| grows for the first
// 100-250 ms, which is not a free swing and not equation (1). The free swing starts at the first turning
// point, where |alpha| stops growing.
std::size_t release_index(const std::vector<double>& angles) {
  std::size_t k = 1;
  while (k < angles.size() && std::abs(angles[k]) >= std::abs(angles[k - 1])) ++k;
  return k - 1;
}

// Coulomb friction of deceleration c takes 2 c / w0^2 off the amplitude per half swing and lets the
// pendulum stop anywhere within c / w0^2 of the equilibrium: the equilibrium is a physical quantity only to
// within that dead band, i.e. half the amplitude lost per half swing. Measured here from the turning points of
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

struct Result {
  Estimate filtered;
  Estimate smoothed;
  double band;
};

TEST(AdaptiveRealData, SameOmega0AndAlphaPInAllThreeRecords) {
  if (!std::filesystem::exists(kFolder)) {
    GTEST_SKIP() << "real data not found: " << kFolder
                 << " (the shared data folder is absent on this machine)";
  }
  // First guesses: w0 = 10 rad/s (the issue's), xi = 0.1 1/s (the records decay about 2.5 times as fast).
  const OscillatorParameters first_guess{.omega0 = 10.0, .xi = 0.1, .dt = 1e-3, .units = AngleUnit::kDeg};
  AdaptiveEkf::Options options;
  options.memory_whole = true;  // one alpha_P per record (the friction dead band's level)
  // Dry friction: the equivalent viscous xi grows as the amplitude falls (from ~0.2 to ~0.6 1/s over a record),
  // a change of ~5e-3 w0 per period; the default walk (1e-5 per period, for a gravimeter's constant damping)
  // cannot follow it.
  options.xi_walk = 1e-3;
  std::vector<Result> results;
  for (const char* name : {"pendulum_free_swing_data_01.txt", "pendulum_free_swing_data_02.txt",
                           "pendulum_free_swing_data_03.txt"}) {
    const std::vector<double> record = read_record(kFolder / name);
    ASSERT_EQ(record.size(), 5000u) << name;
    const std::vector<double> swing(record.begin() + static_cast<long>(release_index(record)), record.end());
    AdaptiveEkf ekf(first_guess, options);
    Estimate last;
    for (const double value : swing) last = ekf.step(value);
    const Estimate smoothed = AdaptiveSmoother(first_guess, options).smooth(swing).front();
    results.push_back({last, smoothed, dead_band(record)});
    std::printf(
        "%s: free swing from sample %zu; filter w0 = %.4f +/- %.4f rad/s, alpha_P = %.3f +/- %.3f deg, "
        "xi = %.3f 1/s; smoother w0 = %.4f; dead band %.2f deg\n",
        name, release_index(record), last.omega0, last.omega0_std, last.alpha_p, last.alpha_p_std, last.xi,
        smoothed.omega0, results.back().band);
    ASSERT_EQ(last.status, Status::kOk) << name;
  }
  const auto spread = [&](auto field) {
    const auto [low, high] =
        std::minmax_element(results.begin(), results.end(),
                            [&](const Result& a, const Result& b) { return field(a) < field(b); });
    return field(*high) - field(*low);
  };
  const double omega0 = results[0].filtered.omega0;
  const double omega0_spread = spread([](const Result& r) { return r.filtered.omega0; });
  const double alpha_p_spread = spread([](const Result& r) { return r.filtered.alpha_p; });
  const double band = std::min({results[0].band, results[1].band, results[2].band});
  std::printf("spread of w0: %.3f %% (target 0.5 %%); spread of alpha_P: %.3f deg (dead band %.2f deg)\n",
              100.0 * omega0_spread / omega0, alpha_p_spread, band);
  EXPECT_LE(omega0_spread, 0.005 * omega0);
  EXPECT_LE(alpha_p_spread, band);
  // The first guess was 10 rad/s; the swing's own small-amplitude rate is ~11 rad/s (half period ~285 ms).
  EXPECT_GT(omega0, 10.5);
  // The smoother agrees with the filter's final w0 within the same tolerance.
  EXPECT_LE(spread([](const Result& r) { return r.smoothed.omega0; }), 0.005 * omega0);
}

}  // namespace
}  // namespace accelid
