// accelid/estimate/option_tables.hpp: every estimator's option table (option_table.hpp), by method, for the
// code generated from them: the CLI's flags and "option of another method" refusal, the evaluate keys
// METHOD.NAME (METHOD with '_' for '-': window_fit.huber_k), the parity test. The nested structs
// (visit_nested_options) add METHOD.NESTED.NAME keys and --NESTED-NAME flags.
#pragma once

#include <span>
#include <string>
#include <type_traits>

#include "accelid/estimate/adaline/adaline_options_table.hpp"
#include "accelid/estimate/adaptive/adaptive_options_table.hpp"
#include "accelid/estimate/kalman/kalman_options_table.hpp"
#include "accelid/estimate/lsq/sliding_lsq_options_table.hpp"
#include "accelid/estimate/registry.hpp"
#include "accelid/estimate/window_fit/window_fit_options_table.hpp"

namespace accelid {

/// Calls visit(method, rows) for each method's table, in the order of all_methods(): rows is a
/// std::span<const OptionRow<Options>> of that method's Options type.
template <typename Visitor>
void visit_option_tables(Visitor&& visit) {
  visit(Method::kKalman, std::span<const OptionRow<KalmanFilterOptions>>(kKalmanOptionRows));
  visit(Method::kLsq, std::span<const OptionRow<SlidingLsqOptions>>(kSlidingLsqOptionRows));
  visit(Method::kAdaline, std::span<const OptionRow<Adaline::Options>>(kAdalineOptionRows));
  visit(Method::kAdaptive, std::span<const OptionRow<AdaptiveEkfOptions>>(kAdaptiveOptionRows));
  visit(Method::kWindowFit, std::span<const OptionRow<WindowFitOptions>>(kWindowFitOptionRows));
}

/// Calls visit(method, nested) for each nested Options struct of a method's Options (option_table.hpp's
/// NestedOptions): adaptive's fit, window-fit's search.
template <typename Visitor>
void visit_nested_options(Visitor&& visit) {
  visit(Method::kAdaptive, kAdaptiveFitNested);
  visit(Method::kWindowFit, kWindowFitSearchNested);
}

/// The member of `holder` that holds the options of the table `rows`: `holder` is any struct with one member
/// per method named kalman, lsq, adaline, adaptive, window_fit (EstimatorSettings, evaluate's MethodOptions);
/// const when `holder` is.
template <typename Holder, typename Options>
auto& options_of(Holder& holder, std::span<const OptionRow<Options>> /*rows*/) {
  if constexpr (std::is_same_v<Options, KalmanFilterOptions>) {
    return holder.kalman;
  } else if constexpr (std::is_same_v<Options, SlidingLsqOptions>) {
    return holder.lsq;
  } else if constexpr (std::is_same_v<Options, Adaline::Options>) {
    return holder.adaline;
  } else if constexpr (std::is_same_v<Options, AdaptiveEkfOptions>) {
    return holder.adaptive;
  } else {
    static_assert(std::is_same_v<Options, WindowFitOptions>, "not the Options of a method");
    return holder.window_fit;
  }
}

/// The prefix of a method's evaluate keys: "kalman", "lsq", "adaline", "adaptive", "window_fit".
inline std::string option_key_prefix(Method method) {
  std::string out(to_string(method));
  for (char& c : out) {
    if (c == '-') c = '_';
  }
  return out;
}

}  // namespace accelid
