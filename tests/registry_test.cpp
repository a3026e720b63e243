// The registry builds each method as its concrete class would run, and the interface's hooks say what each
// method has (the column layout of `accelid estimate` is built from them).
#include "accelid/estimate/registry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/estimate/adaptive/adaptive_smoother.hpp"
#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/simulate/simulator.hpp"

namespace accelid {
namespace {

constexpr std::uint64_t kSeed = 20;

Scenario small_scenario() {
  Scenario s;
  s.dt = 0.5;
  s.duration = 300.0;
  return s;
}

// Bit-for-bit equality, NaN equal to NaN (warm-up rows).
void expect_same(const Estimate& a, const Estimate& b, std::size_t i) {
  const auto same = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  EXPECT_TRUE(same(a.alpha_p, b.alpha_p)) << "sample " << i;
  EXPECT_TRUE(same(a.alpha_c, b.alpha_c)) << "sample " << i;
  EXPECT_TRUE(same(a.alpha_s, b.alpha_s)) << "sample " << i;
  EXPECT_TRUE(same(a.alpha_p_std, b.alpha_p_std)) << "sample " << i;
  EXPECT_TRUE(same(a.omega0, b.omega0)) << "sample " << i;
  EXPECT_EQ(a.status, b.status) << "sample " << i;
}

EstimatorSettings settings_for(const OscillatorParameters& p) {
  EstimatorSettings s;
  s.kalman.sigma = 1.0;
  s.lsq.window = lsq_window_from_periods(p, 2.0);
  s.lsq.sigma = 1.0;
  s.adaline.window = s.lsq.window;
  s.adaline.sigma = 1.0;
  s.adaptive.noise_std = 1.0;
  return s;
}

// The concrete estimator the registry should have built, stepped over `alpha`.
template <typename T, typename... Args>
std::vector<Estimate> concrete_run(const std::vector<double>& alpha, Args&&... args) {
  T estimator(std::forward<Args>(args)...);
  std::vector<Estimate> out;
  for (const double a : alpha) out.push_back(estimator.step(a));
  return out;
}

TEST(Registry, EveryMethodIsItsConcreteEstimator) {
  const Scenario scenario = small_scenario();
  const SimulatedRecord record = simulate(scenario, kSeed);
  const OscillatorParameters p = scenario.assumed_parameters();
  const EstimatorSettings s = settings_for(p);
  Adaline::Options adaline = s.adaline;
  adaline.nominal = p;
  for (const Method m : all_methods()) {
    SCOPED_TRACE(std::string(to_string(m)));
    const std::unique_ptr<Estimator> e = make_estimator(m, p, s);
    EXPECT_EQ(e->name(), to_string(m));
    std::vector<Estimate> expected;
    switch (m) {
      case Method::kKalman: expected = concrete_run<KalmanFilter>(record.alpha, p, s.kalman); break;
      case Method::kLsq: expected = concrete_run<SlidingLsq>(record.alpha, p, s.lsq); break;
      case Method::kAdaline: expected = concrete_run<Adaline>(record.alpha, adaline); break;
      case Method::kAdaptive: expected = concrete_run<AdaptiveEkf>(record.alpha, p, s.adaptive); break;
      case Method::kWindowFit: expected = concrete_run<WindowFit>(record.alpha, p, s.window_fit); break;
    }
    std::vector<Estimate> got(record.alpha.size());
    e->run(record.alpha, got);
    ASSERT_EQ(got.size(), expected.size());
    for (std::size_t i = 0; i < got.size(); ++i) expect_same(got[i], expected[i], i);
    // reset() starts over: the first samples again give the same estimates.
    e->reset();
    for (std::size_t i = 0; i < 5; ++i) expect_same(e->step(record.alpha[i]), expected[i], i);
  }
}

TEST(Registry, HooksAgreeWithMethodOutputs) {
  const Scenario scenario = small_scenario();
  const OscillatorParameters p = scenario.assumed_parameters();
  for (const Method m : all_methods()) {
    SCOPED_TRACE(std::string(to_string(m)));
    const std::unique_ptr<Estimator> e = make_estimator(m, p, settings_for(p));
    const MethodOutputs outputs = method_outputs(m);
    EXPECT_EQ(e->identifies_parameters(), outputs.parameters);
    ASSERT_EQ(e->extra_output_names().size(), outputs.extra.size());
    for (std::size_t i = 0; i < outputs.extra.size(); ++i)
      EXPECT_EQ(e->extra_output_names()[i], outputs.extra[i]);
    EXPECT_EQ(e->learns_from_reference(), m == Method::kAdaline);
    EXPECT_EQ(e->can_smooth(), m == Method::kAdaptive);
    if (!e->can_smooth()) EXPECT_THROW((void)e->smooth(std::vector<double>(10, 0.0)), std::logic_error);
    EXPECT_EQ(e->startup_samples() > 0, m == Method::kAdaptive);
  }
  // The layout `accelid estimate` writes: LSQ's amplitudes at t = 0, the adaptive's w0 and xi.
  ASSERT_EQ(method_outputs(Method::kLsq).extra.size(), 3u);
  EXPECT_EQ(method_outputs(Method::kLsq).extra[0], "alpha_c_abs");
  EXPECT_EQ(method_outputs(Method::kLsq).extra[1], "alpha_s_abs");
  EXPECT_EQ(method_outputs(Method::kLsq).extra[2], "t_ref");
  ASSERT_EQ(method_outputs(Method::kAdaptive).extra.size(), 1u);
  EXPECT_EQ(method_outputs(Method::kAdaptive).extra[0], "params_held");
  EXPECT_TRUE(method_outputs(Method::kAdaptive).parameters);
  EXPECT_TRUE(method_outputs(Method::kWindowFit).parameters);
  ASSERT_EQ(method_outputs(Method::kWindowFit).extra.size(), 1u);
  EXPECT_EQ(method_outputs(Method::kWindowFit).extra[0], "t_ref");
  EXPECT_EQ(parse_method("window-fit"), Method::kWindowFit);
}

TEST(Registry, LsqExtraOutputsAreTheAmplitudesAtTheTimeOrigin) {
  const Scenario scenario = small_scenario();
  const SimulatedRecord record = simulate(scenario, kSeed);
  const OscillatorParameters p = scenario.assumed_parameters();
  const std::unique_ptr<Estimator> e = make_estimator(Method::kLsq, p, settings_for(p));
  const OscillationBasis basis = oscillation_basis(p);
  std::vector<double> extra(3);
  int compared = 0;
  for (std::size_t i = 0; i < record.alpha.size(); ++i) {
    const Estimate est = e->step(record.alpha[i]);
    if (est.status != Status::kOk) continue;
    const double t = record.t[i];
    e->extra_outputs(t, est, extra);
    const Vector2 abs = amplitudes_at_absolute_origin(basis, t, Vector2(est.alpha_c, est.alpha_s));
    EXPECT_EQ(extra[0], abs[0]);
    EXPECT_EQ(extra[1], abs[1]);
    ++compared;
  }
  EXPECT_GT(compared, 0);
}

TEST(Registry, AdalineReferenceStepIsTheMaskedUpdate) {
  const Scenario scenario = small_scenario();
  const SimulatedRecord record = simulate(scenario, kSeed);
  const OscillatorParameters p = scenario.assumed_parameters();
  const EstimatorSettings s = settings_for(p);
  const std::unique_ptr<Estimator> e = make_estimator(Method::kAdaline, p, s);
  Adaline::Options o = s.adaline;
  o.nominal = p;
  Adaline direct(o);
  for (std::size_t i = 0; i < record.alpha.size(); ++i) {
    // alpha_P known on even samples only, alpha_C never: the mask is {P} or none.
    const double ref_p = i % 2 == 0 ? record.alpha_p_true[i] : kNaN;
    const Vector3 reference(ref_p, kNaN, record.alpha_s_true[i]);
    const unsigned neurons = neurons_with_reference(reference);
    EXPECT_EQ(neurons, (i % 2 == 0 ? kNeuronP : 0u) | kNeuronS);
    expect_same(e->step_with_reference(record.alpha[i], reference),
                direct.step(record.alpha[i], reference, neurons), i);
  }
  EXPECT_GT(direct.adaptation_count(), 0);
  // A method without online learning ignores the reference.
  const std::unique_ptr<Estimator> kalman = make_estimator(Method::kKalman, p, s);
  KalmanFilter filter(p, s.kalman);
  for (std::size_t i = 0; i < 20; ++i)
    expect_same(kalman->step_with_reference(record.alpha[i], Vector3(1.0, 2.0, 3.0)),
                filter.step(record.alpha[i]), i);
}

TEST(Registry, AdaptiveSmoothIsTheSmootherWithTheSameConfiguration) {
  const Scenario scenario = small_scenario();
  const SimulatedRecord record = simulate(scenario, kSeed);
  const OscillatorParameters p = scenario.assumed_parameters();
  const EstimatorSettings s = settings_for(p);
  const std::unique_ptr<Estimator> e = make_estimator(Method::kAdaptive, p, s);
  const std::vector<Estimate> got = e->smooth(record.alpha);
  const std::vector<Estimate> expected = AdaptiveSmoother(p, s.adaptive).smooth(record.alpha);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) expect_same(got[i], expected[i], i);
  EXPECT_EQ(e->startup_samples(), static_cast<long long>(AdaptiveEkf(p, s.adaptive).startup_samples()));
}

TEST(Registry, BadOptionsAreNamedAndAdalineTakesTheGivenParameters) {
  const OscillatorParameters p = small_scenario().assumed_parameters();
  EstimatorSettings s = settings_for(p);
  s.lsq.window = 2;
  try {
    (void)make_estimator(Method::kLsq, p, s);
    ADD_FAILURE() << "window = 2 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("window"), std::string::npos) << e.what();
  }
  s = settings_for(p);
  s.adaline.nominal.omega0 = 5.0;  // replaced by the parameters given
  const std::unique_ptr<Estimator> e = make_estimator(Method::kAdaline, p, s);
  EXPECT_EQ(e->name(), "adaline");
  try {
    (void)parse_method("foo", "--method");
    ADD_FAILURE() << "foo was accepted";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("--method: unknown method 'foo'"), std::string::npos) << ex.what();
  }
}

}  // namespace
}  // namespace accelid
