#include "accelid/estimate/registry.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "accelid/estimate/adaptive/adaptive_smoother.hpp"

namespace accelid {
namespace {

constexpr Method kEveryMethod[] = {Method::kKalman, Method::kLsq, Method::kAdaline, Method::kAdaptive,
                                   Method::kWindowFit};

std::string available_names() {
  std::string names;
  for (const Method m : all_methods()) names += (names.empty() ? "" : ", ") + std::string(to_string(m));
  return names;
}

// The adaptive estimator's hooks that AdaptiveEkf does not carry itself: its Estimate has w0 and xi, it starts
// from a batch, and the fixed-interval smoother runs with the same first guesses and options.
class AdaptiveEstimator final : public EstimatorAdapter<AdaptiveEkf> {
 public:
  AdaptiveEstimator(const OscillatorParameters& first_guess, const AdaptiveEkf::Options& options)
      : EstimatorAdapter<AdaptiveEkf>("adaptive", first_guess, options) {}
  bool identifies_parameters() const noexcept override { return true; }
  bool can_smooth() const noexcept override { return true; }
  std::vector<Estimate> smooth(std::span<const double> alpha) const override {
    return AdaptiveSmoother(get().first_guess(), get().options()).smooth(alpha);
  }
  long long startup_samples() const noexcept override {
    return static_cast<long long>(get().startup_samples());
  }
};

// The window fit's Estimate has w0 and xi.
class WindowFitEstimator final : public EstimatorAdapter<WindowFit> {
 public:
  WindowFitEstimator(const OscillatorParameters& first_guess, const WindowFit::Options& options)
      : EstimatorAdapter<WindowFit>("window-fit", first_guess, options) {}
  bool identifies_parameters() const noexcept override { return true; }
};

}  // namespace

std::string_view to_string(Method method) noexcept {
  switch (method) {
    case Method::kKalman: return "kalman";
    case Method::kLsq: return "lsq";
    case Method::kAdaline: return "adaline";
    case Method::kAdaptive: return "adaptive";
    case Method::kWindowFit: return "window-fit";
  }
  return "unknown";
}

const std::vector<Method>& all_methods() {
  static const std::vector<Method> methods(std::begin(kEveryMethod), std::end(kEveryMethod));
  return methods;
}

Method parse_method(std::string_view text, std::string_view what) {
  for (const Method m : kEveryMethod) {
    if (text == to_string(m)) return m;
  }
  throw std::invalid_argument(std::string(what) + ": unknown method '" + std::string(text) +
                              "'; available: " + available_names() + " (or all)");
}

std::vector<Method> parse_method_list(std::string_view text, std::string_view what) {
  if (text == "all") return all_methods();
  std::vector<Method> methods;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t comma = std::min(text.find(',', begin), text.size());
    const std::string_view name = text.substr(begin, comma - begin);
    if (name.empty()) {
      throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                                  "': empty method name; use a comma-separated list of " + available_names());
    }
    const Method m = parse_method(name, what);
    if (std::find(methods.begin(), methods.end(), m) == methods.end()) methods.push_back(m);
    begin = comma + 1;
  }
  return methods;
}

MethodOutputs method_outputs(Method method) noexcept {
  switch (method) {
    case Method::kKalman:
    case Method::kAdaline: return {};
    case Method::kLsq: return {.parameters = false, .extra = SlidingLsq::kExtraOutputs};
    case Method::kAdaptive: return {.parameters = true, .extra = AdaptiveEkf::kExtraOutputs};
    case Method::kWindowFit: return {.parameters = true, .extra = WindowFit::kExtraOutputs};
  }
  return {};
}

std::unique_ptr<Estimator> make_estimator(Method method, const OscillatorParameters& params,
                                          const EstimatorSettings& settings) {
  switch (method) {
    case Method::kKalman: return make_estimator<KalmanFilter>("kalman", params, settings.kalman);
    case Method::kLsq: return make_estimator<SlidingLsq>("lsq", params, settings.lsq);
    case Method::kAdaline: {
      if (settings.adaline_weights.size() == 0)
        return make_estimator<Adaline>("adaline", params, settings.adaline);
      return make_estimator<Adaline>("adaline", params, settings.adaline, settings.adaline_weights);
    }
    case Method::kAdaptive: return std::make_unique<AdaptiveEstimator>(params, settings.adaptive);
    case Method::kWindowFit: return std::make_unique<WindowFitEstimator>(params, settings.window_fit);
  }
  throw std::invalid_argument("method: unknown method code " + std::to_string(static_cast<int>(method)));
}

}  // namespace accelid
