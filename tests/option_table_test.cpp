// tests/option_table_test.cpp: the option tables (estimate/option_table.hpp) against the structs they
// describe: every default is valid, each range end is where validate() starts refusing (naming the field),
// and every row is an evaluate key METHOD.NAME that sets that member (or is refused as set by the
// evaluation). The CLI and Python side of the parity: python/tests/test_option_parity.py.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include "accelid/estimate/option_tables.hpp"
#include "accelid/evaluate/method_options_table.hpp"
#include "accelid/evaluate/sweep.hpp"

namespace accelid {
namespace {

/// A valid value other than the default (a bool flipped), or NaN if the range holds none of the candidates.
template <typename Options>
double other_valid_value(const OptionRow<Options>& row) {
  const double d = row.default_value();
  if (row.kind() == OptionKind::kBool) return d != 0.0 ? 0.0 : 1.0;
  for (const double v : {d * 2.0, d + 1.0, d / 2.0, row.range.min + 1.0, 1.0, 0.5, 3.0}) {
    if (std::isfinite(v) && v != d && row.range.contains(v) &&
        (row.kind() == OptionKind::kReal || v == std::floor(v)))
      return v;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

/// Setting the row to `value` in a default Options, then validate(), throws naming the field.
template <typename Options>
bool refused_at(const OptionRow<Options>& row, double value) {
  Options o{};
  try {
    row.set(o, value);
    o.validate();
  } catch (const std::invalid_argument& e) {
    return std::string(e.what()).rfind(std::string(row.name) + " = ", 0) == 0;
  }
  return false;
}

template <typename Options>
void check_table(std::span<const OptionRow<Options>> rows) {
  std::set<std::string_view> names;
  for (const auto& row : rows) {
    SCOPED_TRACE(std::string(row.name));
    EXPECT_TRUE(names.insert(row.name).second) << "duplicate row";
    EXPECT_FALSE(row.doc.empty());
    if (row.kind() == OptionKind::kBool) continue;
    EXPECT_TRUE(row.range.contains(row.default_value()))
        << row.default_value() << " not in " << row.range.text();
    EXPECT_FALSE(row.requirement.empty());
    EXPECT_NO_THROW(Options{}.validate());
    // Just outside each finite end (the end itself when it is open) validate() refuses, naming the field.
    if (std::isfinite(row.range.min)) {
      const double outside = row.range.min_open ? row.range.min : row.range.min - 1.0;
      if (!(row.range.zero_ok && outside == 0.0)) EXPECT_TRUE(refused_at(row, outside)) << "at " << outside;
    }
    if (std::isfinite(row.range.max)) {
      const double outside = row.range.max_open ? row.range.max : row.range.max + 1.0;
      EXPECT_TRUE(refused_at(row, outside)) << "at " << outside;
    }
    if (!row.range.nan_ok && row.kind() == OptionKind::kReal)
      EXPECT_TRUE(refused_at(row, std::numeric_limits<double>::quiet_NaN())) << "at NaN";
  }
}

TEST(OptionTable, EveryDefaultIsValidAndEachRangeEndIsWhereValidateRefuses) {
  visit_option_tables([](Method m, auto rows) {
    SCOPED_TRACE(std::string(to_string(m)));
    check_table(rows);
  });
  check_table(std::span<const OptionRow<AdaptiveFitOptions>>(kAdaptiveFitOptionRows));
  check_table(std::span<const OptionRow<TrainingOptions>>(kTrainingOptionRows));
  check_table(std::span<const OptionRow<MethodOptions>>(kMethodOptionRows));
}

TEST(OptionTable, RangeTextIsIntervalNotation) {
  EXPECT_EQ(range::at_least(0.0).text(), "[0, inf)");
  EXPECT_EQ(range::above_or_inf(1.0).text(), "(1, inf]");
  EXPECT_EQ(range::interval(0.0, false, 0.5, true).text(), "[0, 0.5)");
  EXPECT_EQ(range::nan_or_above(0.0).text(), "NaN or (0, inf)");
  EXPECT_EQ((OptionRange{.min = 16.0, .min_open = false, .zero_ok = true}).text(), "0 or [16, inf)");
}

TEST(OptionTable, EveryRowIsAnEvaluateKeyThatSetsItsMember) {
  const auto& keys = numeric_evaluation_keys();
  visit_option_tables([&](Method m, auto rows) {
    for (const auto& row : rows) {
      const std::string key = option_key_prefix(m) + "." + std::string(row.name);
      SCOPED_TRACE(key);
      EvaluationSetup setup;
      const double value = other_valid_value(row);
      ASSERT_FALSE(std::isnan(value));
      const bool listed = std::find(keys.begin(), keys.end(), key) != keys.end();
      try {
        set_evaluation_key(setup, key, value);
      } catch (const std::invalid_argument& e) {
        // Only a key the evaluation sets itself is refused, naming what sets it; it is not sweepable.
        EXPECT_NE(std::string(e.what()).find(" is set by "), std::string::npos) << e.what();
        EXPECT_FALSE(listed);
        continue;
      }
      EXPECT_EQ(evaluation_key_methods(key), std::vector<Method>{m});
      const auto changed = changed_table_keys(setup.methods);
      const bool flat_alias = key == "kalman.q_r" || key == "adaptive.alpha_p_walk";
      if (flat_alias) {
        EXPECT_TRUE(changed.empty());  // the flat member holds it
        continue;
      }
      EXPECT_TRUE(listed);
      ASSERT_EQ(changed.size(), 1u);
      EXPECT_EQ(changed[0].first, key);
      EXPECT_EQ(changed[0].second, value);
    }
  });
  EXPECT_TRUE(changed_table_keys(MethodOptions{}).empty());
}

TEST(OptionTable, FlatKeysKeepTheirMembersAndTheirMethods) {
  EvaluationSetup setup;
  set_evaluation_key(setup, "kalman.q_r", 0.25);
  EXPECT_EQ(setup.methods.kalman_q_r, 0.25);
  set_evaluation_key(setup, "adaline.training_gamma", 0.125);
  EXPECT_EQ(setup.methods.adaline_gamma, 0.125);
  EXPECT_EQ(evaluation_key_methods("window_periods"),
            (std::vector<Method>{Method::kLsq, Method::kAdaline, Method::kWindowFit}));
  EXPECT_EQ(evaluation_key_methods("kalman_q_r"), std::vector<Method>{Method::kKalman});
  EXPECT_TRUE(evaluation_key_methods("sigma").empty());
  EXPECT_TRUE(evaluation_key_methods("omega0_error").empty());
}

}  // namespace
}  // namespace accelid
