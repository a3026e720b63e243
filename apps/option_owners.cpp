#include "option_owners.hpp"

#include <stdexcept>

#include "cli_common.hpp"

namespace accelid::cli {

void refuse_foreign_options(const CLI::App& cmd, std::string_view method, std::span<const OptionOwner> owners,
                            std::string_view selector) {
  for (const OptionOwner& row : owners) {
    const CLI::Option* option = cmd.get_option_no_throw(std::string(row.flag));
    if (option == nullptr)
      throw std::logic_error("option table names " + std::string(row.flag) + ", which is not defined");
    if (option->count() == 0 || owner_lists(row, method)) continue;
    throw CliError(kExitUsage, foreign_option_message(row, method, selector));
  }
}

void TableOptions::declare(CLI::App& cmd, const std::map<std::string, CLI::App*>& groups,
                           const std::set<std::string>& switches) const {
  for (const Flag& flag : flags()) {
    CLI::App* where = flag.group.empty() ? &cmd : groups.at(flag.group);
    const std::string primary = flag.names.substr(0, flag.names.find(','));
    if (cmd.get_option_no_throw(primary) != nullptr) continue;  // declared by hand
    if (flag.kind == OptionKind::kWord) {
      const auto word_setters = flag.word_setters;
      CLI::Option* option = where->add_option_function<std::string>(
          flag.names,
          [word_setters](const std::string& w) {
            for (const auto& set : word_setters) set(w);
          },
          flag.doc);
      option->default_str(flag.default_text);
      if (flag.closed_words) option->check(CLI::IsMember(words_of(flag)));
      continue;
    }
    const auto setters = flag.setters;
    const auto apply = [setters](double v) {
      for (const auto& set : setters) set(v);
    };
    const std::string help = flag.doc + " (range " + flag.range + ")";
    CLI::Option* option = nullptr;
    if (switches.count(primary) != 0) {
      option = where->add_flag_function(
          flag.names, [apply](std::int64_t count) { apply(count > 0 ? 1.0 : 0.0); }, flag.doc);
    } else if (flag.kind == OptionKind::kReal) {
      option = where->add_option_function<double>(
          flag.names, [apply](const double& v) { apply(v); }, help);
    } else if (flag.kind == OptionKind::kBool) {
      option = where->add_option_function<bool>(
          flag.names, [apply](const bool& v) { apply(v ? 1.0 : 0.0); }, help);
    } else {
      option = where->add_option_function<int>(
          flag.names, [apply](const int& v) { apply(static_cast<double>(v)); }, help);
    }
    if (switches.count(primary) == 0) option->default_str(flag.default_text);
  }
}

}  // namespace accelid::cli
