// accelid/evaluate/demo.hpp: `accelid demo`: the default and hard scenarios through every estimator, the
// assumed-w0 sweep, the comparison's Markdown and its acceleration view (docs/theory.md 3.4). The caller
// prints the Markdown and writes the report directory (report_directory.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "accelid/evaluate/monte_carlo.hpp"
#include "accelid/evaluate/report.hpp"

namespace accelid {

struct DemoOptions {
  int runs = 10;  ///< seeded runs per scenario
  int sweep_runs = 4;  ///< runs per sweep point (0: no sweep)
  std::uint64_t seed = 1;
  int threads = 0;
  std::vector<std::string> assignments;  ///< KEY=VALUE applied to both scenarios
};

/// File-name prefixes of the two scenarios' figures, in the order they are run (fixed, not the scenario
/// names, which an assignment name=... could make equal).
inline const std::string kDemoPrefixes[] = {"default_", "hard_"};

/// A progress callback for the run labelled `label` (may return an empty function).
using DemoProgress = std::function<std::function<void(int, int)>(const std::string& label)>;

/// Runs the two scenarios and the sweep.
EvaluationReport run_demo(const DemoOptions& options, const DemoProgress& progress);

/// The comparison's alpha_P RMSE and bias as accelerations (the `accel` column of estimate --accel).
std::string acceleration_table(const std::vector<MonteCarloResult>& evaluations);

/// What `accelid demo` prints: the comparison, the verdict, the acceleration view and where the report is.
std::string demo_markdown(const EvaluationReport& report, const DemoOptions& options,
                          const std::string& report_path);

}  // namespace accelid
