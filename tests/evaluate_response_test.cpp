// The response of an estimator to a change of alpha_P, measured by simulation (evaluate/response.hpp): the LSQ
// against its own coefficients (a second formulation), the adaptive estimator against docs/tracking.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "accelid/evaluate/methods.hpp"
#include "accelid/evaluate/response.hpp"
#include "accelid/simulate/scenario.hpp"

namespace accelid {
namespace {

TEST(EstimatorResponse, LsqStepAndFrequencyResponseAreThoseOfItsCoefficients) {
  Scenario s = default_scenario();
  s.step_time = 300.05;  // between two samples: the first sample after it sees the whole step
  const MethodFactory factory(s, {Method::kLsq});
  const ResponseOptions o{.step = 0.5, .runs = 1, .seed = 3, .frequencies = 50, .after = 300.0};
  const EstimatorResponse r = measure_response(
      s, [&] { return factory.make(Method::kLsq); }, o);
  const LsqCoefficients c = lsq_coefficients(s.assumed_parameters(), factory.window());
  const int window = factory.window();
  // A linear estimator's paired response is noise-free: s_k = sum of the newest k + 1 coefficients of alpha_P.
  double cumulative = 0.0;
  for (std::size_t k = 0; k < r.step_response.size(); ++k) {
    if (static_cast<int>(k) < window) cumulative += c.rows(0, window - 1 - static_cast<int>(k));
    ASSERT_NEAR(r.step_response[k], cumulative, 1e-8) << "k " << k;
  }
  EXPECT_NEAR(r.final_value, 1.0, 1e-8);
  // The mean delay (centroid) is the coefficients' centroid, the LSQ's t - t_ref: sum_k l_P,(K-1-k) k dt after
  // the first sample past the step.
  double centroid = 0.0;
  for (int k = 0; k < window; ++k) centroid += c.rows(0, window - 1 - k) * static_cast<double>(k) * s.dt;
  EXPECT_NEAR(r.centroid, r.t.front() + centroid, 1e-6);
  EXPECT_DOUBLE_EQ(r.centroid, response_centroid(r));
  for (const FrequencyPoint& p : r.frequency) {
    const double expected = std::abs(lsq_frequency_response(c, s.dt, 2.0 * std::numbers::pi * p.frequency));
    EXPECT_NEAR(p.magnitude, expected, 1e-7) << p.frequency << " Hz";
  }
  // The window is 1257 samples = 125.7 s: the last sample of the window reaches 1.
  EXPECT_LE(r.t90, static_cast<double>(window) * s.dt);
  EXPECT_TRUE(std::isfinite(r.f_3db) && std::isfinite(r.f_6db));
  EXPECT_LT(r.f_3db, r.f_6db);
}

TEST(EstimatorResponse, AdaptiveMemoryHasTheDocumentedStepDelayAndRise) {
  // docs/tracking.md, "Response to a step": a 0.5" step on the default scenario, mean of seeds 1-4, against
  // the truth: 50 % delay 73 s, 10-90 % rise 185 s. The same measurement (--baseline truth) within 5 %.
  const Scenario s = default_scenario();
  const MethodFactory factory(s, {Method::kAdaptive});
  const auto make = [&] { return factory.make(Method::kAdaptive); };
  const EstimatorResponse truth =
      measure_response(s, make, {.step = 0.5, .runs = 4, .seed = 1, .after = 300.0, .paired = false});
  std::printf("against the truth, seeds 1-4: delay %.1f s, rise %.1f s\n", truth.step_delay, truth.rise);
  EXPECT_LE(std::abs(truth.step_delay / 73.0 - 1.0), 0.05);
  EXPECT_LE(std::abs(truth.rise / 185.0 - 1.0), 0.05);
  // Paired records take the estimator's own error out; what is left of the 4-seed sample's spread: 16 pairs
  // give 66 s and 181 s, 64 pairs 63 s and 177 s (0.50 N and 1.40 N). Within the tracking test's 0.58 +- 0.1 N.
  const EstimatorResponse paired =
      measure_response(s, make, {.step = 0.5, .runs = 8, .seed = 1, .after = 300.0});
  const double memory = 1258.0 * s.dt;
  std::printf("paired, 8 runs: delay %.1f s (%.2f N), rise %.1f s\n", paired.step_delay,
              paired.step_delay / memory, paired.rise);
  EXPECT_LE(std::abs(paired.step_delay / memory - 0.58), 0.1);
  EXPECT_LE(std::abs(paired.rise / 185.0 - 1.0), 0.1);
}

TEST(EstimatorResponse, RejectsBadOptions) {
  const Scenario s = default_scenario();
  const MethodFactory factory(s, {Method::kLsq});
  const auto make = [&] { return factory.make(Method::kLsq); };
  EXPECT_THROW(measure_response(s, make, {.step = 0.0}), std::invalid_argument);
  EXPECT_THROW(measure_response(s, make, {.runs = 0}), std::invalid_argument);
  EXPECT_THROW(measure_response(s, make, {.after = -1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace accelid
