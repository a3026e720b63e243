#include "accelid/pipeline/option_flags.hpp"

#include <algorithm>
#include <deque>
#include <map>
#include <set>

#include "accelid/estimate/option_tables.hpp"
#include "accelid/estimate/registry.hpp"

namespace accelid {

std::vector<std::string> flags_of(std::string_view names) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < names.size()) {
    const std::size_t comma = std::min(names.find(',', start), names.size());
    out.emplace_back(names.substr(start, comma - start));
    start = comma + 1;
  }
  return out;
}

const std::vector<OptionOwner>& estimate_option_owners() {
  static const std::vector<std::string> methods_text = [] {
    std::map<std::string, std::set<Method>> owners;  // primary flag -> methods
    std::vector<std::string> order;
    const auto note = [&](const std::string& flag, Method m) {
      if (owners.find(flag) == owners.end()) order.push_back(flag);
      owners[flag].insert(m);
    };
    for (const OptionOwner& row : kHandEstimateOptionOwners) {
      for (const std::string& m : flags_of(row.methods)) note(std::string(row.flag), parse_method(m));
    }
    visit_option_tables([&](Method m, auto rows) {
      for (const auto& row : rows) {
        if (!row.flag.empty()) note(std::string(row.primary_flag()), m);
      }
    });
    visit_nested_options([&](Method m, const auto& nested) {
      for (const auto& row : nested.rows) {
        if (const std::string flag = nested.flag_of(row); !flag.empty()) note(flag, m);
      }
    });
    std::vector<std::string> out;
    for (const std::string& flag : order) {
      const std::set<Method>& used = owners[flag];
      if (used.size() == all_methods().size()) continue;  // every method: not an owner row
      std::string text;
      for (const Method m : all_methods()) {
        if (used.count(m) != 0) text += (text.empty() ? "" : ",") + std::string(to_string(m));
      }
      out.push_back(flag);
      out.push_back(text);
    }
    return out;
  }();
  static const std::vector<OptionOwner> rows = [] {
    std::vector<OptionOwner> out;
    for (std::size_t i = 0; i + 1 < methods_text.size(); i += 2)
      out.push_back({methods_text[i], methods_text[i + 1]});
    return out;
  }();
  return rows;
}

bool owner_lists(const OptionOwner& owner, std::string_view method) {
  const std::string_view methods = owner.methods;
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

std::string foreign_option_message(const OptionOwner& owner, std::string_view method,
                                   std::string_view selector) {
  std::string spaced;
  for (char c : owner.methods) {
    if (c == ',')
      spaced += ", ";
    else
      spaced += c;
  }
  return std::string(owner.flag) + " is an option of " + std::string(selector) + spaced + "; " +
      std::string(selector) + std::string(method) + " does not use it (remove it)";
}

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

std::vector<std::string> OptionFlags::words_of(const Flag& flag) {
  std::vector<std::string> words;
  for (std::size_t start = 0; start <= flag.words.size();) {
    const std::size_t bar = std::min(flag.words.find(" | ", start), flag.words.size());
    words.push_back(flag.words.substr(start, bar - start));
    start = bar + 3;
  }
  return words;
}

OptionFlags::Flag& OptionFlags::flag_named(Flag first) {
  for (Flag& f : flags_) {
    if (f.names == first.names) return f;
  }
  flags_.push_back(std::move(first));
  return flags_.back();
}

}  // namespace accelid
