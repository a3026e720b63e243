// accelid/formats/scenario_toml.hpp: the scenario's text forms: a TOML file of keys, and one key from its text
// (`accelid simulate --set KEY=VALUE`, `evaluate --set`, Python). The keys themselves are simulate/scenario.hpp's
// (docs/cli.md, "Scenario keys").
#pragma once

#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "accelid/simulate/scenario.hpp"

namespace accelid {

/// Sets one key from its text value: a number for the numeric keys (parsed as the CSV reader parses numbers:
/// io/number_parse.hpp), "a1,a2,..." or "none" for accel_positions, the text itself for the others. Throws
/// std::invalid_argument naming the key on failure (an unknown key lists the known ones).
void set_scenario_key(Scenario& s, std::string_view key, std::string_view value);
/// Sets each KEY=VALUE of `assignments` (set_scenario_key); std::invalid_argument "<what> '<text>': expected
/// KEY=VALUE" for one without '='.
void set_scenario_keys(Scenario& s, std::span<const std::string> assignments,
                       std::string_view what = "--set");

/// Thrown by load_scenario when the name is not a built-in and no file of that name can be opened (the CLI's
/// exit code 3, "a file cannot be opened"); the message names it and the reason.
class ScenarioFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// "default", "hard", or a TOML file (keys as above; `base = "hard"` starts from a built-in).
/// Throws ScenarioFileError if the file cannot be opened, std::invalid_argument / std::runtime_error naming the
/// file, line and key if its content is wrong.
Scenario load_scenario(std::string_view name_or_path);
/// Parses TOML text (`source` names it in messages).
Scenario parse_scenario_toml(std::string_view text, std::string_view source);

}  // namespace accelid
