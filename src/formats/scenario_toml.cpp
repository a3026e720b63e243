#include "accelid/formats/scenario_toml.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "accelid/io/number_parse.hpp"

namespace accelid {

void set_scenario_key(Scenario& s, std::string_view key, std::string_view value) {
  if (key == "accel_positions") {
    std::vector<double> positions;
    if (value != "none") {
      std::size_t start = 0;
      while (start < value.size()) {
        std::size_t comma = value.find(',', start);
        if (comma == std::string_view::npos) comma = value.size();
        std::string_view item = value.substr(start, comma - start);
        while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
        while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
        positions.push_back(parse_number_or_throw(item, key));
        start = comma + 1;
      }
    }
    s.accel_positions = std::move(positions);
    return;
  }
  if (Scenario::is_text_key(key) || !s.number(key)) {
    s.set_text(key, value);  // a text key, or an unknown one (its message lists the keys)
    return;
  }
  s.set_number(key, parse_number_or_throw(value, key));
}

Scenario parse_scenario_toml(std::string_view text, std::string_view source) {
  toml::table table;
  try {
    table = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream message;
    message << source << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
            << e.description();
    throw std::invalid_argument(message.str());
  }
  Scenario s;
  if (auto base = table["base"].value<std::string>()) {
    if (*base == "hard")
      s = hard_scenario();
    else if (*base == "steps")
      s = steps_scenario();
    else if (*base == "survey")
      s = survey_scenario();
    else if (*base == "adverse")
      s = adverse_scenario();
    else if (*base != "default")
      throw std::invalid_argument(std::string(source) + ": base = '" + *base +
                                  "': use \"default\", \"hard\", \"steps\", \"survey\" or \"adverse\"");
  }
  s.name = std::string(source);
  for (const auto& entry : table) {
    const std::string_view name = entry.first.str();
    const toml::node& node = entry.second;
    if (name == "base") continue;
    const auto where = [&] {
      std::ostringstream m;
      m << source << ":" << node.source().begin.line << ": key '" << name << "'";
      return m.str();
    };
    std::string value;
    if (auto str = node.value_exact<std::string>())
      value = *str;
    else if (const toml::array* list =
                 name == "accel_positions" ? node.as_array() : nullptr) {  // [a1, a2, ...]
      std::ostringstream m;
      m.precision(17);
      for (std::size_t i = 0; i < list->size(); ++i) {
        auto item = (*list)[i].value<double>();
        if (!item) throw std::invalid_argument(where() + ": expected an array of numbers");
        m << (i == 0 ? "" : ",") << *item;
      }
      value = m.str();
    } else if (auto num = node.value<double>()) {
      std::ostringstream m;
      m.precision(17);
      m << *num;
      value = m.str();
    } else {
      throw std::invalid_argument(where() + ": expected a number or a string");
    }
    try {
      set_scenario_key(s, name, value);
    } catch (const std::invalid_argument& e) { throw std::invalid_argument(where() + ": " + e.what()); }
  }
  try {
    s.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(source) + ": " + e.what());
  }
  return s;
}

Scenario load_scenario(std::string_view name_or_path) {
  if (name_or_path == "default") return default_scenario();
  if (name_or_path == "hard") return hard_scenario();
  if (name_or_path == "steps") return steps_scenario();
  if (name_or_path == "survey") return survey_scenario();
  if (name_or_path == "adverse") return adverse_scenario();
  const std::filesystem::path path{std::string(name_or_path)};
  // A directory opens like a file and reads as empty text, which would be the default scenario: refuse it.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ScenarioFileError("scenario '" + std::string(name_or_path) + "' is a directory, not a TOML file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ScenarioFileError("scenario '" + std::string(name_or_path) +
                            "' is neither a built-in (default, hard, steps, adverse) nor a readable file: " +
                            std::strerror(errno));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad())
    throw ScenarioFileError("scenario '" + std::string(name_or_path) +
                            "': read failed: " + std::strerror(errno));
  return parse_scenario_toml(text.str(), path.string());
}

void set_scenario_keys(Scenario& s, std::span<const std::string> assignments, std::string_view what) {
  for (const std::string& assignment : assignments) {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos)
      throw std::invalid_argument(std::string(what) + " '" + assignment + "': expected KEY=VALUE");
    set_scenario_key(s, assignment.substr(0, eq), assignment.substr(eq + 1));
  }
}

}  // namespace accelid
