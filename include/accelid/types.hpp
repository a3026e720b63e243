// accelid/types.hpp: fixed-size Eigen types, the per-sample Status and the Estimate every estimator emits.
//
// Notation (docs/theory.md, "Notation"): the sensor reads alpha*(t_i) = alpha_P + alpha_ZM(t_i) + noise. The state to
// identify is Z = (alpha_P, alpha_C, alpha_S). alpha_C and alpha_S are the amplitudes of the oscillation
// "at the current time": with the time origin at the newest sample t_n,
//     alpha_ZM(t_n + tau) = e^{lambda tau} (alpha_C sin(mu tau) + alpha_S cos(mu tau))        (stable)
//     alpha_ZM(t_n + tau) = e^{lambda tau} (alpha_C sinh(nu tau) + alpha_S cosh(nu tau))      (unstable)
// so alpha_S = alpha_ZM(t_n) and alpha_C = (alpha_ZM'(t_n) - lambda alpha_ZM(t_n)) / mu (or / nu), where
// lambda is the real part of the oscillation's eigenvalues (-xi for equation (1)). Every estimator and the
// simulator's truth columns use this one convention, so their outputs are comparable sample by sample.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string_view>

namespace accelid {

using Vector2 = Eigen::Matrix<double, 2, 1>;
using Vector3 = Eigen::Matrix<double, 3, 1>;
using Matrix2 = Eigen::Matrix<double, 2, 2>;
using Matrix3 = Eigen::Matrix<double, 3, 3>;
using RowVector3 = Eigen::Matrix<double, 1, 3>;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Outcome of one per-sample step. Numerical trouble is reported here, never thrown.
enum class Status : std::uint8_t {
  kOk = 0,  ///< measurement used, estimate valid
  kWarmup,  ///< not enough samples yet (e.g. the LSQ window is not full); alpha_p is NaN
  kGap,  ///< input was NaN/Inf or missing: predicted through, estimate still written
  kOutlier,  ///< innovation gate rejected the sample: predicted through, reported
  kRankDeficient,  ///< the data cannot separate alpha_P from the oscillation (window too short, gaps)
  kNumericalFailure,  ///< a factorisation failed (covariance not positive definite); state kept
  kModelMismatch  ///< the estimate is computed, but the consistency test says the data disagree with the
  ///< model (consistency_monitor.hpp): the row would otherwise have been kOk
};

/// Number of Status values (codes 0 .. kStatusCount - 1).
inline constexpr int kStatusCount = 7;

/// The lower-case word written in the CSV `status` column.
constexpr std::string_view to_string(Status status) noexcept {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kWarmup: return "warmup";
    case Status::kGap: return "gap";
    case Status::kOutlier: return "outlier";
    case Status::kRankDeficient: return "rank_deficient";
    case Status::kNumericalFailure: return "numerical_failure";
    case Status::kModelMismatch: return "model_mismatch";
  }
  return "unknown";
}

/// Status codes 0..6 as written in binary tables (code 6 is model_mismatch).
inline constexpr int kStatusCodeCount = kStatusCount;
/// The CSV word of a status code; "" when the code is not one of 0..6.
constexpr std::string_view status_word(int code) noexcept {
  return code >= 0 && code < kStatusCount ? to_string(static_cast<Status>(code)) : std::string_view();
}
/// The code of a status word; -1 when it is none.
constexpr int status_code(std::string_view word) noexcept {
  for (int c = 0; c < kStatusCount; ++c)
    if (to_string(static_cast<Status>(c)) == word) return c;
  return -1;
}

/// One estimator output for one input sample. Fields an estimator does not produce stay NaN and are
/// written as empty CSV cells. All angles are in the signal's units.
struct Estimate {
  double alpha_p = kNaN;  ///< equilibrium reading alpha_P (proportional to the acceleration)
  double alpha_c = kNaN;  ///< oscillation amplitude multiplying sin, at the current time
  double alpha_s = kNaN;  ///< oscillation amplitude multiplying cos, at the current time
  double alpha_p_std = kNaN;  ///< the estimator's own standard deviation of alpha_p
  double nis = kNaN;  ///< normalised innovation squared (filters only)
  double omega0 = kNaN;  ///< identified w0, rad/s (adaptive estimators only)
  double omega0_std = kNaN;
  double xi = kNaN;  ///< identified xi, 1/s (adaptive estimators only)
  double xi_std = kNaN;
  Status status = Status::kOk;
};

}  // namespace accelid
