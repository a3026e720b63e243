// Tests of the self-calibrating EKF (adaptive_ekf.hpp): agreement with the paper's (least-squares) filter
// on the linear model with known parameters; convergence from wrong first guesses with consistent standard
// deviations and efficiency against the Cramer-Rao bound (seeded Monte Carlo, bounds from the run count);
// gaps, outliers, reset, units, options; no heap allocation per sample.
#include "accelid/estimate/adaptive/adaptive_ekf.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_fit.hpp"
#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"
#include "test_util.hpp"

// ---- a counting global allocator, to prove that step() allocates nothing at all (Eigen's guard only sees
// Eigen's own allocations; this one sees std::vector and everything else too).
namespace {

// The first row the filter estimates: after its start-up window and the deferred re-reading of it
// (adaptive_ekf.hpp, "Bounded step").
std::size_t first_estimate(const std::vector<accelid::Estimate>& rows) {
  std::size_t k = 0;
  while (k < rows.size() && rows[k].status == accelid::Status::kWarmup) ++k;
  return k;
}
std::atomic<bool> g_count_allocations{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_count_allocations.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace accelid {
namespace {

using adaptive::kAngle;
using adaptive::kOffset;
using adaptive::kOmega0;
using adaptive::kRate;
using adaptive::kXi;

constexpr double kArcsec = test::kArcsecRad;
using test::true_initial_state;
using test::wrong_guesses;

using test::chi_square_quantile;
using test::kZ;

using test::run;

// ---- the paper's filter ---------------------------------------------------------------------------------
// With w0 and xi known and fixed (zero variance, zero walks), a small amplitude (sin a = a to 1e-7) and a
// diffuse prior, the EKF is the Kalman filter of docs/theory.md 2.5, whose R_hat equals the batch LS estimate
// l_P . z over the same samples (docs/theory.md 0.3, verified there to 1e-6"). Differences left: the prior
// (posterior/prior variance ~ (0.03"/1000")^2 = 1e-9, times the 12" offset: 1e-8"), sin vs a (frequency
// shift A^2/16 = 5e-8 at A = 180", bias ~ 5e-8 A = 1e-5"), RK4 (1e-12). Tolerance 1e-3 of the CRB
// (3e-5" at 2 periods), and the filter's P_RR must be the CRB sigma^2 ||l_P||^2 to 1e-3.
TEST(AdaptiveEkf, KnownParametersReproduceThePapersLeastSquaresFilter) {
  const std::uint64_t seed = test::test_seed(801);
  ACCELID_SEED_TRACE(seed);
  Scenario s = default_scenario();
  s.amplitude_deg = 0.05;
  s.alpha_p = 12.0;
  s.duration = 130.0;
  const SimulatedRecord record = simulate(s, seed);
  const OscillatorParameters known = s.true_parameters();
  AdaptiveEkf::Options options;
  options.memory_whole = true;  // the paper's filter has the growing memory
  options.omega0_walk = options.xi_walk = options.drift_walk = 0.0;
  options.estimate_drift = false;
  AdaptiveEkf ekf(known, options);
  adaptive::State x0;
  x0 << 0.0, 0.0, 0.0, known.omega0, known.xi, 0.0;
  const double diffuse = 1000.0 * kArcsec;
  adaptive::Covariance p0 = adaptive::Covariance::Zero();
  p0.diagonal() << diffuse * diffuse, std::pow(known.omega0 * diffuse, 2), diffuse * diffuse, 0.0, 0.0, 0.0;
  ekf.reset(x0, p0, s.sigma);
  const std::vector<Estimate> estimates = run(ekf, record.alpha);
  for (const int window : {628, 1257}) {  // 1 and 2 periods
    const LsqCoefficients lsq = lsq_coefficients(known, window);
    ASSERT_TRUE(lsq.full_rank());
    const Eigen::Map<const Eigen::VectorXd> z(record.alpha.data(), window);
    const double lsq_estimate = lsq.rows.row(0).dot(z);
    const double crb = s.sigma * lsq.noise_gain();
    const Estimate& e = estimates[static_cast<std::size_t>(window - 1)];
    std::printf("K = %d: EKF %.8f\", LS %.8f\", difference %.2e\"; std %.6f\" vs CRB %.6f\"\n", window,
                e.alpha_p, lsq_estimate, e.alpha_p - lsq_estimate, e.alpha_p_std, crb);
    EXPECT_NEAR(e.alpha_p, lsq_estimate, 1e-3 * crb);
    EXPECT_NEAR(e.alpha_p_std, crb, 1e-3 * crb);
    EXPECT_EQ(e.status, Status::kOk);
    // w0, xi stay exactly as given: zero variance, zero walk.
    EXPECT_EQ(e.omega0, known.omega0);
    EXPECT_EQ(e.xi, known.xi);
  }
}

// ---- convergence from wrong first guesses, consistency and efficiency ----------------------------------
// M seeded default-scenario records (docs/theory.md 5.3, 250 s), first guesses 10 % high in w0 and 50 % low in xi.
// Two filters read each record:
//  * "exact": the model of the truth (no random walks; w0 and xi are constant in the scenario). At the end of
//    each record the errors of w0, xi and alpha_P are divided by the filter's own std; if the stds are right,
//    each sum of M squares is chi^2_M, asserted inside the two-sided 99.9 % Wilson-Hilferty interval, for
//    M = 12: [1.8, 36.4]. alpha_P's errors are also divided by the Cramer-Rao bound of the data seen with w0
//    and xi unknown (AdaptiveFitter::cramer_rao_bound at the truth): the same interval then means efficiency,
//    RMSE / CRB <= sqrt(36.4 / 12) = 1.74 at 99.9 % confidence.
//  * "default": the default options, whose small random walks make it slightly conservative on a constant
//    truth: only the upper bound applies to its normalised errors (it must not be overconfident), and its
//    alpha_P must be efficient too.
// Every run must have converged: |w0 / w0_true - 1| < 1e-3, a hundredth of the initial error (the final std
// of w0 is ~3e-5 relative, so this is not a statistical bound but a gross-failure check).
TEST(AdaptiveEkf, ConvergesFromWrongGuessesWithConsistentStandardDeviations) {
  const std::uint64_t seed = test::test_seed(802);
  ACCELID_SEED_TRACE(seed);
  Scenario s = wrong_guesses(default_scenario());
  s.duration = 250.0;
  const int runs = 12;
  const adaptive::State truth = true_initial_state(s);
  const long samples = static_cast<long>(s.sample_count());
  const double crb =
      std::sqrt(AdaptiveFitter(s.true_parameters())
                    .cramer_rao_bound(truth, samples, s.sigma * kArcsec, false)(kOffset, kOffset)) /
      kArcsec;
  // The growing memory (--memory whole): the CRB is the whole record's. (The finite memory against its own
  // window's bound: adaptive_tracking_test.cpp.)
  AdaptiveEkf::Options whole;
  whole.memory_whole = true;
  AdaptiveEkf::Options exact_model = whole;
  exact_model.omega0_walk = exact_model.xi_walk = exact_model.drift_walk = 0.0;
  struct Sums {
    double omega0 = 0.0, xi = 0.0, alpha_p = 0.0, efficiency = 0.0;
  } exact, defaults;
  const auto accumulate = [&](Sums& sums, const Estimate& e, const SimulatedRecord& record, int i) {
    ASSERT_EQ(e.status, Status::kOk) << "run " << i;
    ASSERT_GT(e.omega0_std, 0.0);
    ASSERT_GT(e.xi_std, 0.0);
    EXPECT_LT(std::abs(e.omega0 / s.omega0 - 1.0), 1e-3) << "run " << i;
    sums.omega0 += std::pow((e.omega0 - record.omega0_true.back()) / e.omega0_std, 2);
    sums.xi += std::pow((e.xi - record.xi_true.back()) / e.xi_std, 2);
    const double error = e.alpha_p - record.alpha_p_true.back();
    sums.alpha_p += std::pow(error / e.alpha_p_std, 2);
    sums.efficiency += std::pow(error / crb, 2);
  };
  for (int i = 0; i < runs; ++i) {
    const SimulatedRecord record = simulate(s, seed + static_cast<std::uint64_t>(i));
    AdaptiveEkf exact_ekf(s.assumed_parameters(), exact_model);
    AdaptiveEkf default_ekf(s.assumed_parameters(), whole);
    accumulate(exact, run(exact_ekf, record.alpha).back(), record, i);
    accumulate(defaults, run(default_ekf, record.alpha).back(), record, i);
  }
  for (const auto& [name, sums] : {std::pair{"exact", exact}, std::pair{"default", defaults}}) {
    std::printf(
        "%s: sums of squared normalised errors over %d runs (chi^2_%d): w0 %.1f, xi %.1f, alpha_P %.1f; "
        "RMSE(alpha_P) / CRB = %.2f (CRB %.4f\")\n",
        name, runs, runs, sums.omega0, sums.xi, sums.alpha_p, std::sqrt(sums.efficiency / runs), crb);
  }
  const double low = chi_square_quantile(runs, -kZ), high = chi_square_quantile(runs, kZ);
  for (const double nees : {exact.omega0, exact.xi, exact.alpha_p, exact.efficiency, defaults.efficiency}) {
    EXPECT_GT(nees, low);
    EXPECT_LT(nees, high);
  }
  for (const double nees : {defaults.omega0, defaults.xi, defaults.alpha_p}) EXPECT_LT(nees, high);
}

// ---- gaps -----------------------------------------------------------------------------------------------
// 5 % random gaps (also inside the start-up window) and a 20 s block: every NaN sample after the start-up is
// reported as kGap with a finite, predicted estimate; through the block alpha_P's std does not shrink (no
// data); the result stays within a few std of the gap-free run (7 % fewer samples: ~0.3 std expected).
TEST(AdaptiveEkf, GapsArePredictedThrough) {
  const std::uint64_t seed = test::test_seed(803);
  ACCELID_SEED_TRACE(seed);
  Scenario s = wrong_guesses(default_scenario());
  s.duration = 300.0;
  const SimulatedRecord record = simulate(s, seed);
  std::vector<double> gappy = record.alpha;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (std::size_t i = 0; i < gappy.size(); ++i) {
    if (uniform(rng) < 0.05 || (record.t[i] >= 200.0 && record.t[i] < 220.0)) gappy[i] = kNaN;
  }
  AdaptiveEkf clean_ekf(s.assumed_parameters());
  const Estimate clean = run(clean_ekf, record.alpha).back();
  AdaptiveEkf ekf(s.assumed_parameters());
  const std::vector<Estimate> estimates = run(ekf, gappy);
  double previous_std = kNaN;
  for (std::size_t i = first_estimate(estimates); i < gappy.size(); ++i) {
    const Estimate& e = estimates[i];
    ASSERT_TRUE(std::isfinite(e.alpha_p)) << "sample " << i;
    if (std::isnan(gappy[i])) {
      EXPECT_EQ(e.status, Status::kGap) << "sample " << i;
      EXPECT_TRUE(std::isnan(e.nis));
      if (record.t[i] > 200.0 && record.t[i] < 220.0) EXPECT_GE(e.alpha_p_std, previous_std * (1.0 - 1e-12));
    } else {
      EXPECT_EQ(e.status, Status::kOk) << "sample " << i;
    }
    previous_std = e.alpha_p_std;
  }
  const Estimate& last = estimates.back();
  std::printf("with gaps: alpha_P differs from the gap-free run by %.2f std; w0 error %.2e\n",
              std::abs(last.alpha_p - clean.alpha_p) / last.alpha_p_std, last.omega0 / s.omega0 - 1.0);
  EXPECT_LT(std::abs(last.alpha_p - clean.alpha_p), 3.0 * last.alpha_p_std);
  EXPECT_LT(std::abs(last.alpha_p - record.alpha_p_true.back()), 4.0 * last.alpha_p_std);
}

// ---- outliers -------------------------------------------------------------------------------------------
// 1 % outliers of +/-30 sigma (everywhere, start-up included). After the start-up every one of them must be
// flagged kOutlier (30 sigma is far outside the 5 sqrt(S) gate) and no clean sample (a Gaussian sample is
// beyond 5 sigma with probability 6e-7: ~0.002 expected false alarms in 2900 samples); the estimate must
// stay within 1 std of the clean run (1 % fewer samples: ~0.1 std expected).
TEST(AdaptiveEkf, OutliersAreGatedOut) {
  const std::uint64_t seed = test::test_seed(804);
  ACCELID_SEED_TRACE(seed);
  Scenario s = wrong_guesses(default_scenario());
  s.duration = 300.0;
  const SimulatedRecord record = simulate(s, seed);
  std::vector<double> spiky = record.alpha;
  std::vector<bool> is_outlier(spiky.size(), false);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (std::size_t i = 0; i < spiky.size(); ++i) {
    if (uniform(rng) < 0.01) {
      spiky[i] += (uniform(rng) < 0.5 ? -30.0 : 30.0) * s.sigma;
      is_outlier[i] = true;
    }
  }
  AdaptiveEkf clean_ekf(s.assumed_parameters());
  const Estimate clean = run(clean_ekf, record.alpha).back();
  AdaptiveEkf ekf(s.assumed_parameters());
  const std::vector<Estimate> estimates = run(ekf, spiky);
  long flagged = 0;
  for (std::size_t i = first_estimate(estimates); i < spiky.size(); ++i) {
    EXPECT_EQ(estimates[i].status == Status::kOutlier, is_outlier[i]) << "sample " << i;
    flagged += estimates[i].status == Status::kOutlier ? 1 : 0;
  }
  const Estimate& last = estimates.back();
  std::printf("%ld outliers flagged; alpha_P differs from the clean run by %.2f std\n", flagged,
              std::abs(last.alpha_p - clean.alpha_p) / last.alpha_p_std);
  EXPECT_GT(flagged, 0);
  EXPECT_LT(std::abs(last.alpha_p - clean.alpha_p), last.alpha_p_std);
  // The start-up fit's own gate took the outliers of its window out as well.
  EXPECT_GT(ekf.startup_fit().rejected_samples, 0);
}

// ---- real-time guarantees -------------------------------------------------------------------------------
// The whole record, start-up fit included, under Eigen's malloc guard (Debug builds define
// EIGEN_RUNTIME_NO_MALLOC) and under a counting global operator new.
TEST(AdaptiveEkf, StepNeverAllocates) {
  const std::uint64_t seed = test::test_seed(805);
  ACCELID_SEED_TRACE(seed);
  Scenario s = wrong_guesses(default_scenario());
  // Long enough for the start-up's deferred work (the default step budget) to finish.
  s.duration = 500.0;
  s.dropout_rate = 0.02;
  s.outlier_rate = 0.01;
  const SimulatedRecord record = simulate(s, seed);
  AdaptiveEkf ekf(s.assumed_parameters());
  Estimate last;
  g_allocations = 0;
  g_count_allocations = true;
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(false);
#endif
  for (const double value : record.alpha) last = ekf.step(value);
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(true);
#endif
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(ekf.started());
  EXPECT_TRUE(std::isfinite(last.alpha_p));
}

#ifdef EIGEN_RUNTIME_NO_MALLOC
// The guard above is live: an Eigen heap allocation under it aborts.
TEST(AdaptiveEkfDeathTest, MallocGuardFires) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(64);
        v.setZero();
      },
      "");
}
#endif

TEST(AdaptiveEkf, CountingAllocatorSeesAllocations) {
  g_allocations = 0;
  g_count_allocations = true;
  auto* vector = new std::vector<double>(16);
  g_count_allocations = false;
  delete vector;
  EXPECT_GE(g_allocations.load(), 1);
}

// ---- determinism, units, configuration -----------------------------------------------------------------
TEST(AdaptiveEkf, ResetReproducesTheRun) {
  Scenario s = wrong_guesses(default_scenario());
  s.duration = 150.0;
  const SimulatedRecord record = simulate(s, 7);
  AdaptiveEkf ekf(s.assumed_parameters());
  const std::vector<Estimate> first = run(ekf, record.alpha);
  ekf.reset();
  EXPECT_FALSE(ekf.started());
  const std::vector<Estimate> second = run(ekf, record.alpha);
  for (std::size_t i = 0; i < first.size(); ++i) {
    ASSERT_EQ(first[i].status, second[i].status) << i;
    if (first[i].status == Status::kWarmup) {
      EXPECT_TRUE(std::isnan(first[i].alpha_p));
      continue;
    }
    ASSERT_EQ(first[i].alpha_p, second[i].alpha_p) << i;
    ASSERT_EQ(first[i].omega0, second[i].omega0) << i;
  }
}

// The estimator works in radians internally: the same record in degrees gives the same estimates (to the
// round-off of the unit conversion, amplified by nothing: 1e-9 of a std is asserted).
TEST(AdaptiveEkf, SignalUnitsOnlyScaleTheOutput) {
  Scenario s = wrong_guesses(default_scenario());
  s.duration = 500.0;  // the start-up's deferred work (the default step budget) done
  const SimulatedRecord arcsec = simulate(s, 8);
  std::vector<double> degrees = arcsec.alpha;
  for (double& value : degrees) value /= 3600.0;
  OscillatorParameters deg_params = s.assumed_parameters();
  deg_params.units = AngleUnit::kDeg;
  AdaptiveEkf in_arcsec(s.assumed_parameters());
  AdaptiveEkf in_degrees(deg_params);
  const Estimate a = run(in_arcsec, arcsec.alpha).back();
  const Estimate d = run(in_degrees, degrees).back();
  EXPECT_NEAR(d.alpha_p * 3600.0, a.alpha_p, 1e-9 * a.alpha_p_std);
  EXPECT_NEAR(d.alpha_p_std * 3600.0, a.alpha_p_std, 1e-9 * a.alpha_p_std);
  EXPECT_NEAR(d.alpha_c * 3600.0, a.alpha_c, 1e-6);
  EXPECT_NEAR(d.omega0, a.omega0, 1e-9 * a.omega0_std);
}

TEST(AdaptiveEkf, RejectsBadOptionsNamingThem) {
  const OscillatorParameters p{};
  const auto message = [&](auto change) -> std::string {
    AdaptiveEkf::Options o;
    change(o);
    try {
      AdaptiveEkf ekf(p, o);
    } catch (const std::invalid_argument& e) { return e.what(); }
    return {};
  };
  EXPECT_NE(message([](auto& o) { o.noise_std = -1.0; }).find("noise_std"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.startup_periods = 0.1; }).find("startup_periods"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.alpha_p_walk = -1.0; }).find("alpha_p_walk"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.omega0_walk = kNaN; }).find("omega0_walk"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.startup_inflation = 0.5; }).find("startup_inflation"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.outlier_gate = 0.0; }).find("outlier_gate"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.max_consecutive_outliers = 0; }).find("max_consecutive_outliers"),
            std::string::npos);
  EXPECT_NE(message([](auto& o) { o.fit.search_step = 1.0; }).find("search_step"), std::string::npos);
  EXPECT_EQ(message([](auto&) {}), "");
  EXPECT_THROW(AdaptiveEkf(OscillatorParameters{.dt = 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace accelid
