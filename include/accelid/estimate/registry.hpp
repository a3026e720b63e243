// accelid/estimate/registry.hpp: the one place that maps a method name and its options to an Estimator.
//
// The command line (`accelid estimate`, `accelid calibrate`), the evaluation (evaluate/methods.hpp) and Python
// (accelid.make_estimator, MethodFactory.make) all build their estimators here, so a method is added in one
// place (docs/architecture.md, "Adding an estimator"). Each caller fills the Options of the method it runs from
// what it knows (flags, a scenario, keyword arguments); the registry only constructs, and the constructors
// validate (std::invalid_argument naming the field).
//
// The Estimators built here have every hook their method has (estimator.hpp): the LSQ's extra outputs, the
// ADALINE's reference input, the adaptive estimator's identified parameters, start-up length and whole-record
// smoother (adaptive_smoother.hpp, with the estimator's own configuration).
#pragma once

#include <type_traits>

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/estimator.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/estimate/window_fit/window_fit.hpp"
#include "accelid/model/parameters.hpp"

namespace accelid {

/// Every estimator of the registry also has the block form run(alpha, out), out[i] = step(alpha[i]).
template <typename T>
concept BlockEstimator = StreamingEstimator<T> &&
    requires(T& e, std::span<const double> a, std::span<Estimate> o) {
  { e.run(a, o) }
  noexcept;
};

static_assert(BlockEstimator<KalmanFilter>);
static_assert(BlockEstimator<SlidingLsq> && ExtraOutputEstimator<SlidingLsq>);
static_assert(BlockEstimator<Adaline> && ReferenceLearningEstimator<Adaline>);
static_assert(BlockEstimator<AdaptiveEkf>);
static_assert(BlockEstimator<WindowFit> && ExtraOutputEstimator<WindowFit>);

enum class Method : std::uint8_t {
  kKalman,  ///< the paper's Kalman filter, eqs. (3)-(18) (kalman/kalman_filter.hpp)
  kLsq,  ///< sliding least squares with constant coefficients (lsq/sliding_lsq.hpp)
  kAdaline,  ///< the ADALINE of eqs. (19)-(21) (adaline/adaline.hpp)
  kAdaptive,  ///< the self-calibrating estimator, w0 and xi identified from the data (adaptive/adaptive_ekf.hpp)
  kWindowFit  ///< robust damped-sinusoid fit with free w0, xi to each sliding window (window_fit/window_fit.hpp)
};

/// "kalman", "lsq", "adaline", "adaptive", "window-fit".
std::string_view to_string(Method method) noexcept;
/// Parses one method name; throws std::invalid_argument naming `what`, the text and the available methods.
Method parse_method(std::string_view text, std::string_view what = "method");
/// Comma-separated method names, or "all"; duplicates are dropped, the order is kept. Throws
/// std::invalid_argument naming `what` for an empty list or an unknown name.
std::vector<Method> parse_method_list(std::string_view text, std::string_view what = "--methods");
/// Every method of the registry, in report order.
const std::vector<Method>& all_methods();

/// What an Estimator of a method reports beyond the fields every method fills, known without building one
/// (the column layout of `accelid estimate` and `accelid plot`); equal to the built estimator's hooks (tested).
struct MethodOutputs {
  bool parameters = false;  ///< Estimator::identifies_parameters(): omega0, omega0_std, xi, xi_std
  std::span<const std::string_view> extra{};  ///< Estimator::extra_output_names()
};
MethodOutputs method_outputs(Method method) noexcept;

/// The options of every method; make_estimator() reads only those of the method it builds.
struct EstimatorSettings {
  KalmanFilter::Options kalman{};
  SlidingLsq::Options lsq{};
  /// Its `nominal` is replaced by the parameters given to make_estimator(), as the other methods take them.
  Adaline::Options adaline{};
  /// ADALINE start weights, 3 x adaline.window (e.g. from a weights file or training); empty: adaline.init.
  AdalineWeights adaline_weights{};
  AdaptiveEkf::Options adaptive{};
  /// Its window defaults to window_periods (2) damped periods of the parameters given to make_estimator().
  WindowFit::Options window_fit{};
};

/// The settings whose options of `method` are `get(std::type_identity<Options>{})` (that method's Options
/// type), the other methods' at their defaults: for a caller that holds one method's options as a dynamic
/// value (Python's options object).
template <typename Get>
EstimatorSettings settings_with(Method method, Get&& get) {
  EstimatorSettings settings;
  switch (method) {
    case Method::kKalman: settings.kalman = get(std::type_identity<KalmanFilter::Options>{}); break;
    case Method::kLsq: settings.lsq = get(std::type_identity<SlidingLsq::Options>{}); break;
    case Method::kAdaline: settings.adaline = get(std::type_identity<Adaline::Options>{}); break;
    case Method::kAdaptive: settings.adaptive = get(std::type_identity<AdaptiveEkf::Options>{}); break;
    case Method::kWindowFit: settings.window_fit = get(std::type_identity<WindowFit::Options>{}); break;
  }
  return settings;
}

/// A fresh estimator of `method` for the element `params` (for the adaptive estimator: first guesses of w0 and
/// xi). Throws std::invalid_argument naming the field on bad parameters or options.
std::unique_ptr<Estimator> make_estimator(Method method, const OscillatorParameters& params,
                                          const EstimatorSettings& settings);

}  // namespace accelid
