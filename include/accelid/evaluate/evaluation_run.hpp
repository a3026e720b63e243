// accelid/evaluate/evaluation_run.hpp: what `accelid evaluate` does between its flags and its output: the
// refusal of a method key whose method does not run, the simulated survey line's evaluation from a scenario
// and its assignments, and the Markdown of both kinds of evaluation (the caller prints it).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "accelid/evaluate/report.hpp"
#include "accelid/evaluate/survey.hpp"
#include "accelid/evaluate/sweep.hpp"

namespace accelid {

/// A method key (kalman_q_r, adaline_epochs, ...) among `assignments` (KEY=VALUE) of a method not in
/// `methods` would change nothing: std::invalid_argument naming it (as `--set KEY`).
void refuse_keys_of_other_methods(const std::vector<std::string>& assignments,
                                  const std::vector<Method>& methods);

/// The survey evaluation's inputs as the command line gives them.
struct SurveyRequest {
  std::string scenario = "survey";  ///< a built-in name or a TOML file
  std::vector<std::string> assignments;  ///< --set KEY=VALUE, in order
  std::string methods = "all";
  int runs = 20;
  std::uint64_t seed = 1;
  std::string filter;  ///< empty: from `resolution`
  double resolution = 1440.0;  ///< m
  double nav_lag = 0.0;  ///< NaN: found from the data
  double estimator_delay = std::numeric_limits<double>::quiet_NaN();  ///< NaN: found per method
};

/// A survey evaluation and the method settings it ran with.
struct SurveyRun {
  SurveyEvaluation evaluation;
  MethodOptions methods;
  double adaptive_memory_s = 0.0;  ///< the adaptive memory the run used, s (memory_s, else memory_periods)
};

/// Runs the survey evaluation: the LSQ/ADALINE window, kalman's q_r and adaptive's memory from the filter
/// (survey_window_periods, survey_kalman_q_r, survey_adaptive_memory_s) unless an assignment (window_periods,
/// kalman_q_r or kalman.q_r, adaptive.memory_periods or adaptive.memory_s) gives them. `accelid evaluate
/// --scenario survey` and Python's evaluate_survey.
SurveyRun run_survey_request(const SurveyRequest& request);
/// The same with `scenario` in place of request.scenario (Python passes a Scenario).
SurveyRun run_survey_request(const Scenario& scenario, const SurveyRequest& request);
/// The Markdown report of run_survey_request(request).
std::string survey_evaluation_markdown(const SurveyRequest& request);

/// The Markdown of a Monte Carlo evaluation (and its sweep of `sweep_key`, when the report has one).
std::string evaluation_markdown(const EvaluationReport& report, int runs, std::uint64_t seed,
                                const std::string& sweep_key);

}  // namespace accelid
