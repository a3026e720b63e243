// tests/parameter_hold_test.cpp: the parameter hold (parameter_hold.hpp) and the timed steps' edge cases
// (adaptive_ekf.hpp and kalman_filter.hpp, "Timed steps" / "Time steps"): no dt aborts or runs unbounded.
#include "accelid/estimate/adaptive/parameter_hold.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/simulate/simulator.hpp"
#include "adaptive_test_util.hpp"

namespace accelid {
namespace {

using adaptive::ParameterHold;

TEST(ParameterHold, HoldsBelowTheThresholdAndResumesAboveTwiceIt) {
  ParameterHold hold(3.0);
  EXPECT_FALSE(hold.update(10.0, 1.0));
  EXPECT_FALSE(hold.update(3.1, 1.0));
  EXPECT_TRUE(hold.update(2.9, 1.0));  // below 3 sigma
  EXPECT_EQ(hold.held_since(), 3);
  EXPECT_TRUE(hold.update(5.9, 1.0));  // hysteresis: not yet above 6 sigma
  EXPECT_TRUE(hold.update(kNaN, 1.0));  // no amplitude: no change
  EXPECT_FALSE(hold.update(6.1, 1.0));
  EXPECT_EQ(hold.holds(), 1);
  EXPECT_TRUE(hold.update(0.0, 1.0));
  EXPECT_EQ(hold.holds(), 2);
  EXPECT_EQ(hold.held_since(), 7);
  hold.reset();
  EXPECT_FALSE(hold.held());
  EXPECT_EQ(hold.holds(), 0);
  ParameterHold never(0.0);
  EXPECT_FALSE(never.update(0.0, 1.0));
}

// A swing that decays into the noise within the record (xi = 0.02: 3 sigma after ~320 s), then 2,700 s of
// noise: the parameters are held from about 3 sigma on and stay within 3 std (and 0.1 %) of the truth; alpha_P
// goes on. Without the hold (hold_amplitude = 0) the same record drives w0 off.
Scenario decaying_record(double duration) {
  Scenario s = default_scenario();
  s.xi = 0.02;
  s.assumed_xi = 0.024;
  s.assumed_omega0 = 0.098;
  s.duration = duration;
  return s;
}

TEST(ParameterHold, AdaptiveEkfHoldsParametersOnceTheSwingIsInTheNoise) {
  const Scenario s = decaying_record(3000.0);
  for (const std::uint64_t seed : {1u, 2u}) {
    const SimulatedRecord record = simulate(s, seed);
    AdaptiveEkf ekf(s.assumed_parameters());
    std::vector<double> held(1);
    long first_held = -1;
    Estimate e;
    for (std::size_t i = 0; i < record.alpha.size(); ++i) {
      e = ekf.step(record.alpha[i]);
      ekf.extra_outputs(record.t[i], e, held);
      if (held[0] == 1.0 && first_held < 0) first_held = static_cast<long>(i);
    }
    std::printf(
        "seed %llu: held from t = %.1f s; final w0 %.8f +- %.2g, xi %.6f +- %.2g, alpha_P %.4f +- %.3g\n",
        static_cast<unsigned long long>(seed), first_held * s.dt, e.omega0, e.omega0_std, e.xi, e.xi_std,
        e.alpha_p, e.alpha_p_std);
    ASSERT_GE(first_held, 0);
    // Held where the true swing is near 3 sigma: A e^{-xi t} = 3" at t = ln(1800 / 3) / xi = 320 s.
    const double t_held = static_cast<double>(first_held) * s.dt;
    EXPECT_GT(t_held, 250.0);
    EXPECT_LT(t_held, 400.0);
    EXPECT_EQ(held[0], 1.0);
    EXPECT_TRUE(ekf.parameter_hold().held());
    EXPECT_LT(std::abs(e.omega0 - s.omega0), 3.0 * e.omega0_std);
    EXPECT_LT(std::abs(e.omega0 - s.omega0), 1e-3 * s.omega0);
    EXPECT_LT(std::abs(e.xi - s.xi), 3.0 * e.xi_std);
    // alpha_P goes on: the last row is a finite estimate within 4 of its std.
    EXPECT_TRUE(e.status == Status::kOk || e.status == Status::kModelMismatch);
    EXPECT_LT(std::abs(e.alpha_p - s.alpha_p), 4.0 * e.alpha_p_std);
  }
}

// A release every 1,000 s (simulate.release_interval): after each release the parameters resume from their
// held values, and w0 a period after each release is within 3 std of the truth.
TEST(ParameterHold, ReleasesResumeFromTheHeldValues) {
  Scenario s = decaying_record(4000.0);
  s.release_interval = 1000.0;
  const SimulatedRecord record = simulate(s, 3);
  AdaptiveEkf ekf(s.assumed_parameters());
  const auto period_samples = static_cast<std::size_t>(2.0 * std::numbers::pi / s.omega0 / s.dt);
  int checked = 0;
  for (std::size_t i = 0; i < record.alpha.size(); ++i) {
    const Estimate e = ekf.step(record.alpha[i]);
    const std::size_t since_release = i % static_cast<std::size_t>(s.release_interval / s.dt);
    if (i > period_samples * 4 && since_release == period_samples) {
      std::printf("release at %.0f s: w0 %.8f +- %.2g, xi %.6f +- %.2g, held %d\n", record.t[i] - 62.8,
                  e.omega0, e.omega0_std, e.xi, e.xi_std, ekf.parameter_hold().held() ? 1 : 0);
      EXPECT_FALSE(ekf.parameter_hold().held());
      EXPECT_LT(std::abs(e.omega0 - s.omega0), 3.0 * e.omega0_std);
      EXPECT_LT(std::abs(e.xi - s.xi), 3.0 * e.xi_std);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 3);
  EXPECT_GE(ekf.parameter_hold().holds(), 3);
}

// Timed steps: every dt is a row, none aborts, none costs more than kMaxBridgedSubsteps sub-steps.
TEST(TimedStepEdges, AdaptiveEkfTakesAnyDt) {
  Scenario s = default_scenario();
  s.duration = 1000.0;
  const SimulatedRecord record = simulate(s, 5);
  AdaptiveEkf ekf(s.assumed_parameters());
  std::size_t i = 0;
  for (; i < 3000; ++i) (void)ekf.step(record.alpha[i]);
  ASSERT_TRUE(ekf.started());
  const adaptive::State before = ekf.state();
  for (const double dt : {kNaN, std::numeric_limits<double>::infinity(), 0.0, -0.1, -kNaN}) {
    const Estimate e = ekf.step(record.alpha[i], dt);
    EXPECT_EQ(e.status, Status::kGap) << dt;
    EXPECT_EQ(ekf.state(), before) << dt;  // nothing predicted, nothing updated
  }
  // A denormal step: two samples at one time, a finite estimate.
  const Estimate tiny = ekf.step(record.alpha[i], 4.9e-324);
  EXPECT_TRUE(std::isfinite(tiny.alpha_p));
  EXPECT_NE(tiny.status, Status::kNumericalFailure);
  ++i;
  EXPECT_EQ(ekf.max_bridged_step(), AdaptiveEkf::kMaxBridgedSubsteps * s.dt);  // one sub-step per sample
  // A step the filter bridges (500 s) and ones it does not (a glitch of 3e8 s, 1e300 s, 1e5 s): those
  // restart the start-up at that sample.
  const Estimate bridged = ekf.step(record.alpha[i++], 500.0);
  EXPECT_TRUE(std::isfinite(bridged.alpha_p));
  EXPECT_EQ(ekf.long_gaps(), 0);
  EXPECT_EQ(ekf.step(record.alpha[i++], 3e8).status, Status::kWarmup);
  EXPECT_FALSE(ekf.started());
  EXPECT_EQ(ekf.long_gaps(), 1);
  // The start-up again: a whole window on the nominal grid, then 1e300 s and 1e5 s restart it too.
  // (The window, then the deferred start-up work and the re-reading of the window: adaptive_ekf.hpp,
  // "Bounded step".)
  const std::size_t window = ekf.startup_samples();
  for (std::size_t k = 0; k < window || !ekf.started(); ++k) (void)ekf.step(record.alpha[i++]);
  ASSERT_TRUE(ekf.started());
  for (const double dt : {1e300, 1e5}) {
    EXPECT_EQ(ekf.step(record.alpha[i++], dt).status, Status::kWarmup) << dt;
    EXPECT_FALSE(ekf.started());
    for (std::size_t k = 0; k < window || !ekf.started(); ++k) (void)ekf.step(record.alpha[i++]);
  }
  EXPECT_EQ(ekf.long_gaps(), 3);
  // Before the start, any dt joins the start-up (the nominal grid) or is not used (absurd dt).
  (void)ekf.step(record.alpha[i++], 3e8);
  ASSERT_FALSE(ekf.started());
  for (const double dt : {kNaN, -1.0, 1e300, 4.9e-324})
    EXPECT_EQ(ekf.step(record.alpha[i++], dt).status, Status::kWarmup);
}

// Near the unstable equilibrium a long step overflows e^{nu dt}: that row is numerical_failure and the filter
// starts again from the prior at its sample, so the next rows are estimates again (not stuck at Inf).
TEST(TimedStepEdges, KalmanFilterRestartsAfterAStepItCannotBridge) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0, .equilibrium = Equilibrium::kUnstable};
  KalmanFilterOptions options;
  options.sigma = 1.0;
  KalmanFilter kalman(p, options);
  for (int i = 0; i < 50; ++i) (void)kalman.step(100.0);
  EXPECT_EQ(kalman.step(100.0, 3e8).status, Status::kNumericalFailure);
  const Estimate next = kalman.step(100.0, 1.0);
  EXPECT_NE(next.status, Status::kNumericalFailure);
  EXPECT_TRUE(std::isfinite(next.alpha_p));
  EXPECT_EQ(kalman.sample_count(), 52);
}

TEST(TimedStepEdges, KalmanFilterTakesAnyDt) {
  const Scenario s = default_scenario();
  const SimulatedRecord record = simulate(s, 6);
  for (const double q_r : {0.0, 1e-3}) {
    KalmanFilterOptions options;
    options.sigma = s.sigma;
    options.q_r = q_r;
    KalmanFilter kalman(s.assumed_parameters(), options);
    std::size_t i = 0;
    for (; i < 1000; ++i) (void)kalman.step(record.alpha[i]);
    const Vector3 before = kalman.state();
    for (const double dt : {kNaN, std::numeric_limits<double>::infinity(), 0.0, -0.1}) {
      const Estimate e = kalman.step(record.alpha[i], dt);
      EXPECT_EQ(e.status, Status::kGap) << dt;
      EXPECT_EQ(kalman.state(), before) << dt;
    }
    EXPECT_TRUE(std::isfinite(kalman.step(record.alpha[i++], 4.9e-324).alpha_p));
    // Huge steps: a status, never an abort; the filter goes on afterwards.
    for (const double dt : {3e8, 1e300}) {
      const Estimate e = kalman.step(record.alpha[i++], dt);
      std::printf("q_r %g, dt %g: status %s, alpha_p %g\n", q_r, dt, std::string(to_string(e.status)).c_str(),
                  e.alpha_p);
      EXPECT_TRUE(e.status == Status::kOk || e.status == Status::kNumericalFailure ||
                  e.status == Status::kModelMismatch || e.status == Status::kOutlier);
    }
  }
}

}  // namespace
}  // namespace accelid
