// The estimator recipe (pipeline/estimator_recipe.hpp): each form of a setting against the library function it
// stands for (the window from seconds or periods, 1" in the signal units), "not given" per method, the
// settings of from_settings() left as they are, and the refusals naming what the user gave.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "accelid/estimate/option_tables.hpp"
#include "accelid/pipeline/estimator_recipe.hpp"

namespace accelid {
namespace {

OscillatorParameters element(AngleUnit units = AngleUnit::kArcsec) {
  return OscillatorParameters{.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .units = units};
}

EstimatorRecipe recipe_of(Method method) {
  EstimatorRecipe r;
  r.method = method;
  return r;
}

std::string refusal(const EstimatorRecipe& r) {
  try {
    recipe_settings(r, element());
  } catch (const std::invalid_argument& e) { return e.what(); }
  return "";
}

std::string factory_refusal(const EstimatorRecipe& r) {
  try {
    prepare_estimator(r).factory(0.1);
  } catch (const std::invalid_argument& e) { return e.what(); }
  return "";
}

TEST(EstimatorRecipe, NotGivenFollowsTheMethod) {
  const OscillatorParameters p = element(AngleUnit::kDeg);
  const int two_periods = lsq_window_from_periods(p, 2.0);
  EXPECT_EQ(recipe_settings(recipe_of(Method::kKalman), p).kalman.sigma, 1.0 / 3600.0);
  const EstimatorSettings lsq = recipe_settings(recipe_of(Method::kLsq), p);
  EXPECT_EQ(lsq.lsq.window, two_periods);
  EXPECT_EQ(lsq.lsq.sigma, 1.0 / 3600.0);
  EXPECT_EQ(recipe_settings(recipe_of(Method::kAdaptive), p).adaptive.noise_std, 0.0);
  EXPECT_EQ(recipe_settings(recipe_of(Method::kWindowFit), p).window_fit.window, two_periods);
}

TEST(EstimatorRecipe, EachWindowFormIsItsLibraryFunction) {
  const OscillatorParameters p = element();
  for (const Method m : {Method::kLsq, Method::kWindowFit}) {
    EstimatorRecipe r = recipe_of(m);
    const auto window = [&] {
      const EstimatorSettings s = recipe_settings(r, p);
      return m == Method::kLsq ? s.lsq.window : s.window_fit.window;
    };
    r.window = 300;
    EXPECT_EQ(window(), 300);
    r.window.reset();
    r.window_s = 100.0;
    EXPECT_EQ(window(), lsq_window_from_seconds(p, 100.0));
    r.window_s.reset();
    r.window_periods = 3.0;
    EXPECT_EQ(window(), lsq_window_from_periods(p, 3.0));
  }
}

TEST(EstimatorRecipe, AGivenSigmaIsEveryMethodsNoiseStd) {
  for (const Method m : {Method::kKalman, Method::kLsq, Method::kAdaptive}) {
    EstimatorRecipe r = recipe_of(m);
    r.sigma = 2.5;
    const EstimatorSettings s = recipe_settings(r, element());
    const double sigma = m == Method::kKalman ? s.kalman.sigma
        : m == Method::kLsq                   ? s.lsq.sigma
                                              : s.adaptive.noise_std;
    EXPECT_EQ(sigma, 2.5) << to_string(m);
  }
}

TEST(EstimatorRecipe, FromSettingsKeepsTheOptionsAsGiven) {
  // Python's options object: its NaN sigma and C++ default window stay (no "not given" rule applies).
  const EstimatorSettings defaults;
  for (const Method m : all_methods()) {
    const EstimatorSettings s = recipe_settings(EstimatorRecipe::from_settings(m, defaults), element());
    EXPECT_TRUE(std::isnan(s.kalman.sigma)) << to_string(m);
    EXPECT_TRUE(std::isnan(s.lsq.sigma)) << to_string(m);
    EXPECT_EQ(s.lsq.window, defaults.lsq.window) << to_string(m);
    EXPECT_EQ(s.window_fit.window, defaults.window_fit.window) << to_string(m);
    EXPECT_EQ(s.adaptive.noise_std, defaults.adaptive.noise_std) << to_string(m);
  }
  EstimatorSettings given;
  given.lsq.window = 40;
  given.lsq.sigma = 0.3;
  const EstimatorSettings s = recipe_settings(EstimatorRecipe::from_settings(Method::kLsq, given), element());
  EXPECT_EQ(s.lsq.window, 40);
  EXPECT_EQ(s.lsq.sigma, 0.3);
}

TEST(EstimatorRecipe, ExclusiveFormsAndLengthsAreRefusedByName) {
  EstimatorRecipe lsq = recipe_of(Method::kLsq);
  lsq.window = 30;
  lsq.window_periods = 2.0;
  EXPECT_EQ(refusal(lsq), "give only one of --window, --window-s, --window-periods");
  EstimatorRecipe adaptive = recipe_of(Method::kAdaptive);
  adaptive.memory_periods = 1.0;
  adaptive.memory_s = 1.0;
  EXPECT_EQ(refusal(adaptive), "give only one of --memory-periods, --memory-s");
  adaptive.memory_periods.reset();
  adaptive.memory = "whole";
  EXPECT_EQ(refusal(adaptive), "--memory whole has no length: drop --memory-periods / --memory-s");
  adaptive.memory = "finite";
  adaptive.memory_s = -1.0;
  EXPECT_EQ(refusal(adaptive), "--memory-s must be > 0 s");
  adaptive.memory_s.reset();
  adaptive.memory_periods = 0.0;
  EXPECT_EQ(refusal(adaptive), "--memory-periods must be > 0 (damped periods of the first guess)");
  adaptive.memory_periods = 3.0;
  EXPECT_EQ(recipe_settings(adaptive, element()).adaptive.memory_periods, 3.0);
}

TEST(EstimatorRecipe, FactoryNamesTheWindowsFormAndTheParameters) {
  EstimatorRecipe r = recipe_of(Method::kWindowFit);
  r.omega0 = 0.1;
  r.xi = 0.005;
  r.window_s = 1.0;  // 10 samples: below window-fit's 16
  EXPECT_EQ(factory_refusal(r).rfind("--window-s 1 gives window = 10 is out of range", 0), 0u)
      << factory_refusal(r);
  EstimatorRecipe kalman = recipe_of(Method::kKalman);
  EXPECT_EQ(factory_refusal(kalman),
            "--method kalman needs --omega0 and --xi (the element's w0, rad/s, and xi, 1/s)");
  kalman.names.method = "method '";
  kalman.names.method_end = "'";
  kalman.names.omega0 = "omega0";
  kalman.names.xi = "xi";
  EXPECT_EQ(factory_refusal(kalman),
            "method 'kalman' needs omega0 and xi (the element's w0, rad/s, and xi, 1/s)");
  kalman.omega0 = 0.1;
  kalman.xi = 0.005;
  EXPECT_EQ(factory_refusal(kalman), "");
}

TEST(EstimatorRecipe, TheRunHoldsRowsOnlyForAGuessOrAScale) {
  EXPECT_FALSE(prepare_estimator(recipe_of(Method::kKalman)).held_rows(false));
  const RecipeRun adaptive = prepare_estimator(recipe_of(Method::kAdaptive));
  ASSERT_NE(adaptive.startup, nullptr);
  EXPECT_TRUE(adaptive.held_rows(true));  // no omega0: a live stream waits for the data's guess
  EstimatorRecipe guessed = recipe_of(Method::kAdaptive);
  guessed.omega0 = 0.1;
  EXPECT_FALSE(prepare_estimator(guessed).held_rows(true));
  EXPECT_TRUE(prepare_estimator(guessed).held_rows(false));
  EstimatorRecipe window_fit = recipe_of(Method::kWindowFit);
  window_fit.omega0 = 0.1;
  window_fit.xi = 0.005;
  EXPECT_EQ(prepare_estimator(window_fit).startup, nullptr);  // both given: its first guess is theirs
  EstimatorRecipe linear = recipe_of(Method::kKalman);
  linear.units = "linear";
  const RecipeRun scaled = prepare_estimator(linear);
  ASSERT_NE(scaled.scale, nullptr);
  EXPECT_TRUE(scaled.held_rows(true));
  EXPECT_EQ(linear.angle_units(), AngleUnit::kRad);
}

TEST(OptionTables, OptionsOfPicksEachMethodsMember) {
  EstimatorSettings s;
  const EstimatorSettings& c = s;
  visit_option_tables([&](Method m, auto rows) {
    const void* member = &options_of(s, rows);
    const void* expected = m == Method::kKalman ? static_cast<const void*>(&s.kalman)
        : m == Method::kLsq                     ? static_cast<const void*>(&s.lsq)
        : m == Method::kAdaline                 ? static_cast<const void*>(&s.adaline)
        : m == Method::kAdaptive                ? static_cast<const void*>(&s.adaptive)
                                                : static_cast<const void*>(&s.window_fit);
    EXPECT_EQ(member, expected) << to_string(m);
    EXPECT_EQ(static_cast<const void*>(&options_of(c, rows)), expected) << to_string(m);
  });
}

}  // namespace
}  // namespace accelid
