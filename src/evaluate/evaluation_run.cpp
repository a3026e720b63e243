#include "accelid/evaluate/evaluation_run.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "accelid/evaluate/metrics.hpp"
#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/formats/scenario_toml.hpp"
#include "accelid/io/number_parse.hpp"

namespace accelid {

void refuse_keys_of_other_methods(const std::vector<std::string>& assignments,
                                  const std::vector<Method>& methods) {
  for (const std::string& assignment : assignments) {
    const std::string key(trim(assignment.substr(0, assignment.find('='))));
    const std::vector<Method> owners = evaluation_key_methods(key);
    if (owners.empty()) continue;  // a scenario or derived key
    if (std::any_of(owners.begin(), owners.end(),
                    [&](Method m) { return std::find(methods.begin(), methods.end(), m) != methods.end(); }))
      continue;
    std::string names;
    for (const Method m : owners) names += (names.empty() ? "" : ", ") + std::string(to_string(m));
    throw std::invalid_argument(
        "--set " + key + " is a key of --methods " + names +
        ", which this evaluation does not run (add it to --methods, or remove the key)");
  }
}

namespace {

/// An assignment of a setting the survey evaluation chooses from the filter length.
bool sets_a_survey_choice(const std::string& assignment) {
  const std::string key(trim(assignment.substr(0, assignment.find('='))));
  return key == "window_periods" || key == "kalman_q_r" || key == "kalman.q_r" ||
      key == "adaptive.memory_periods";
}

}  // namespace

SurveyRun run_survey_request(const SurveyRequest& q) {
  return run_survey_request(load_scenario(q.scenario), q);
}

SurveyRun run_survey_request(const Scenario& scenario, const SurveyRequest& q) {
  EvaluationSetup setup{scenario, MethodOptions{}};
  for (const auto& assignment : q.assignments) {
    if (!sets_a_survey_choice(assignment)) apply_assignment(setup, assignment, "--set");
  }
  setup.scenario.validate();
  SurveyEvaluationOptions options;
  if (q.filter.empty()) {
    options.resolution = q.resolution;
    options.filter = filter_for_resolution(q.resolution, survey_line_median_speed(setup.scenario));
  } else {
    options.filter = parse_survey_filter(q.filter, "--filter");
  }
  // Each method's smoothing from the filter length (survey.hpp), unless an assignment gives it.
  apply_survey_choices(setup.methods, setup.scenario, options.filter.length_s);
  for (const auto& assignment : q.assignments) {
    if (sets_a_survey_choice(assignment)) apply_assignment(setup, assignment, "--set");
  }
  const std::vector<Method> methods = parse_method_list(q.methods, "--methods");
  refuse_keys_of_other_methods(q.assignments, methods);
  options.runs = q.runs;
  options.base_seed = q.seed;
  options.estimator_delay = q.estimator_delay;
  options.nav_lag = q.nav_lag;
  const MethodFactory factory(setup.scenario, methods, setup.methods);
  const double memory_s = setup.methods.adaptive.memory_s > 0.0
      ? setup.methods.adaptive.memory_s
      : setup.methods.adaptive.memory_periods * setup.scenario.assumed_parameters().period();
  return {evaluate_survey(factory, options), setup.methods, memory_s};
}

std::string survey_evaluation_markdown(const SurveyRequest& q) {
  const SurveyRun run = run_survey_request(q);
  const SurveyEvaluation& r = run.evaluation;
  const MethodOptions& methods = run.methods;
  std::ostringstream out;
  out << "## accelid evaluate: scenario `survey`, " << q.runs << " runs, seed " << q.seed << "\n\n"
      << "Filtered free-air anomaly against the truth along the line; filter " << to_string(r.options.filter)
      << (q.filter.empty() ? " (from --resolution " + format_metric(q.resolution) + " m)" : std::string())
      << ", lsq/adaline window " << format_metric(methods.window_periods) << " periods"
      << ", kalman q_r " << format_metric(methods.kalman_q_r) << ", adaptive memory "
      << format_metric(run.adaptive_memory_s) << " s"
      << ", median speed " << format_metric(r.median_speed) << " m/s, half-wavelength resolution "
      << format_metric(r.half_wavelength) << " m. Reference: the same filter on the true specific force.\n\n"
      << "| method | anomaly RMSE (mGal) | reference RMSE (mGal) | ratio | ratio std over runs | nav lag (s) "
         "| estimator delay (s) | rows |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const SurveyMethodResult& m : r.methods) {
    out << "| " << to_string(m.method) << " | " << format_metric(m.rmse) << " | "
        << format_metric(m.reference_rmse) << " | " << format_metric(m.ratio) << " | "
        << format_metric(m.ratio_std) << " | " << format_metric(m.mean_lag) << " | "
        << format_metric(m.estimator_delay) << " | " << m.rows << " |\n";
  }
  return out.str();
}

std::string evaluation_markdown(const EvaluationReport& report, int runs, std::uint64_t seed,
                                const std::string& sweep_key) {
  const MonteCarloResult& result = report.evaluations.front();
  std::ostringstream out;
  out << "## accelid evaluate: scenario `" << result.scenario.name << "`, " << runs << " runs, seed " << seed
      << "\n\n"
      << "CRLB (alpha_P, " << format_metric(result.crlb.periods)
      << "-period window): " << format_metric(result.crlb.known) << ' '
      << angle_unit_label(result.scenario.units) << " with w0, xi known; "
      << format_metric(result.crlb.unknown) << " with w0, xi unknown.\n\n"
      << markdown_table(result) << '\n'
      << markdown_honesty_table(result);
  if (report.sweep) out << "\n### Sweep of `" << sweep_key << "`\n\n" << markdown_sweep_table(*report.sweep);
  return out.str();
}

}  // namespace accelid
