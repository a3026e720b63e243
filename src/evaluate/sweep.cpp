#include "accelid/formats/scenario_toml.hpp"
#include "accelid/evaluate/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <optional>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>

#include "accelid/io/csv_writer.hpp"
#include "accelid/io/number_parse.hpp"
#include "accelid/estimate/option_tables.hpp"
#include "accelid/evaluate/method_options_table.hpp"

namespace accelid {
namespace {

constexpr std::string_view kDerivedKeys[] = {"omega0_error", "xi_error"};
constexpr int kMaxSweepSteps = 10000;

/// Keys that name another key's setting: the canonical METHOD.NAME form of a flat key, or a clearer name.
constexpr std::pair<std::string_view, std::string_view> kKeyAliases[] = {
    {"kalman.q_r", "kalman_q_r"},
    {"adaptive.alpha_p_walk", "adaptive_alpha_p_walk"},
    {"adaline.training_gamma", "adaline_gamma"},
};

/// Option-table keys the evaluation sets itself (methods.hpp), refused naming what sets them.
constexpr std::pair<std::string_view, std::string_view> kSetByEvaluation[] = {
    {"kalman.sigma", "the scenario's sigma"},
    {"kalman.a_max", "the scenario's amplitude_deg"},
    {"lsq.window", "window_periods"},
    {"lsq.sigma", "the scenario's sigma"},
    {"adaline.window", "window_periods"},
    {"adaline.sigma", "the scenario's sigma"},
    {"adaline.gamma", "nothing: the ADALINE does not adapt online while evaluated (adaline_gamma trains it)"},
    {"adaline.eps", "nothing: the ADALINE does not adapt online while evaluated"},
    {"adaptive.noise_std", "the scenario's sigma"},
    {"window_fit.window", "window_periods"},
    {"window_fit.window_periods", "window_periods"},
    {"adaline.init", "the training (the evaluated ADALINE starts from its trained weights)"},
};

bool is_numeric_scenario_key(std::string_view key) { return Scenario{}.number(key).has_value(); }

std::string known_keys_text() {
  std::string text;
  for (const auto& k : numeric_evaluation_keys()) text += (text.empty() ? "" : ", ") + k;
  return text;
}

const std::vector<std::string>& word_keys();

std::string_view resolved_alias(std::string_view key) {
  for (const auto& [alias, target] : kKeyAliases) {
    if (key == alias) return target;
  }
  return key;
}

/// A table key's member in a MethodOptions: a number (set) or a word (set_word, an enum field).
struct TableKey {
  std::function<void(MethodOptions&, double)> set{};
  std::function<void(MethodOptions&, std::string_view)> set_word{};
  std::function<double(const MethodOptions&)> get{};
  std::function<std::string(const MethodOptions&)> text{};
  bool word() const { return static_cast<bool>(set_word); }
};

/// The key of `row`, whose Options is the member `options` picks of a MethodOptions.
template <typename Row, typename Pick>
TableKey table_key(const Row& row, Pick options) {
  TableKey key{.get = [row, options](const MethodOptions& o) { return row.get(options(o)); },
               .text =
                   [row, options](const MethodOptions& o) {
                     return row.kind() == OptionKind::kWord ? row.text(options(o))
                                                            : format_number(row.get(options(o)));
                   }};
  if (row.kind() == OptionKind::kWord) {
    key.set_word = [row, options](MethodOptions& o, std::string_view w) { row.set(options(o), w); };
  } else {
    key.set = [row, options](MethodOptions& o, double v) { row.set(options(o), v); };
  }
  return key;
}

/// Calls visit(key, method, key) for every METHOD.NAME key of the option tables, and METHOD.NESTED.NAME for
/// the rows of the nested structs (adaptive.fit.NAME, window_fit.search.NAME).
template <typename Visitor>
void visit_table_keys(Visitor&& visit) {
  visit_option_tables([&](Method m, auto rows) {
    const std::string prefix = option_key_prefix(m) + ".";
    const auto pick = [rows](auto& o) -> auto& { return options_of(o, rows); };
    for (const auto& row : rows) visit(prefix + std::string(row.name), m, table_key(row, pick));
  });
  visit_nested_options([&](Method m, const auto& nested) {
    const std::string prefix = option_key_prefix(m) + ".";
    using Outer = typename std::remove_cvref_t<decltype(nested)>::outer_type;
    const auto pick = [nested](auto& o) -> auto& {
      return options_of(o, std::span<const OptionRow<Outer>>{}).*nested.member;
    };
    for (const auto& row : nested.rows) visit(prefix + nested.key_of(row), m, table_key(row, pick));
  });
}

/// Sets a method key (a flat MethodOptions row or a table key), validated; false if `key` is neither.
/// std::invalid_argument naming what sets `key` when the evaluation sets it itself (kSetByEvaluation).
void refuse_set_by_evaluation(std::string_view key) {
  for (const auto& [table_key, by] : kSetByEvaluation) {
    if (key == table_key) {
      throw std::invalid_argument(std::string(key) + " is set by " + std::string(by) +
                                  ", not by a key of its own");
    }
  }
}

bool set_method_key(MethodOptions& o, std::string_view key, double value) {
  refuse_set_by_evaluation(key);
  key = resolved_alias(key);
  if (const auto* row = find_row<MethodOptions>(kMethodOptionRows, key)) {
    row->set(o, value);
    o.validate();
    return true;
  }
  bool found = false;
  visit_table_keys([&](const std::string& name, Method, const TableKey& table) {
    if (found || name != key || table.word()) return;
    table.set(o, value);
    found = true;
  });
  if (found) o.validate();
  return found;
}

/// The METHOD.NAME keys of the word rows (enum fields: kalman.model, lsq.noise_model, ...).
const std::vector<std::string>& word_keys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    visit_table_keys([&](const std::string& name, Method, const TableKey& key) {
      const bool set_by_evaluation = std::any_of(std::begin(kSetByEvaluation), std::end(kSetByEvaluation),
                                                 [&](const auto& entry) { return entry.first == name; });
      if (key.word() && !set_by_evaluation) out.push_back(name);
    });
    return out;
  }();
  return keys;
}

/// Sets a word key (word_keys()), validated; false if `key` is none.
bool set_word_key(MethodOptions& o, std::string_view key, std::string_view value) {
  refuse_set_by_evaluation(key);
  bool found = false;
  visit_table_keys([&](const std::string& name, Method, const TableKey& table) {
    if (found || name != key || !table.word()) return;
    table.set_word(o, value);
    found = true;
  });
  if (found) o.validate();
  return found;
}

/// The part of `text` between `begin` and the next ':' (or the end).
std::string_view field(std::string_view text, std::size_t& begin) {
  const std::size_t colon = std::min(text.find(':', begin), text.size());
  const std::string_view part = text.substr(begin, colon - begin);
  begin = colon + 1;
  return part;
}

}  // namespace

const std::vector<std::string>& numeric_evaluation_keys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    for (const auto& k : Scenario::keys()) {
      if (is_numeric_scenario_key(k)) out.push_back(k);
    }
    for (const auto k : kDerivedKeys) out.emplace_back(k);
    for (const auto& row : kMethodOptionRows) out.emplace_back(row.name);
    for (const auto& [alias, target] : kKeyAliases) out.emplace_back(alias);
    visit_table_keys([&](const std::string& name, Method, const TableKey& key) {
      if (key.word()) return;  // word_keys()
      const bool set_by_evaluation = std::any_of(std::begin(kSetByEvaluation), std::end(kSetByEvaluation),
                                                 [&](const auto& entry) { return entry.first == name; });
      const bool aliased = std::any_of(std::begin(kKeyAliases), std::end(kKeyAliases),
                                       [&](const auto& entry) { return entry.first == name; });
      if (!set_by_evaluation && !aliased) out.push_back(name);
    });
    return out;
  }();
  return keys;
}

std::vector<std::pair<std::string, std::string>> changed_table_keys(const MethodOptions& o) {
  static const MethodOptions defaults{};
  std::vector<std::pair<std::string, std::string>> out;
  visit_table_keys([&](const std::string& name, Method, const TableKey& key) {
    if (key.word()) {
      if (std::string text = key.text(o); text != key.text(defaults)) out.emplace_back(name, std::move(text));
      return;
    }
    const double value = key.get(o), standard = key.get(defaults);
    if (!(value == standard || (std::isnan(value) && std::isnan(standard))))
      out.emplace_back(name, key.text(o));
  });
  return out;
}

std::vector<Method> evaluation_key_methods(std::string_view key) {
  key = resolved_alias(key);
  std::vector<Method> out;
  if (const auto* row = find_row<MethodOptions>(kMethodOptionRows, key)) {
    for (const Method m : all_methods()) {
      const std::string name(to_string(m));
      std::string_view methods = row->methods;
      while (!methods.empty()) {
        const std::size_t comma = std::min(methods.find(','), methods.size());
        if (methods.substr(0, comma) == name) out.push_back(m);
        methods = methods.substr(std::min(comma + 1, methods.size()));
      }
    }
    return out;
  }
  visit_table_keys([&](const std::string& name, Method m, const auto&) {
    if (name == key && out.empty()) out.push_back(m);
  });
  return out;
}

void set_evaluation_key(EvaluationSetup& setup, std::string_view key, double value) {
  const auto& keys = numeric_evaluation_keys();
  if (std::find(keys.begin(), keys.end(), key) == keys.end() &&
      !std::any_of(std::begin(kSetByEvaluation), std::end(kSetByEvaluation),
                   [&](const auto& entry) { return entry.first == key; })) {
    throw std::invalid_argument("unknown or non-numeric key '" + std::string(key) +
                                "'; numeric keys: " + known_keys_text());
  }
  Scenario& s = setup.scenario;
  if (key == "omega0_error") {
    require_parameter(std::isfinite(value) && value > -1.0, key, value,
                      "must be > -1 (relative error: assumed_omega0 = omega0 (1 + value))");
    s.assumed_omega0 = s.omega0 * (1.0 + value);
  } else if (key == "xi_error") {
    require_parameter(std::isfinite(value) && value >= -1.0, key, value,
                      "must be >= -1 (relative error: assumed_xi = xi (1 + value))");
    s.assumed_xi = s.xi * (1.0 + value);
  } else if (is_numeric_scenario_key(key)) {
    s.set_number(key, value);
  } else {
    set_method_key(setup.methods, key, value);
  }
}

void set_evaluation_key(EvaluationSetup& setup, std::string_view key, std::string_view value) {
  if (set_word_key(setup.methods, key, value)) return;
  const auto& keys = numeric_evaluation_keys();
  if (std::find(keys.begin(), keys.end(), key) == keys.end() && evaluation_key_methods(key).empty()) {
    const auto& scenario_keys = Scenario::keys();
    if (std::find(scenario_keys.begin(), scenario_keys.end(), key) != scenario_keys.end()) {
      set_scenario_key(setup.scenario, key, value);  // name, units, equilibrium
      return;
    }
    std::string words;
    for (const auto& k : word_keys()) words += ", " + k;
    throw std::invalid_argument("unknown key '" + std::string(key) + "'; keys: name, units, equilibrium, " +
                                known_keys_text() + words);
  }
  set_evaluation_key(setup, key, parse_number_or_throw(value, key));
}

void apply_assignment(EvaluationSetup& setup, std::string_view assignment, std::string_view what) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw std::invalid_argument(std::string(what) + " '" + std::string(assignment) + "': expected KEY=VALUE");
  }
  try {
    set_evaluation_key(setup, trim(assignment.substr(0, eq)), trim(assignment.substr(eq + 1)));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(what) + " '" + std::string(assignment) + "': " + e.what());
  }
}

std::vector<double> SweepSpec::values() const {
  std::vector<double> out(static_cast<std::size_t>(std::max(steps, 0)));
  for (int k = 0; k < steps; ++k) {
    const double exact = from + (to - from) * static_cast<double>(k) / static_cast<double>(steps - 1);
    // Rounded to 12 significant digits: -0.05:0.05:11 gives -0.03, not -0.030000000000000002, so the
    // value is the one a user would type (and reads back from the JSON and CSV as such).
    char text[32];
    std::snprintf(text, sizeof text, "%.12g", exact);
    out[static_cast<std::size_t>(k)] = k == 0 ? from : k == steps - 1 ? to : std::strtod(text, nullptr);
  }
  return out;
}

SweepSpec parse_sweep(std::string_view text, std::string_view what) {
  const std::string where = std::string(what) + " '" + std::string(text) + "'";
  const std::size_t eq = text.find('=');
  if (eq == std::string_view::npos)
    throw std::invalid_argument(where + ": expected KEY=FROM:TO:STEPS (no '=')");
  SweepSpec spec;
  spec.key = std::string(trim(text.substr(0, eq)));
  const auto& keys = numeric_evaluation_keys();
  if (std::find(keys.begin(), keys.end(), spec.key) == keys.end()) {
    throw std::invalid_argument(where + ": KEY '" + spec.key +
                                "' is not a numeric key; sweepable keys: " + known_keys_text());
  }
  const std::string_view range = text.substr(eq + 1);
  if (std::count(range.begin(), range.end(), ':') != 2) {
    throw std::invalid_argument(where + ": expected FROM:TO:STEPS after '=' (three fields separated by ':')");
  }
  std::size_t begin = 0;
  const std::string_view from = field(range, begin), to = field(range, begin), steps = field(range, begin);
  const auto number = [&](std::string_view part, const char* name) {
    const std::optional<double> v = parse_number(part);
    if (!v || !std::isfinite(*v)) {
      throw std::invalid_argument(where + ": " + name + " = '" + std::string(part) +
                                  "' is not a finite number");
    }
    return *v;
  };
  spec.from = number(from, "FROM");
  spec.to = number(to, "TO");
  const std::optional<double> n = parse_number(steps);
  if (!n || *n != std::floor(*n) || *n < 1.0 || *n > kMaxSweepSteps) {
    throw std::invalid_argument(where + ": STEPS = '" + std::string(steps) + "' must be an integer in [1, " +
                                std::to_string(kMaxSweepSteps) + "]");
  }
  spec.steps = static_cast<int>(*n);
  if (spec.steps == 1 && spec.from != spec.to) {
    throw std::invalid_argument(where + ": STEPS = 1 needs FROM == TO (a single value)");
  }
  return spec;
}

std::string sweep_axis_label(std::string_view key) {
  if (key == "omega0_error") return "assumed w0 error (%)";
  if (key == "xi_error") return "assumed xi error (%)";
  if (key == "window_periods") return "window (periods)";
  if (key == "amplitude_deg") return "release amplitude (deg)";
  if (key == "omega0" || key == "assumed_omega0") return std::string(key) + " (rad/s)";
  if (key == "xi" || key == "assumed_xi") return std::string(key) + " (1/s)";
  if (key == "dt" || key == "duration" || key == "step_time" || key == "step_width" || key == "thermal_tau" ||
      key == "harmonic_mod_period" || key == "omega0_drift_time" || key == "ar1_tau") {
    return std::string(key) + " (s)";
  }
  if (key == "sigma" || key == "alpha_p" || key == "alpha_p_step" || key == "thermal_drift" ||
      key == "harmonic_amp" || key == "forcing_amp" || key == "ar1_sigma" || key == "outlier_amp" ||
      key == "quantisation") {
    return std::string(key) + " (arcsec)";
  }
  return std::string(key);
}

double sweep_axis_scale(std::string_view key) noexcept {
  return key == "omega0_error" || key == "xi_error" ? 100.0 : 1.0;
}

SweepResult run_sweep(const EvaluationSetup& base, const std::vector<Method>& methods, const SweepSpec& spec,
                      const MonteCarloOptions& options, const SweepProgress& progress,
                      const CampaignContext& context) {
  SweepResult result;
  result.spec = spec;
  MonteCarloOptions point_options = options;
  point_options.keep_curves = false;
  const std::vector<double> values = spec.values();
  const int total = static_cast<int>(values.size()) * options.runs;
  for (std::size_t k = 0; k < values.size(); ++k) {
    EvaluationSetup setup = base;
    try {
      set_evaluation_key(setup, spec.key, values[k]);
      setup.scenario.validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("sweep " + spec.key + " = " + format_number(values[k]) + ": " + e.what());
    }
    const MethodFactory factory(setup.scenario, methods, setup.methods);
    const int done_before = static_cast<int>(k) * options.runs;
    MonteCarloProgress point_progress;
    if (progress) point_progress = [&](int done, int) { progress(done_before + done, total); };
    CampaignContext point_context = context;
    point_context.point = context.point + static_cast<int>(k);
    result.points.push_back(
        {values[k], run_monte_carlo(factory, point_options, point_progress, point_context)});
  }
  return result;
}

}  // namespace accelid
