#include "accelid/pipeline/run_checks.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "accelid/io/csv_writer.hpp"

namespace accelid {
namespace {

// Third differences of white noise have variance (1 + 9 + 9 + 1) sigma^2 = 20 sigma^2.
constexpr double kThirdDifferenceGain = 20.0;
// The noise check uses the first samples (a bounded buffer: the stream may be endless).
constexpr std::size_t kNoiseSamples = 20000;
// --sigma is "far" from the data when the ratio is outside [1/2, 2].
constexpr double kNoiseRatio = 2.0;
constexpr double kNoiseFloor = 1e-3;

std::string number(double v, int digits = 3) { return format_significant(v, digits); }

}  // namespace

RunChecks::RunChecks(RunCheckSettings settings, Listener listener)
    : settings_(std::move(settings)), listener_(std::move(listener)) {
  third_differences_.reserve(kNoiseSamples);
}

void RunChecks::warn(const std::string& key, const std::string& text) {
  if (std::find(keys_.begin(), keys_.end(), key) != keys_.end()) return;
  keys_.push_back(key);
  warnings_.push_back(text);
  if (listener_) listener_(text, true);
}

void RunChecks::notice(const std::string& text) {
  notices_.push_back(text);
  if (listener_) listener_(text, false);
}

void RunChecks::configure(const OscillatorParameters& p, double sigma, long long window,
                          const std::string& window_what) {
  params_ = p;
  configured_ = true;
  sigma_ = sigma;
  window_ = window;
  window_what_ = window_what;
  radians_per_unit_ = radians_per_unit(p.units);
  if (signal_scale_ > 0.0) {
    radians_per_unit_ = signal_scale_;
    sigma_ = sigma / signal_scale_;
  }
  const double phase_per_sample = p.omega0 * p.dt;
  if (phase_per_sample > std::numbers::pi) {
    warn("aliasing",
         "w0 dt = " + number(phase_per_sample) +
             " rad is above pi: the oscillation is sampled less than twice per period and aliases "
             "(w0 = " +
             number(p.omega0) + " rad/s, dt = " + number(p.dt) + " s)");
  }
}

void RunChecks::observe(double alpha, const Estimate& e) {
  ++rows_;
  ++counts_[static_cast<std::size_t>(e.status)];
  if (std::isfinite(e.alpha_p)) {
    last_ = e;
    have_last_ = true;
  }
  // Noise: third differences of consecutive finite samples.
  if (!noise_checked_) {
    if (std::isfinite(alpha)) {
      recent_[static_cast<std::size_t>(recent_count_ % 4)] = alpha;
      ++recent_count_;
      if (recent_count_ >= 4) {
        const auto at = [&](int back) {
          return recent_[static_cast<std::size_t>((recent_count_ - 1 - back) % 4)];
        };
        third_differences_.push_back(at(0) - 3.0 * at(1) + 3.0 * at(2) - at(3));
        if (third_differences_.size() >= kNoiseSamples) check_noise();
      }
    } else {
      recent_count_ = 0;
    }
  }
  // Amplitude bias of the linear models: equation (1)'s sin(a) lowers the frequency by about A^2/16 (relative);
  // a relative frequency error eps biases a linear model's alpha_P by about eps A (docs/theory.md 3.4).
  const bool estimated = e.status == Status::kOk || e.status == Status::kModelMismatch;
  if (settings_.linear_model && configured_ && params_.equilibrium == Equilibrium::kStable && estimated &&
      std::isfinite(e.alpha_p_std) && e.alpha_p_std > 0.0) {
    // Signal units; sqrt of the sum of squares, not hypot (several times its cost on every row): amplitudes
    // in any angle unit are far from overflow.
    const double amplitude = std::sqrt(e.alpha_c * e.alpha_c + e.alpha_s * e.alpha_s);
    const double a_rad = amplitude * radians_per_unit_;
    const double shift = a_rad * a_rad / 16.0;
    const double bias = shift * amplitude;
    if (bias / e.alpha_p_std > worst_bias_ratio_) {
      worst_bias_ratio_ = bias / e.alpha_p_std;
      worst_bias_ = bias;
      worst_amplitude_deg_ = a_rad * 180.0 / std::numbers::pi;
      worst_shift_ = shift;
    }
  }
}

void RunChecks::check_noise() {
  noise_checked_ = true;
  if (!(sigma_ > 0.0) || third_differences_.size() < 16) return;
  std::vector<double> magnitudes(third_differences_.size());
  std::transform(third_differences_.begin(), third_differences_.end(), magnitudes.begin(),
                 [](double d) { return std::abs(d); });
  const auto mid = magnitudes.begin() + static_cast<std::ptrdiff_t>(magnitudes.size() / 2);
  std::nth_element(magnitudes.begin(), mid, magnitudes.end());
  // Median |N(0, s^2)| = 0.6745 s (robust to outliers).
  const double data_sigma = *mid / 0.6744897501960817 / std::sqrt(kThirdDifferenceGain);
  const double ratio = data_sigma / sigma_;
  // Below kNoiseFloor the third differences show the signal's own rounding, not noise (noise-free synthetic data).
  if (ratio > kNoiseRatio || (ratio < 1.0 / kNoiseRatio && ratio > kNoiseFloor)) {
    warn("sigma",
         "--sigma " + number(sigma_) + " " + settings_.units +
             " is far from the noise std the data show, "
             "about " +
             number(data_sigma) + " " + settings_.units + " (" + number(ratio) +
             "x; from third differences of the first " + std::to_string(third_differences_.size() + 3) +
             " samples)");
  }
}

void RunChecks::observe_extra(double t, std::span<const std::string_view> names,
                              std::span<const double> values) {
  for (std::size_t i = 0; i < names.size() && i < values.size(); ++i) {
    if (names[i] != "params_held") continue;
    const bool held = values[i] == 1.0;
    if (held && !held_) {
      held_since_ = t;
      ++holds_;
      warn("params_held",
           "w0 and xi held since t = " + number(t, 8) +
               " s: the swing is below the noise (--hold-amplitude); their std grows with "
               "their random walks, alpha_P goes on (column params_held)");
    }
    held_ = held;
  }
}

void RunChecks::observe_correlated(double lag1) {
  ++correlated_rows_;
  if (std::abs(lag1) > std::abs(correlated_lag1_)) correlated_lag1_ = lag1;
}

void RunChecks::finish() {
  if (!noise_checked_) check_noise();
  if (correlated_rows_ > 0) {
    warn("whiteness",
         std::to_string(correlated_rows_) +
             " rows are model_mismatch because the innovations are correlated (lag-1 "
             "autocorrelation up to " +
             number(correlated_lag1_, 3) +
             "), which the white-noise alpha_p_std does not account for: coloured sensor noise or a "
             "disturbance (docs/consistency.md)");
  }
  if (worst_bias_ratio_ > 1.0) {
    warn("amplitude",
         "the amplitude " + number(worst_amplitude_deg_) + " deg shifts the frequency by about A^2/16 = " +
             number(worst_shift_) + " of w0, which biases the linear model's alpha_P by about " +
             number(worst_bias_) + " " + settings_.units + ", up to " + number(worst_bias_ratio_) +
             "x its std (use --method adaptive, which models sin(alpha))");
  }
  if (configured_ && window_ > 0 && static_cast<long long>(rows_) < window_) {
    warn("window",
         "the " + window_what_ + " (" + std::to_string(window_) + " samples) is longer than the record (" +
             std::to_string(rows_) + " rows)");
  }
  if (!have_last_ && rows_ > 0) {
    // Never a row-less run without a reason: the start-up's findings, else what the record lacked.
    std::string why;
    for (const auto& r : reasons_) why += (why.empty() ? "" : "; ") + r;
    if (why.empty() && configured_ && window_ > 0 && static_cast<long long>(rows_) < window_) {
      why = "the " + window_what_ + " (" + std::to_string(window_) + " samples) is longer than the record (" +
          std::to_string(rows_) + " rows)" +
          (settings_.adaptive ? ": give a shorter --startup-s, or a longer record"
                              : ": give a shorter window");
    }
    if (why.empty() && settings_.adaptive) {
      why =
          "the start-up fit explained no window of the record (every row warmup): no oscillation the "
          "model fits was found; check --signal-col and --units, and give --startup-s for a longer window";
    }
    if (why.empty()) why = "every input row was a gap or an outlier";
    warn("no-estimate", "no row has an estimate: " + why);
  }
}

std::vector<std::string> RunChecks::summary_lines() const {
  std::vector<std::string> lines;
  std::ostringstream s;
  s << rows_ << " rows (" << settings_.method << "):";
  bool first = true;
  for (int code = 0; code < kStatusCount; ++code) {
    if (counts_[static_cast<std::size_t>(code)] == 0) continue;
    s << (first ? " " : ", ") << to_string(static_cast<Status>(code)) << " "
      << counts_[static_cast<std::size_t>(code)];
    first = false;
  }
  lines.push_back(s.str());
  lines.insert(lines.end(), notes_.begin(), notes_.end());
  s.str("");
  if (have_last_) {
    s << "final alpha_P = " << number(last_.alpha_p, 10);
    if (std::isfinite(last_.alpha_p_std)) s << " +- " << number(last_.alpha_p_std, 3);
    s << " " << settings_.units << " (status " << to_string(last_.status) << ")";
    if (settings_.adaptive) {
      s << ", w0 = " << number(last_.omega0, 8) << " +- " << number(last_.omega0_std, 3)
        << " rad/s, xi = " << number(last_.xi, 6) << " +- " << number(last_.xi_std, 3) << " 1/s";
    }
  } else {
    s << "no estimate (every row " << (rows_ > 0 ? "without one" : "missing") << ")";
  }
  lines.push_back(s.str());
  if (holds_ > 0) {
    s.str("");
    if (held_) {
      s << "w0 and xi held since t = " << number(held_since_, 8) << " s: the swing is below the noise";
    } else {
      s << "w0 and xi were held, last from t = " << number(held_since_, 8) << " s, and resumed";
    }
    s << " (" << holds_ << (holds_ == 1 ? " hold" : " holds") << ")";
    lines.push_back(s.str());
  }
  lines.push_back(std::to_string(warnings_.size()) + " warning" + (warnings_.size() == 1 ? "" : "s") +
                  (warnings_.empty() ? "" : ":"));
  for (const auto& w : warnings_) lines.push_back("  " + w);
  return lines;
}

}  // namespace accelid
