// accelid/pipeline/run_checks.hpp: the warnings and the end-of-run summary of the estimate pipeline
// (`accelid estimate`, Python's run_pipeline; docs/consistency.md).
//
// Warnings are kept once each, as they are found, and handed to the listener (the CLI prints them to stderr) (the amplitude warning at the end, with the row where the
// bias was largest against the std): w0 dt > pi (aliasing); an amplitude whose frequency shift (about A^2/16 of
// w0 for equation (1)'s sin, near the stable equilibrium) biases a linear model's alpha_P by more than its std; a
// window or memory longer than the record; a --sigma far from the noise std the data show (from third
// differences, which remove the oscillation to (w dt)^3 of its amplitude). The summary (rows per status, the final
// alpha_P +- std, w0 and xi for the adaptive estimator, the warnings) is summary_lines(); the CLI prints it when
// stderr is a terminal or --summary is given, and --quiet silences both. Notices (a last line without a line
// end, accel cells left empty) go to the listener too but are not counted among the warnings.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

struct RunCheckSettings {
  std::string method;
  std::string units = "arcsec";
  bool linear_model = true;  ///< kalman, lsq, adaline: the amplitude bias warning applies
  bool adaptive = false;  ///< the summary shows w0 and xi
};

class RunChecks {
 public:
  /// Sees each warning's text as it is found; `counted`: a warning of the summary, false for a notice.
  using Listener = std::function<void(const std::string& text, bool counted)>;

  explicit RunChecks(RunCheckSettings settings, Listener listener = {});

  /// Keeps `text` for the summary and hands it to the listener, the first time `key` is warned.
  void warn(const std::string& key, const std::string& text);
  /// A message that is not one of the summary's warnings (handed to the listener, kept in notices()).
  void notice(const std::string& text);
  /// Once the parameters are known: the aliasing warning; `sigma` (signal units, NaN: not given) for the
  /// noise check; `window` (samples, 0: none) for the record-length check, named by `window_what`.
  void configure(const OscillatorParameters& p, double sigma, long long window,
                 const std::string& window_what);
  /// One input sample and its estimate.
  void observe(double alpha, const Estimate& e);
  /// A signal that is not an angle (scaled_estimator.hpp): `radians_per_unit` of the input; configure()'s
  /// parameters and sigma are then the estimator's (radians), the rows the input's units. Before configure().
  void set_signal_scale(double radians_per_unit) noexcept { signal_scale_ = radians_per_unit; }
  /// A line of the summary that is not a warning (how the input was read, what the start-up found).
  void note(const std::string& text) { notes_.push_back(text); }
  /// Why rows may have no estimate (the start-up's findings); the warning at the end of a run in which no
  /// row had one gives these reasons, each naming the flag that helps.
  void explain(const std::string& reason) { reasons_.push_back(reason); }
  /// The method-specific outputs of the row at time `t` (estimator.extra_output_names()): a `params_held`
  /// that turns 1 is warned once, and the summary says since when the parameters are held.
  void observe_extra(double t, std::span<const std::string_view> names, std::span<const double> values);
  /// A row the whiteness test flagged (model_mismatch for correlated innovations), with the window's lag-1
  /// autocorrelation; finish() warns once about them.
  void observe_correlated(double lag1);
  /// End of the record: the remaining warnings.
  void finish();
  /// The summary, one line each (the CLI prefixes "accelid: summary: "): rows per status, the notes, the
  /// final estimate, the holds, the warnings.
  std::vector<std::string> summary_lines() const;
  const std::vector<std::string>& warnings() const noexcept { return warnings_; }
  const std::vector<std::string>& notices() const noexcept { return notices_; }
  /// The keys of warnings(), in the same order ("aliasing", "sigma", "no-estimate", ...).
  const std::vector<std::string>& warning_keys() const noexcept { return keys_; }

 private:
  void check_noise();

  RunCheckSettings settings_;
  Listener listener_;
  std::vector<std::string> keys_, warnings_, notices_;
  std::vector<std::string> notes_, reasons_;
  double signal_scale_ = 0.0;  // 0: the units are an angle
  std::array<std::uint64_t, kStatusCount> counts_{};
  std::uint64_t rows_ = 0;
  std::uint64_t correlated_rows_ = 0;
  double correlated_lag1_ = 0.0;  // the largest |lag-1 autocorrelation| of a flagged row
  Estimate last_{};
  bool have_last_ = false;
  OscillatorParameters params_{};
  bool configured_ = false;
  double sigma_ = kNaN;
  long long window_ = 0;
  std::string window_what_;
  double radians_per_unit_ = 1.0;
  // Third differences of the first samples (noise check).
  std::array<double, 4> recent_{};
  int recent_count_ = 0;
  std::vector<double> third_differences_;
  bool noise_checked_ = false;
  // Parameter hold: whether the last row had params_held = 1, since when, and how many holds began.
  bool held_ = false;
  double held_since_ = kNaN;
  std::uint64_t holds_ = 0;
  // Amplitude bias: the row where bias / std was largest.
  double worst_bias_ratio_ = 0.0, worst_bias_ = 0.0, worst_amplitude_deg_ = 0.0, worst_shift_ = 0.0;
};

}  // namespace accelid
