// tests/option_table_test.cpp: the option tables (estimate/option_table.hpp) against the structs they
// describe: every default is valid, each range end is where validate() starts refusing (naming the field),
// and every row is an evaluate key METHOD.NAME (METHOD.NESTED.NAME for a nested struct's) that sets that
// member (or is refused as set by the evaluation); a word row (an enum) reads its words back and refuses
// others naming the field. The CLI and Python side of the parity: python/tests/test_option_parity.py.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/estimate/option_tables.hpp"
#include "accelid/evaluate/method_options_table.hpp"
#include "accelid/evaluate/sweep.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid {
namespace {

/// The words of a word row ("closed | series:N": N = 6).
template <typename Options>
std::vector<std::string> words_of(const OptionRow<Options>& row) {
  std::vector<std::string> out;
  const std::string_view words = row.words;
  for (std::size_t start = 0; start <= words.size();) {
    const std::size_t bar = std::min(words.find(" | ", start), words.size());
    std::string w(words.substr(start, bar - start));
    if (w.ends_with(":N")) w = w.substr(0, w.size() - 1) + "6";
    out.push_back(w);
    start = bar + 3;
  }
  return out;
}

/// A word of a word row other than its default.
template <typename Options>
std::string other_word(const OptionRow<Options>& row) {
  for (const std::string& w : words_of(row)) {
    if (w != row.default_text()) return w;
  }
  return {};
}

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
    if (row.kind() == OptionKind::kWord) {
      // Every word reads back and validates; another text is refused naming the field.
      for (const std::string& w : words_of(row)) {
        Options o{};
        row.set(o, std::string_view(w));
        EXPECT_EQ(row.text(o), w);
        EXPECT_NO_THROW(o.validate()) << w;
      }
      EXPECT_FALSE(row.closed_words && words_of(row).size() < 2);
      Options o{};
      try {
        row.set(o, std::string_view("no-such-word"));
        ADD_FAILURE() << "accepted";
      } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()).rfind(std::string(row.name) + " = ", 0), 0u) << e.what();
      }
      continue;
    }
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

/// Sets the key of `row` to a value other than its default and checks that it is that key's only change.
template <typename Options>
void check_evaluate_key(const OptionRow<Options>& row, const std::string& key, Method m) {
  const auto& keys = numeric_evaluation_keys();
  SCOPED_TRACE(key);
  EvaluationSetup setup;
  const bool word = row.kind() == OptionKind::kWord;
  const double value = word ? 0.0 : other_valid_value(row);
  const std::string text = word ? other_word(row) : format_number(value);
  ASSERT_FALSE(std::isnan(value));
  ASSERT_FALSE(text.empty());
  const bool listed = std::find(keys.begin(), keys.end(), key) != keys.end();
  EXPECT_TRUE(!word || !listed) << "a word key is not numeric";
  try {
    if (word)
      set_evaluation_key(setup, key, std::string_view(text));
    else
      set_evaluation_key(setup, key, value);
  } catch (const std::invalid_argument& e) {
    // Only a key the evaluation sets itself is refused, naming what sets it; it is not sweepable.
    EXPECT_NE(std::string(e.what()).find(" is set by "), std::string::npos) << e.what();
    EXPECT_FALSE(listed);
    return;
  }
  EXPECT_EQ(evaluation_key_methods(key), std::vector<Method>{m});
  const auto changed = changed_table_keys(setup.methods);
  if (key == "kalman.q_r" || key == "adaptive.alpha_p_walk") {
    EXPECT_TRUE(changed.empty());  // the flat member holds it
    return;
  }
  EXPECT_TRUE(listed || word);
  ASSERT_EQ(changed.size(), 1u);
  EXPECT_EQ(changed[0].first, key);
  EXPECT_EQ(changed[0].second, text);
}

TEST(OptionTable, EveryRowIsAnEvaluateKeyThatSetsItsMember) {
  visit_option_tables([&](Method m, auto rows) {
    for (const auto& row : rows)
      check_evaluate_key(row, option_key_prefix(m) + "." + std::string(row.name), m);
  });
  visit_nested_options([&](Method m, const auto& nested) {
    for (const auto& row : nested.rows)
      check_evaluate_key(row, option_key_prefix(m) + "." + nested.key_of(row), m);
  });
  EXPECT_TRUE(changed_table_keys(MethodOptions{}).empty());
}

// A nested struct's field is named NESTED.NAME by the outer validate(), which is how the CLI finds its flag.
TEST(OptionTable, NestedFieldsAreNamedWithTheirStruct) {
  AdaptiveEkf::Options a;
  a.fit.search_step = 0.0;
  EXPECT_THROW(a.validate(), std::invalid_argument);
  try {
    a.validate();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("fit.search_step = 0 ", 0), 0u) << e.what();
  }
  WindowFit::Options w;
  w.search.search_periods = 0.0;
  try {
    w.validate();
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("search.search_periods = 0 ", 0), 0u) << e.what();
  }
  EXPECT_EQ(kAdaptiveFitNested.flag_of(kAdaptiveFitOptionRows[0]), "--fit-search-periods");
  EXPECT_EQ(kWindowFitSearchNested.flag_of(kAdaptiveFitOptionRows[0]), "--search-periods");
  for (const auto& row : kAdaptiveFitOptionRows) {
    if (row.name == "estimate_drift") EXPECT_EQ(kAdaptiveFitNested.flag_of(row), "");
  }
}

// The consistency test's options are checked once, by the same rows in every table.
TEST(OptionTable, ConsistencyOptionsShareTheEstimatorsRows) {
  for (const double bad : {-1e-3, 0.5}) {
    KalmanFilterOptions k;
    k.alarm_rate = bad;
    EXPECT_THROW(k.validate(), std::invalid_argument);
    EXPECT_THROW((ConsistencyOptions{.alarm_rate = bad}.validate()), std::invalid_argument);
  }
  SlidingLsqOptions l;
  l.noise_model = static_cast<NoiseModelKind>(7);
  EXPECT_THROW(l.validate(), std::invalid_argument);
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
