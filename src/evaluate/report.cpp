#include "accelid/evaluate/report.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "accelid/io/csv_writer.hpp"

namespace accelid {
namespace {

using Json = nlohmann::ordered_json;

// ---- formatting ---------------------------------------------------------------------------------------

std::string printf_string(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

/// Settling time cell: "-" when there is nothing to settle from, "never" when the curve does not settle.
std::string settling_cell(double seconds, bool applicable) {
  if (!applicable) return "-";
  return std::isnan(seconds) ? "never" : printf_string("%.1f", seconds);
}

std::string method_name(Method m) { return std::string(to_string(m)); }

std::string unit_of(const MonteCarloResult& r) { return std::string(angle_unit_label(r.scenario.units)); }

Json number(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }
Json numbers(const std::vector<double>& values) {
  Json out = Json::array();
  for (const double v : values) out.push_back(number(v));
  return out;
}

Json stats_json(const ErrorStats& s) {
  return Json{{"count", s.count},
              {"missing", s.missing},
              {"bias", number(s.bias())},
              {"rmse", number(s.rmse())},
              {"max_abs", number(s.max())}};
}

Json scenario_json(const Scenario& scenario) {
  Json out = Json::object();
  for (const auto& setting : scenario_settings(scenario)) {
    out[setting.key] = setting.text.empty() ? number(setting.number) : Json(setting.text);
  }
  return out;
}

Json crlb_json(const CramerRaoBounds& c) {
  return Json{{"window_samples", c.window},
              {"window_periods", number(c.periods)},
              {"sigma", number(c.sigma)},
              {"known_parameters", number(c.known)},
              {"unknown_omega0_xi", number(c.unknown)},
              {"inflation", number(c.inflation())}};
}

Json method_options_json(const MethodOptions& o) {
  return Json{{"window_periods", o.window_periods},
              {"kalman_q_r", o.kalman_q_r},
              {"adaptive_alpha_p_walk", o.adaptive_alpha_p_walk},
              {"adaline_records", o.adaline_records},
              {"adaline_stride", o.adaline_stride},
              {"adaline_epochs", o.adaline_epochs},
              {"adaline_gamma", o.adaline_gamma},
              {"adaline_validation", o.adaline_validation},
              {"adaline_seed", o.adaline_seed}};
}

Json metrics_json(const MethodMetrics& m) {
  return Json{{"method", method_name(m.method)},
              {"alpha_p", stats_json(m.alpha_p)},
              {"alpha_p_second_half", stats_json(m.alpha_p_second_half)},
              {"alpha_c", stats_json(m.alpha_c)},
              {"alpha_s", stats_json(m.alpha_s)},
              {"omega0", stats_json(m.omega0)},
              {"crlb_ratio_known", number(m.crlb_ratio_known)},
              {"crlb_ratio_unknown", number(m.crlb_ratio_unknown)},
              {"settling_start_s", number(m.settling_start)},
              {"settling_step_s", number(m.settling_step)},
              {"settled_after_steps", numbers(m.settled_after_steps)},
              {"mean_nis", number(m.mean_nis)},
              {"nis_count", m.nis_count},
              {"cost_ns_per_sample", number(m.cost_ns_per_sample)},
              {"ok_share", number(m.ok_share)},
              {"ok_beyond_3_std", number(m.ok_beyond3)},
              {"z_var", number(m.z_var)},
              {"z_var_bound", number(m.z_var_bound)}};
}

Json evaluation_json(const MonteCarloResult& r) {
  Json out{{"scenario", scenario_json(r.scenario)},
           {"units", unit_of(r)},
           {"monte_carlo",
            {{"runs", r.options.runs},
             {"base_seed", r.options.base_seed},
             {"threads", r.options.threads},
             {"span_begin_s", number(r.span_begin)},
             {"span_end_s", number(r.span_end)},
             {"settling_threshold", number(r.settling_threshold)},
             {"settling_crlb_multiple", r.options.settling_crlb_multiple}}},
           {"method_options", method_options_json(r.method_options)},
           {"window_samples", r.window},
           {"sigma_given_to_estimators", number(r.sigma)},
           {"crlb", crlb_json(r.crlb)},
           {"wall_seconds", number(r.wall_seconds)}};
  if (r.adaline) {
    const AdalineTrainingSummary& a = *r.adaline;
    out["adaline_training"] = Json{{"first_seed", a.first_seed},
                                   {"records", a.records},
                                   {"training_windows", a.training_windows},
                                   {"validation_windows", a.validation_windows},
                                   {"epochs", a.result.epochs},
                                   {"updates", a.result.updates},
                                   {"validation_mse", number(a.result.validation_mse)},
                                   {"bound", number(a.result.bound)},
                                   {"stop_reason", std::string(to_string(a.result.reason))}};
  }
  Json methods = Json::array();
  for (const auto& m : r.methods) methods.push_back(metrics_json(m));
  out["methods"] = std::move(methods);
  return out;
}

Json sweep_json(const SweepResult& s) {
  Json points = Json::array();
  for (const auto& p : s.points) {
    Json methods = Json::array();
    for (const auto& m : p.result.methods) methods.push_back(metrics_json(m));
    points.push_back(
        Json{{"value", p.value}, {"crlb", crlb_json(p.result.crlb)}, {"methods", std::move(methods)}});
  }
  return Json{{"key", s.spec.key},
              {"from", s.spec.from},
              {"to", s.spec.to},
              {"steps", s.spec.steps},
              {"axis_label", sweep_axis_label(s.spec.key)},
              {"points", std::move(points)}};
}

// ---- files --------------------------------------------------------------------------------------------

struct FileCloser {
  void operator()(std::FILE* f) const noexcept { std::fclose(f); }
};

std::unique_ptr<std::FILE, FileCloser> open_for_writing(const std::filesystem::path& path) {
  std::FILE* file = std::fopen(path.string().c_str(), "wb");
  if (file == nullptr) {
    throw std::runtime_error("cannot write '" + path.string() + "': " + std::strerror(errno));
  }
  return std::unique_ptr<std::FILE, FileCloser>(file);
}

[[noreturn]] void fail(const std::filesystem::path& path, int error) {
  throw std::runtime_error("cannot write '" + path.string() + "': " + std::strerror(error));
}

/// Closes `file`, naming `path` when the last buffered bytes cannot be written.
void close_file(std::unique_ptr<std::FILE, FileCloser> file, const std::filesystem::path& path) {
  if (std::fclose(file.release()) != 0) fail(path, errno);
}

/// Runs `write`, turning a WriteError (which carries only the FILE*) into an error naming `path`.
template <typename Write>
void writing(const std::filesystem::path& path, Write&& write) {
  try {
    write();
  } catch (const WriteError& e) { fail(path, e.error()); }
}

double at(const std::vector<double>& v, std::size_t i) { return i < v.size() ? v[i] : kNaN; }

void write_curves(std::FILE* file, const MonteCarloResult& r);
void write_sweep(std::FILE* file, const SweepResult& s);

}  // namespace

std::vector<ScenarioSetting> scenario_settings(const Scenario& scenario) {
  std::vector<ScenarioSetting> out;
  for (const auto& key : Scenario::keys()) {
    ScenarioSetting s;
    s.key = key;
    if (const std::optional<std::string> text = scenario.text(key))
      s.text = *text;
    else if (const std::optional<double> value = scenario.number(key))
      s.number = *value;
    else
      continue;  // a text key this report does not know yet (the report test catches it)
    out.push_back(std::move(s));
  }
  return out;
}

std::string_view angle_unit_label(AngleUnit units) noexcept { return to_string(units); }

std::string format_metric(double value) {
  if (std::isnan(value)) return "-";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  const double magnitude = std::abs(value);
  if (magnitude == 0.0) return "0";
  if (magnitude >= 1e-3 && magnitude < 1e5) {
    // 3 significant digits in fixed notation.
    const int digits = std::max(0, 2 - static_cast<int>(std::floor(std::log10(magnitude))));
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
    return buffer;
  }
  return printf_string("%.2e", value);
}

std::string markdown_table(const MonteCarloResult& r) {
  const std::string u = unit_of(r);
  const bool has_step = r.scenario.alpha_p_step != 0.0;
  // Several steps: one more column, the settled RMSE after each step (MethodMetrics::settled_after_steps).
  const bool several_steps = has_step && r.scenario.step_count > 1.0;
  std::ostringstream out;
  out << "| method | alpha_P bias (" << u << ") | RMSE (" << u << ") | max err (" << u
      << ") | RMSE 2nd half (" << u << ") | RMSE/CRLB | RMSE/CRLB (w0, xi unknown) | alpha_C RMSE (" << u
      << ") | alpha_S RMSE (" << u
      << ") | w0 RMSE (rad/s) | settling (s) | after step (s) | mean NIS | ns/sample |";
  if (several_steps) out << " settled after each step (" << u << ") |";
  out << "\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
      << (several_steps ? "---:|" : "") << "\n";
  for (const auto& m : r.methods) {
    out << "| " << method_name(m.method) << " | " << format_metric(m.alpha_p.bias()) << " | "
        << format_metric(m.alpha_p.rmse()) << " | " << format_metric(m.alpha_p.max()) << " | "
        << format_metric(m.alpha_p_second_half.rmse()) << " | " << format_metric(m.crlb_ratio_known) << " | "
        << format_metric(m.crlb_ratio_unknown) << " | " << format_metric(m.alpha_c.rmse()) << " | "
        << format_metric(m.alpha_s.rmse()) << " | " << format_metric(m.omega0.rmse()) << " | "
        << settling_cell(m.settling_start, true) << " | " << settling_cell(m.settling_step, has_step) << " | "
        << format_metric(m.mean_nis) << " | " << format_metric(m.cost_ns_per_sample) << " |";
    if (several_steps) {
      out << ' ';
      for (std::size_t j = 0; j < m.settled_after_steps.size(); ++j)
        out << (j > 0 ? " / " : "") << format_metric(m.settled_after_steps[j]);
      out << " |";
    }
    out << '\n';
  }
  return out.str();
}

std::string markdown_sweep_table(const SweepResult& s) {
  std::ostringstream out;
  const std::string u = s.points.empty() ? "arcsec" : unit_of(s.points.front().result);
  out << "| " << s.spec.key << " | method | alpha_P bias (" << u << ") | RMSE (" << u << ") | max err (" << u
      << ") | RMSE 2nd half (" << u << ") | RMSE/CRLB |\n";
  out << "|---:|---|---:|---:|---:|---:|---:|\n";
  for (const auto& p : s.points) {
    for (const auto& m : p.result.methods) {
      out << "| " << format_number(p.value) << " | " << method_name(m.method) << " | "
          << format_metric(m.alpha_p.bias()) << " | " << format_metric(m.alpha_p.rmse()) << " | "
          << format_metric(m.alpha_p.max()) << " | " << format_metric(m.alpha_p_second_half.rmse()) << " | "
          << format_metric(m.crlb_ratio_known) << " |\n";
    }
  }
  return out.str();
}

namespace {
// The methods of the evaluations in order of first appearance (a column set per scenario, a row per method).
std::vector<Method> methods_in(const std::vector<MonteCarloResult>& evaluations) {
  std::vector<Method> methods;
  for (const auto& r : evaluations) {
    for (const auto& m : r.methods) {
      if (std::find(methods.begin(), methods.end(), m.method) == methods.end()) methods.push_back(m.method);
    }
  }
  return methods;
}
}  // namespace

std::string markdown_comparison(const std::vector<MonteCarloResult>& evaluations) {
  std::ostringstream out;
  out << "| method |";
  for (const auto& r : evaluations) {
    const std::string u = unit_of(r);
    out << ' ' << r.scenario.name << " RMSE (" << u << ") | " << r.scenario.name << " bias (" << u << ") | "
        << r.scenario.name << " RMSE/CRLB | " << r.scenario.name << " ns/sample |";
  }
  out << "\n|---|";
  for (std::size_t k = 0; k < evaluations.size(); ++k) out << "---:|---:|---:|---:|";
  out << '\n';
  for (const Method method : methods_in(evaluations)) {
    out << "| " << method_name(method) << " |";
    for (const auto& r : evaluations) {
      const MethodMetrics* m = r.find(method);
      if (m == nullptr) {
        out << " - | - | - | - |";
        continue;
      }
      out << ' ' << format_metric(m->alpha_p.rmse()) << " | " << format_metric(m->alpha_p.bias()) << " | "
          << format_metric(m->crlb_ratio_known) << " | " << format_metric(m->cost_ns_per_sample) << " |";
    }
    out << '\n';
  }
  return out.str();
}

namespace {
std::string percent_cell(double share) {
  return std::isfinite(share) ? format_metric(100.0 * share) + " %" : std::string("-");
}
std::string z_var_cell(const MethodMetrics& m) {
  if (!std::isfinite(m.z_var)) return "-";
  return format_metric(m.z_var) + (std::isfinite(m.z_var_bound) ? " +- " + format_metric(m.z_var_bound) : "");
}
}  // namespace

std::string markdown_honesty_table(const MonteCarloResult& r) {
  std::ostringstream out;
  out << "| method | ok rows | ok beyond 3 std | var(z) +- MC bound |\n|---|---:|---:|---:|\n";
  for (const auto& m : r.methods) {
    out << "| " << method_name(m.method) << " | " << percent_cell(m.ok_share) << " | "
        << percent_cell(m.ok_beyond3) << " | " << z_var_cell(m) << " |\n";
  }
  return out.str();
}

std::string markdown_honesty_comparison(const std::vector<MonteCarloResult>& evaluations) {
  std::ostringstream out;
  out << "| method |";
  for (const auto& r : evaluations)
    out << ' ' << r.scenario.name << " ok beyond 3 std | " << r.scenario.name << " var(z) +- MC bound |";
  out << "\n|---|";
  for (std::size_t k = 0; k < evaluations.size(); ++k) out << "---:|---:|";
  out << '\n';
  for (const Method method : methods_in(evaluations)) {
    out << "| " << method_name(method) << " |";
    for (const auto& r : evaluations) {
      const MethodMetrics* m = r.find(method);
      if (m == nullptr) {
        out << " - | - |";
        continue;
      }
      out << ' ' << percent_cell(m->ok_beyond3) << " | " << z_var_cell(*m) << " |";
    }
    out << '\n';
  }
  return out.str();
}

std::string verdict(const std::vector<MonteCarloResult>& evaluations) {
  std::ostringstream out;
  out << "Verdict:";
  bool first = true;
  for (const auto& r : evaluations) {
    const MethodMetrics* best = nullptr;
    const MethodMetrics* worst = nullptr;
    for (const auto& m : r.methods) {
      const double rmse = m.alpha_p.rmse();
      if (std::isnan(rmse)) continue;
      if (best == nullptr || rmse < best->alpha_p.rmse()) best = &m;
      if (worst == nullptr || rmse > worst->alpha_p.rmse()) worst = &m;
    }
    if (best == nullptr) continue;
    const std::string u = unit_of(r);
    out << (first ? " " : "; ") << "on " << r.scenario.name << " " << method_name(best->method)
        << " is best (" << format_metric(best->alpha_p.rmse()) << ' ' << u << " RMSE, "
        << format_metric(best->crlb_ratio_known) << "x CRLB)";
    if (worst != best) {
      out << ", " << method_name(worst->method) << " worst ("
          << format_metric(worst->alpha_p.rmse() / best->alpha_p.rmse()) << "x)";
    }
    first = false;
  }
  if (first) out << " no method produced an estimate";
  out << '.';
  return out.str();
}

std::string markdown_report(const EvaluationReport& report) {
  const ReportSettings& s = report.settings;
  std::ostringstream out;
  out << "# accelid " << s.command << " report\n\n";
  out << "accelid " << ACCELID_VERSION << "; seed " << s.seed << " (run r uses seed " << s.seed << " + r); "
      << s.runs << " runs; threads "
      << (s.threads == 0 ? std::string("all cores") : std::to_string(s.threads)) << "; scenario "
      << s.scenario_source;
  for (const auto& a : s.assignments) out << "; --set " << a;
  out << ".\n\n";
  for (const auto& r : report.evaluations) {
    const std::string u = unit_of(r);
    out << "## Scenario `" << r.scenario.name << "`\n\n";
    out << "CRLB of alpha_P for a " << format_metric(r.crlb.periods) << "-period window (" << r.crlb.window
        << " samples, white noise " << format_metric(r.crlb.sigma) << ' ' << u
        << "): " << format_metric(r.crlb.known) << ' ' << u << " with w0 and xi known, "
        << format_metric(r.crlb.unknown) << ' ' << u << " with w0 and xi unknown. Evaluation span "
        << format_metric(r.span_begin) << "-" << format_metric(r.span_end)
        << " s (samples with an estimate); settling threshold " << format_metric(r.settling_threshold) << ' '
        << u << " on the ensemble RMSE.\n\n";
    out << markdown_table(r) << '\n';
    out << "Honesty of the `ok` rows, z = (alpha_P - truth) / alpha_p_std over the span (an honest std: 0.27 "
           "% "
           "beyond 3 std, var(z) = mean z^2 = 1):\n\n"
        << markdown_honesty_table(r) << '\n';
    if (r.adaline) {
      out << "ADALINE trained on " << r.adaline->records << " simulated records (seeds from "
          << r.adaline->first_seed << "), " << r.adaline->training_windows << " windows, "
          << r.adaline->result.epochs << " epochs, stop: " << to_string(r.adaline->result.reason) << ".\n\n";
    }
  }
  if (report.evaluations.size() > 1) {
    out << "## Comparison\n\n"
        << markdown_comparison(report.evaluations) << '\n'
        << markdown_honesty_comparison(report.evaluations) << '\n'
        << verdict(report.evaluations) << "\n\n";
  }
  if (report.sweep) {
    out << "## Sweep of `" << report.sweep->spec.key << "`\n\n"
        << markdown_sweep_table(*report.sweep) << '\n';
  }
  if (!report.figures.empty() || !report.figure_message.empty()) {
    out << "## Figures\n\n";
    if (!report.figure_message.empty()) out << report.figure_message << "\n\n";
    for (const auto& f : report.figures) {
      if (f.size() > 4 && f.substr(f.size() - 4) == ".png") out << "![" << f << "](" << f << ")\n\n";
    }
  }
  return out.str();
}

std::string report_json(const EvaluationReport& report) {
  const ReportSettings& s = report.settings;
  Json out{{"accelid_version", ACCELID_VERSION},
           {"command", s.command},
           {"settings",
            {{"scenario", s.scenario_source},
             {"seed", s.seed},
             {"runs", s.runs},
             {"threads", s.threads},
             {"set", s.assignments}}}};
  Json evaluations = Json::array();
  for (const auto& r : report.evaluations) evaluations.push_back(evaluation_json(r));
  out["evaluations"] = std::move(evaluations);
  out["sweep"] = report.sweep ? sweep_json(*report.sweep) : Json(nullptr);
  out["figures"] = report.figures;
  out["figure_message"] = report.figure_message;
  return out.dump(2) + "\n";
}

std::string format_progress(int done, int total, double elapsed_seconds, std::string_view what) {
  constexpr int kWidth = 30;
  const double fraction = total > 0 ? std::clamp(static_cast<double>(done) / total, 0.0, 1.0) : 1.0;
  const int filled = static_cast<int>(std::lround(fraction * kWidth));
  std::string line = "[" + std::string(static_cast<std::size_t>(filled), '#') +
      std::string(static_cast<std::size_t>(kWidth - filled), '.') + "] " + std::to_string(done) + "/" +
      std::to_string(total) + " " + std::string(what);
  if (done > 0 && elapsed_seconds > 0.0) {
    const double rate = done / elapsed_seconds;
    line += "  " + printf_string("%.3g", rate) + " " + std::string(what) + "/s  " +
        printf_string("%.0f", (total - done) / rate) + " s left";
  }
  return line;
}

void write_text_file(const std::filesystem::path& path, std::string_view text) {
  auto file = open_for_writing(path);
  if (std::fwrite(text.data(), 1, text.size(), file.get()) != text.size() || std::fflush(file.get()) != 0) {
    fail(path, errno);
  }
  close_file(std::move(file), path);
}

void write_curves_csv(const std::filesystem::path& path, const MonteCarloResult& r) {
  auto file = open_for_writing(path);
  writing(path, [&] { write_curves(file.get(), r); });
  close_file(std::move(file), path);
}

void write_sweep_csv(const std::filesystem::path& path, const SweepResult& s) {
  auto file = open_for_writing(path);
  writing(path, [&] { write_sweep(file.get(), s); });
  close_file(std::move(file), path);
}

namespace {

void write_curves(std::FILE* file, const MonteCarloResult& r) {
  CsvWriter csv(file);
  std::vector<std::string> header{"t", "alpha", "alpha_p_true"};
  for (const auto& m : r.methods) {
    const std::string n = method_name(m.method);
    for (const char* column : {"_alpha_p", "_error", "_rmse", "_bias"}) header.push_back(n + column);
  }
  csv.write_header(header);
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    csv.add(r.t[i]).add(at(r.run0_alpha, i)).add(at(r.run0_alpha_p_true, i));
    for (const auto& m : r.methods) {
      const double estimate = at(m.run0_alpha_p, i);
      csv.add(estimate).add(estimate - at(r.run0_alpha_p_true, i)).add(at(m.ensemble_rmse, i));
      csv.add(at(m.ensemble_bias, i));
    }
    csv.end_row();
  }
  csv.flush();
}

void write_sweep(std::FILE* file, const SweepResult& s) {
  CsvWriter csv(file);
  std::vector<Method> methods;
  if (!s.points.empty()) {
    for (const auto& m : s.points.front().result.methods) methods.push_back(m.method);
  }
  std::vector<std::string> header{"value", "axis", "crlb_known", "crlb_unknown"};
  for (const Method method : methods) {
    const std::string n = method_name(method);
    for (const char* column : {"_bias", "_abs_bias", "_rmse", "_max", "_rmse_second_half", "_ratio_known"}) {
      header.push_back(n + column);
    }
  }
  csv.write_header(header);
  const double scale = sweep_axis_scale(s.spec.key);
  for (const auto& p : s.points) {
    csv.add(p.value).add(p.value * scale).add(p.result.crlb.known).add(p.result.crlb.unknown);
    for (const Method method : methods) {
      const MethodMetrics* m = p.result.find(method);
      csv.add(m->alpha_p.bias())
          .add(std::abs(m->alpha_p.bias()))
          .add(m->alpha_p.rmse())
          .add(m->alpha_p.max());
      csv.add(m->alpha_p_second_half.rmse()).add(m->crlb_ratio_known);
    }
    csv.end_row();
  }
  csv.flush();
}

}  // namespace

}  // namespace accelid
