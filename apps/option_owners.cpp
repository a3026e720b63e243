#include "option_owners.hpp"

#include <algorithm>
#include <deque>
#include <map>
#include <set>
#include <stdexcept>

#include "cli_common.hpp"
#include "accelid/estimate/option_tables.hpp"

namespace accelid::cli {
namespace {

bool lists(std::string_view methods, std::string_view method) {
  std::size_t start = 0;
  while (start <= methods.size()) {
    const std::size_t comma = methods.find(',', start);
    const std::string_view item =
        methods.substr(start, comma == std::string_view::npos ? methods.npos : comma - start);
    if (item == method) return true;
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return false;
}

std::string spaced(std::string_view methods) {
  std::string out;
  for (char c : methods) {
    if (c == ',')
      out += ", ";
    else
      out += c;
  }
  return out;
}

}  // namespace

const std::vector<FieldFlag>& estimate_field_flags() {
  static const std::vector<FieldFlag> fields = [] {
    std::vector<FieldFlag> out{
        {"omega0", "--omega0"}, {"xi", "--xi"}, {"dt", "--dt"}, {"window_s", "--window-s"}};
    visit_option_tables([&](Method, auto rows) {
      for (const auto& row : rows) {
        if (row.flag.empty()) continue;
        const bool known =
            std::any_of(out.begin(), out.end(), [&](const FieldFlag& f) { return f.field == row.name; });
        if (!known) out.push_back({row.name, row.primary_flag()});
      }
    });
    static std::deque<std::string> nested_names;  // the FieldFlags' text
    visit_nested_options([&](Method, const auto& nested) {
      for (const auto& row : nested.rows) {
        const std::string flag = nested.flag_of(row);
        if (flag.empty()) continue;
        nested_names.push_back(nested.key_of(row));
        const std::string_view field = nested_names.back();
        nested_names.push_back(flag);
        out.push_back({field, nested_names.back()});
      }
    });
    return out;
  }();
  return fields;
}

void refuse_foreign_options(const CLI::App& cmd, std::string_view method, std::span<const OptionOwner> owners,
                            std::string_view selector) {
  for (const OptionOwner& row : owners) {
    const CLI::Option* option = cmd.get_option_no_throw(std::string(row.flag));
    if (option == nullptr)
      throw std::logic_error("option table names " + std::string(row.flag) + ", which is not defined");
    if (option->count() == 0 || lists(row.methods, method)) continue;
    throw CliError(kExitUsage,
                   std::string(row.flag) + " is an option of " + std::string(selector) + spaced(row.methods) +
                       "; " + std::string(selector) + std::string(method) + " does not use it (remove it)");
  }
}

void TableOptions::declare(CLI::App& cmd, const std::map<std::string, CLI::App*>& groups,
                           const std::set<std::string>& switches) const {
  for (const Flag& flag : flags_) {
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
      if (flag.closed_words) {
        std::vector<std::string> words;
        for (std::size_t start = 0; start <= flag.words.size();) {
          const std::size_t bar = std::min(flag.words.find(" | ", start), flag.words.size());
          words.push_back(flag.words.substr(start, bar - start));
          start = bar + 3;
        }
        option->check(CLI::IsMember(words));
      }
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

std::string with_flag_names(const std::string& message, std::span<const FieldFlag> fields) {
  for (const FieldFlag& f : fields) {
    const std::string_view m(message);
    if (m.size() > f.field.size() && m.substr(0, f.field.size()) == f.field &&
        (m.substr(f.field.size(), 3) == " = " || m[f.field.size()] == ':')) {
      return std::string(f.flag) + message.substr(f.field.size());
    }
  }
  return message;
}

}  // namespace accelid::cli
