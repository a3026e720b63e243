// tests/option_flags_test.cpp: the option tables seen from a command line (pipeline/option_flags.hpp): the
// owners of each flag are exactly the methods whose tables (or the hand list) have it, the refusal names the
// owners, library messages get the flag for the field, and OptionFlags makes one flag per row that sets the
// member of every table that has it.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include "accelid/estimate/option_tables.hpp"
#include "accelid/pipeline/option_flags.hpp"

namespace accelid {
namespace {

/// Flag -> the methods that use it, from the tables, the nested tables and the hand list.
std::map<std::string, std::set<std::string>> users_of_flags() {
  std::map<std::string, std::set<std::string>> users;
  visit_option_tables([&](Method m, auto rows) {
    for (const auto& row : rows) {
      if (!row.flag.empty()) users[std::string(row.primary_flag())].insert(std::string(to_string(m)));
    }
  });
  visit_nested_options([&](Method m, const auto& nested) {
    for (const auto& row : nested.rows) {
      if (const std::string flag = nested.flag_of(row); !flag.empty())
        users[flag].insert(std::string(to_string(m)));
    }
  });
  for (const OptionOwner& row : kHandEstimateOptionOwners) {
    for (const std::string& m : flags_of(row.methods)) users[std::string(row.flag)].insert(m);
  }
  return users;
}

TEST(OptionFlags, OwnersAreTheMethodsThatUseTheFlagAndEveryOtherFlagIsEveryMethods) {
  const auto users = users_of_flags();
  std::set<std::string> listed;
  for (const OptionOwner& row : estimate_option_owners()) {
    const std::string flag(row.flag);
    EXPECT_TRUE(listed.insert(flag).second) << flag << " is listed twice";
    ASSERT_EQ(users.count(flag), 1u) << flag;
    const std::vector<std::string> methods = flags_of(row.methods);
    EXPECT_EQ(std::set<std::string>(methods.begin(), methods.end()), users.at(flag)) << flag;
    EXPECT_LT(methods.size(), all_methods().size()) << flag;
    for (const Method m : all_methods()) {
      EXPECT_EQ(owner_lists(row, to_string(m)), users.at(flag).count(std::string(to_string(m))) == 1)
          << flag << " " << to_string(m);
    }
  }
  for (const auto& [flag, methods] : users) {
    if (listed.count(flag) == 0) EXPECT_EQ(methods.size(), all_methods().size()) << flag;
  }
}

TEST(OptionFlags, TheRefusalNamesTheOwnersAndTheChosenMethod) {
  const OptionOwner row{"--window", "lsq,adaline"};
  EXPECT_FALSE(owner_lists(row, "kalman"));
  EXPECT_FALSE(owner_lists(row, "lsq,adaline"));
  EXPECT_TRUE(owner_lists(row, "adaline"));
  EXPECT_EQ(foreign_option_message(row, "kalman", "--method "),
            "--window is an option of --method lsq, adaline; --method kalman does not use it (remove it)");
}

TEST(OptionFlags, MessagesNameTheFlagOfTheirLeadingFieldOnly) {
  const auto& fields = estimate_field_flags();
  EXPECT_EQ(with_flag_names("q_r = -1 is out of range: must be >= 0", fields),
            "--q-r = -1 is out of range: must be >= 0");
  EXPECT_EQ(with_flag_names("fit.search_step: must be > 0", fields), "--fit-search-step: must be > 0");
  EXPECT_EQ(with_flag_names("q_rx = 1", fields), "q_rx = 1");
  EXPECT_EQ(with_flag_names("the q_r = 1", fields), "the q_r = 1");
  // Every table row with a flag is named by its first flag.
  visit_option_tables([&](Method, auto rows) {
    for (const auto& row : rows) {
      if (row.flag.empty()) continue;
      const std::string named = with_flag_names(std::string(row.name) + " = 1 is out of range", fields);
      EXPECT_EQ(named.substr(0, 2), "--") << row.name;
    }
  });
}

TEST(OptionFlags, OneFlagPerRowSetsTheMemberAndRefusalsNameTheFlag) {
  KalmanFilterOptions kalman;
  SlidingLsqOptions lsq;
  OptionFlags flags;
  flags.add(std::span<const OptionRow<KalmanFilterOptions>>(kKalmanOptionRows), kalman, {"--sigma"},
            "kalman");
  flags.add(std::span<const OptionRow<SlidingLsqOptions>>(kSlidingLsqOptionRows), lsq, {"--sigma"}, "lsq");
  std::map<std::string, const OptionFlags::Flag*> by_name;
  for (const auto& f : flags.flags()) EXPECT_TRUE(by_name.emplace(f.names, &f).second) << f.names;
  EXPECT_EQ(by_name.count("--sigma"), 0u);
  ASSERT_EQ(by_name.count("--q-r"), 1u);
  const OptionFlags::Flag& q_r = *by_name.at("--q-r");
  EXPECT_EQ(q_r.group, "kalman");
  ASSERT_EQ(q_r.setters.size(), 1u);
  q_r.setters[0](0.25);
  EXPECT_EQ(kalman.q_r, 0.25);
  // A flag both tables have sets both members.
  int shared = 0;
  for (const auto& [name, f] : by_name) {
    if (f->setters.size() == 2) {
      ++shared;
      for (const auto& set : f->setters) EXPECT_NO_THROW(set(std::stod(f->default_text))) << name;
    }
  }
  EXPECT_GT(shared, 0);
  // A word row's closed words are its choices; a word it refuses is named by the flag typed.
  int words = 0;
  for (const auto& f : flags.flags()) {
    if (f.kind != OptionKind::kWord) continue;
    ++words;
    for (const std::string& w : OptionFlags::words_of(f)) {
      EXPECT_FALSE(w.empty()) << f.names;
      EXPECT_EQ(w.find('|'), std::string::npos) << f.names;
    }
    ASSERT_FALSE(f.word_setters.empty()) << f.names;
    try {
      f.word_setters[0]("no-such-word");
      ADD_FAILURE() << f.names << " took no-such-word";
    } catch (const std::invalid_argument& e) {
      const std::string primary = f.names.substr(0, f.names.find(','));
      EXPECT_EQ(std::string(e.what()).rfind(primary, 0), 0u) << e.what();
    }
  }
  EXPECT_GT(words, 0);
}

}  // namespace
}  // namespace accelid
