#include "accelid/evaluate/methods.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) { return e.what(); }
  return {};
}

Scenario small_scenario() {
  Scenario s;
  s.dt = 0.5;
  s.duration = 200.0;
  return s;
}

TEST(EvaluateMethods, NamesRoundTripAndListsParse) {
  for (const Method m : all_methods()) EXPECT_EQ(parse_method(to_string(m)), m);
  EXPECT_EQ(parse_method_list("lsq,kalman"), (std::vector<Method>{Method::kLsq, Method::kKalman}));
  EXPECT_EQ(parse_method_list("lsq,lsq,kalman,lsq"), (std::vector<Method>{Method::kLsq, Method::kKalman}));
  EXPECT_EQ(parse_method_list("all"), all_methods());
  EXPECT_FALSE(all_methods().empty());
}

TEST(EvaluateMethods, BadMethodListsAreNamed) {
  std::string m = message_of([] { (void)parse_method_list("kalman,foo", "--methods"); });
  EXPECT_NE(m.find("--methods"), std::string::npos) << m;
  EXPECT_NE(m.find("'foo'"), std::string::npos) << m;
  EXPECT_NE(m.find("lsq"), std::string::npos) << m;  // lists what is available
  m = message_of([] { (void)parse_method_list("kalman,,lsq"); });
  EXPECT_NE(m.find("empty"), std::string::npos) << m;
  m = message_of([] { (void)parse_method_list(""); });
  EXPECT_NE(m.find("empty"), std::string::npos) << m;
}

TEST(EvaluateMethods, OptionsAreValidatedByName) {
  const auto bad = [](auto change) {
    MethodOptions o;
    change(o);
    return message_of([&] { o.validate(); });
  };
  EXPECT_NE(bad([](MethodOptions& o) { o.window_periods = 0.0; }).find("window_periods"), std::string::npos);
  EXPECT_NE(bad([](MethodOptions& o) { o.kalman_q_r = -1.0; }).find("kalman_q_r"), std::string::npos);
  EXPECT_NE(bad([](MethodOptions& o) { o.adaline_records = 0; }).find("adaline_records"), std::string::npos);
  EXPECT_NE(bad([](MethodOptions& o) { o.adaline_gamma = 1.0; }).find("adaline_gamma"), std::string::npos);
  EXPECT_NE(bad([](MethodOptions& o) { o.adaline_validation = 1.0; }).find("adaline_validation"),
            std::string::npos);
  EXPECT_NE(message_of([] { MethodFactory(small_scenario(), {}); }).find("methods"), std::string::npos);
}

TEST(EvaluateMethods, EstimatorsAreToldTheAssumedParametersOnly) {
  // Second formulation: the factory's LSQ equals a SlidingLsq built by hand from the ASSUMED parameters
  // (bit for bit), and differs from one built from the true parameters.
  Scenario s = small_scenario();
  s.assumed_omega0 = 0.098;
  const SimulatedRecord record = simulate(s, 3);
  const MethodFactory factory(s, {Method::kLsq, Method::kKalman});
  const int window = lsq_window_from_periods(s.assumed_parameters(), 2.0);
  EXPECT_EQ(factory.window(), window);
  SlidingLsq assumed(s.assumed_parameters(), {.window = window, .sigma = 1.0});
  SlidingLsq truth(s.true_parameters(), {.window = window, .sigma = 1.0});
  auto lsq = factory.make(Method::kLsq);
  EXPECT_EQ(lsq->name(), "lsq");
  double largest_difference_to_truth = 0.0;
  for (std::size_t i = 0; i < record.size(); ++i) {
    const double a = lsq->step(record.alpha[i]).alpha_p;
    const double b = assumed.step(record.alpha[i]).alpha_p;
    const double c = truth.step(record.alpha[i]).alpha_p;
    EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << i;
    if (std::isfinite(a))
      largest_difference_to_truth = std::max(largest_difference_to_truth, std::abs(a - c));
  }
  // A 2 % error in w0 with A = 1800" moves alpha_P by tens of arcseconds (docs/theory.md 3.4): far from rounding.
  EXPECT_GT(largest_difference_to_truth, 1.0);
  auto kalman = factory.make(Method::kKalman);
  const auto& filter = static_cast<EstimatorAdapter<KalmanFilter>&>(*kalman).get();
  EXPECT_DOUBLE_EQ(filter.parameters().omega0, 0.098);
  EXPECT_DOUBLE_EQ(filter.parameters().xi, s.assumed_xi);
}

TEST(EvaluateMethods, SigmaIsTheScenarioSigmaInTheScenarioUnits) {
  Scenario s = small_scenario();
  s.units = AngleUnit::kDeg;
  s.sigma = 2.0;  // arcsec, whatever the units (scenario.hpp)
  const MethodFactory factory(s, {Method::kKalman});
  EXPECT_DOUBLE_EQ(factory.sigma(), 2.0 / 3600.0);
  auto kalman = factory.make(Method::kKalman);
  EXPECT_DOUBLE_EQ(static_cast<EstimatorAdapter<KalmanFilter>&>(*kalman).get().options().sigma, 2.0 / 3600.0);
  // Noise-free scenarios still give the filter a positive sigma.
  s.sigma = 0.0;
  EXPECT_DOUBLE_EQ(MethodFactory(s, {Method::kKalman}).sigma(), kNoiseFreeSigmaArcsec / 3600.0);
  // A method not in the factory's list is refused.
  EXPECT_NE(message_of([&] { (void)factory.make(Method::kLsq); }).find("lsq"), std::string::npos);
}

TEST(EvaluateMethods, AdalineTrainedOnTheScenarioRemovesTheMismatchBias) {
  // docs/theory.md 3.5.2: started from the LS weights for a wrong w0 and trained on windows with the true w0, the
  // ADALINE removes the mismatch bias (|eps| A ~ 36" here, 2 % of 1800"), down to the noise. The test asks
  // for a 10x smaller alpha_P RMSE than LSQ with the same wrong w0 over one evaluation record (seed apart
  // from the training seeds), a margin far inside the >100x of docs/theory.md 3.5.
  Scenario s;
  s.dt = 1.0;  // K = 126: the docs/theory.md 3.5 set-up
  s.duration = 600.0;
  s.assumed_omega0 = 0.098;
  MethodOptions m;
  m.adaline_records = 3;
  m.adaline_stride = 2;
  const MethodFactory factory(s, {Method::kLsq, Method::kAdaline}, m);
  ASSERT_TRUE(factory.adaline_training().has_value());
  EXPECT_EQ(factory.adaline_training()->first_seed, kDefaultTrainingSeed);
  EXPECT_GT(factory.adaline_training()->result.updates, 0u);
  MonteCarloOptions o;
  o.runs = 2;
  o.keep_curves = false;
  const MonteCarloResult r = run_monte_carlo(factory, o);
  const double lsq = r.find(Method::kLsq)->alpha_p.rmse();
  const double adaline = r.find(Method::kAdaline)->alpha_p.rmse();
  std::printf("2 %% low w0: LSQ RMSE %.3f\", trained ADALINE %.4f\"\n", lsq, adaline);
  EXPECT_LT(adaline, 0.1 * lsq);
}

}  // namespace
}  // namespace accelid
