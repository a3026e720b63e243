#include "accelid/calibrate/calibration.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "accelid/estimate/registry.hpp"

namespace accelid {

CalibrationMethod parse_calibration_method(std::string_view text, std::string_view what) {
  if (text == "kalman") return CalibrationMethod::kKalman;
  if (text == "lsq") return CalibrationMethod::kLsq;
  if (text == "adaptive") return CalibrationMethod::kAdaptive;
  throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                              "': use kalman, lsq or adaptive");
}

std::string_view to_string(CalibrationMethod method) noexcept {
  switch (method) {
    case CalibrationMethod::kKalman: return "kalman";
    case CalibrationMethod::kLsq: return "lsq";
    case CalibrationMethod::kAdaptive: return "adaptive";
  }
  return "kalman";
}

void CalibrationOptions::validate() const {
  require_parameter(std::isfinite(omega0) && omega0 > 0.0, "omega0", omega0, "must be > 0 rad/s");
  require_parameter(std::isfinite(xi) && xi >= 0.0, "xi", xi, "must be >= 0 1/s");
  require_parameter(std::isnan(dt) || (std::isfinite(dt) && dt > 0.0), "dt", dt, "must be > 0 s");
  require_parameter(std::isnan(sigma) || (std::isfinite(sigma) && sigma > 0.0), "sigma", sigma,
                    "must be > 0 signal units");
  require_parameter(std::isfinite(settle) && settle >= 0.0, "settle", settle, "must be >= 0 s");
  require_parameter(std::isfinite(min_periods) && min_periods > 0.0, "min_periods", min_periods,
                    "must be > 0");
  require_parameter(std::isfinite(g) && g > 0.0, "g", g, "must be > 0 m/s2");
  require_parameter(false_alarm > 0.0 && false_alarm < 0.5, "false_alarm", false_alarm,
                    "must be in (0, 0.5)");
  if (second_order && model != AccelModelKind::kLinear) {
    throw std::invalid_argument("second_order: the second-order term is for the linear model only");
  }
}

std::size_t CalibrationResult::flagged_count() const noexcept {
  return static_cast<std::size_t>(
      std::count_if(positions.begin(), positions.end(), [](const PositionResult& p) { return p.flagged; }));
}

double normal_quantile(double p) {
  return boost::math::quantile(boost::math::normal_distribution<double>(), p);
}

double chi_square_quantile(double p, double dof) {
  return boost::math::quantile(boost::math::chi_squared_distribution<double>(dof), p);
}

namespace {

std::string position_name(const PositionResult& p) {
  std::ostringstream m;
  m.precision(10);
  m << "position " << p.index + 1 << " (lines " << p.first_line << "-" << p.last_line << ", known " << p.known
    << ")";
  return m.str();
}

/// The regressors of one position: (1, a[, a^2]) or (1, atan(a / g)).
Eigen::RowVectorXd regressors(double known, const CalibrationOptions& o) {
  Eigen::RowVectorXd x(o.parameter_count());
  x(0) = 1.0;
  if (o.model == AccelModelKind::kPendulum) {
    x(1) = std::atan(known * metres_per_second2_per_unit(o.units) / o.g);
  } else {
    x(1) = known;
    if (o.second_order) x(2) = known * known;
  }
  return x;
}

struct Fit {
  Eigen::VectorXd theta;
  Eigen::MatrixXd covariance;
};

/// Weighted least squares over the positions in `used`: whitened rows, pivoted QR, Cov = P R^-1 R^-T P^T.
Fit weighted_fit(const std::vector<PositionResult>& positions, const std::vector<std::size_t>& used,
                 const CalibrationOptions& o) {
  const int p = o.parameter_count();
  Eigen::MatrixXd a(static_cast<Eigen::Index>(used.size()), p);
  Eigen::VectorXd b(static_cast<Eigen::Index>(used.size()));
  for (std::size_t r = 0; r < used.size(); ++r) {
    const PositionResult& pos = positions[used[r]];
    a.row(static_cast<Eigen::Index>(r)) = regressors(pos.known, o) / pos.alpha_p_std;
    b(static_cast<Eigen::Index>(r)) = pos.alpha_p / pos.alpha_p_std;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  qr.setThreshold(1e-12);
  if (qr.rank() < p) {
    throw CalibrationError("the known inputs cannot determine the " + std::to_string(p) +
                           " parameters of the model (need at least " + std::to_string(p) +
                           " positions with different known inputs)");
  }
  Fit fit;
  fit.theta = qr.solve(b);
  const Eigen::MatrixXd r = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd r_inv = r.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd permutation = qr.colsPermutation();
  fit.covariance = permutation * (r_inv * r_inv.transpose()) * permutation.transpose();
  fit.covariance = 0.5 * (fit.covariance + fit.covariance.transpose());
  return fit;
}

/// The last output of a fresh estimator over alpha[first, last].
Estimate estimate_position(const std::vector<CalibrationSample>& rows, std::size_t first, std::size_t last,
                           const CalibrationOptions& o, double dt) {
  const OscillatorParameters params{
      .omega0 = o.omega0, .xi = o.xi, .dt = dt, .equilibrium = o.equilibrium, .units = o.signal_units};
  const double sigma = std::isnan(o.sigma) ? arcsec_to_units(1.0, o.signal_units) : o.sigma;
  EstimatorSettings settings;
  Method method = Method::kKalman;
  switch (o.method) {
    case CalibrationMethod::kKalman:
      method = Method::kKalman;
      settings.kalman.sigma = sigma;
      // No pull towards a prior alpha_P: the final estimate is the batch LS of the position.
      settings.kalman.diffuse = true;
      break;
    case CalibrationMethod::kLsq:
      method = Method::kLsq;
      settings.lsq.window = static_cast<int>(last - first + 1);
      settings.lsq.sigma = sigma;
      break;
    case CalibrationMethod::kAdaptive:
      method = Method::kAdaptive;
      settings.adaptive.noise_std = std::isnan(o.sigma) ? 0.0 : o.sigma;
      // The input is constant over a position: every sample of it counts.
      settings.adaptive.memory_whole = true;
      // A position is one level from its first sample, swinging or not: no start to search for, and no
      // swing to wait for (the start-up check would keep a still element in warmup).
      settings.adaptive.startup_check = std::numeric_limits<double>::infinity();
      break;
  }
  const std::unique_ptr<Estimator> estimator = make_estimator(method, params, settings);
  Estimate e;
  for (std::size_t i = first; i <= last; ++i) e = estimator->step(rows[i].alpha);
  return e;
}

}  // namespace

CalibrationResult fit_positions(std::vector<PositionResult> positions, const CalibrationOptions& o) {
  o.validate();
  const int p = o.parameter_count();
  const std::size_t n = positions.size();
  if (n < static_cast<std::size_t>(p) + 1) {
    throw CalibrationError("a calibration needs at least " + std::to_string(p + 1) + " positions for " +
                           std::to_string(p) + " parameters (a goodness-of-fit test needs one more); found " +
                           std::to_string(n));
  }
  for (const auto& pos : positions) {
    if (!std::isfinite(pos.known) || !std::isfinite(pos.alpha_p) || !(pos.alpha_p_std > 0.0) ||
        !std::isfinite(pos.alpha_p_std)) {
      throw CalibrationError(position_name(pos) + ": known input, alpha_P and a positive std are needed");
    }
  }
  CalibrationResult result;
  result.flag_threshold = normal_quantile(1.0 - o.false_alarm / (2.0 * static_cast<double>(n)));
  std::vector<std::size_t> used(n);
  for (std::size_t i = 0; i < n; ++i) used[i] = i;
  Fit fit;
  for (;;) {
    fit = weighted_fit(positions, used, o);
    if (used.size() <= static_cast<std::size_t>(p) + 1) break;  // no redundancy left to judge one more
    double worst = 0.0;
    std::size_t worst_at = 0;
    for (std::size_t r = 0; r < used.size(); ++r) {
      const PositionResult& pos = positions[used[r]];
      const Eigen::RowVectorXd x = regressors(pos.known, o);
      const double s2 = pos.alpha_p_std * pos.alpha_p_std;
      const double leverage = (x * fit.covariance * x.transpose())(0, 0) / s2;
      const double w = (pos.alpha_p - (x * fit.theta)(0)) / std::sqrt(s2 * std::max(1.0 - leverage, 1e-300));
      if (std::abs(w) > worst) {
        worst = std::abs(w);
        worst_at = r;
      }
    }
    if (worst <= result.flag_threshold) break;
    positions[used[worst_at]].flagged = true;
    used.erase(used.begin() + static_cast<std::ptrdiff_t>(worst_at));
  }
  result.chi2 = 0.0;
  for (auto& pos : positions) {
    const Eigen::RowVectorXd x = regressors(pos.known, o);
    const double s2 = pos.alpha_p_std * pos.alpha_p_std;
    const double fitted_var = (x * fit.covariance * x.transpose())(0, 0);
    pos.fitted = (x * fit.theta)(0);
    pos.residual = pos.alpha_p - pos.fitted;
    if (pos.flagged) {
      pos.normalised_residual =
          pos.residual / std::sqrt(s2 + fitted_var);  // a prediction: independent errors
    } else {
      pos.normalised_residual = pos.residual / std::sqrt(s2 * std::max(1.0 - fitted_var / s2, 1e-300));
      result.chi2 += pos.residual * pos.residual / s2;
    }
  }
  result.dof = static_cast<int>(used.size()) - p;
  result.chi2_threshold = chi_square_quantile(1.0 - o.false_alarm, result.dof);
  result.p_value = boost::math::cdf(
      boost::math::complement(boost::math::chi_squared_distribution<double>(result.dof), result.chi2));
  result.positions = std::move(positions);
  result.status = result.flagged_count() > 0 ? "positions_flagged"
      : result.chi2 > result.chi2_threshold  ? "fit_rejected"
                                             : "ok";
  AccelerationModel& m = result.model;
  m.kind = o.model;
  m.units = o.units;
  m.signal_units = o.signal_units;
  m.g = o.g;
  m.bias = fit.theta(0);
  m.scale_factor = fit.theta(1);
  m.k2 = o.second_order ? fit.theta(2) : 0.0;
  m.covariance.setZero();
  m.covariance.topLeftCorner(p, p) = fit.covariance;
  return result;
}

CalibrationResult calibrate(const std::vector<CalibrationSample>& rows, const CalibrationOptions& o) {
  o.validate();
  if (rows.size() < 2)
    throw CalibrationError("a calibration record needs data rows (found " + std::to_string(rows.size()) +
                           ")");
  auto line_of = [&](std::size_t i) { return rows[i].line != 0 ? rows[i].line : i + 1; };
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!std::isfinite(rows[i].t))
      throw CalibrationError("line " + std::to_string(line_of(i)) + ": time is not a finite number");
    if (!std::isfinite(rows[i].known)) {
      throw CalibrationError("line " + std::to_string(line_of(i)) +
                             ": the known input is missing or not finite");
    }
    if (i > 0 && !(rows[i].t > rows[i - 1].t)) {
      throw CalibrationError("line " + std::to_string(line_of(i)) + ": time does not increase");
    }
  }
  const double dt = std::isnan(o.dt) ? rows[1].t - rows[0].t : o.dt;
  // Positions: the known input changes, or the step is not dt (a time jump).
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  std::size_t start = 0;
  for (std::size_t i = 1; i <= rows.size(); ++i) {
    const bool ends = i == rows.size() || rows[i].known != rows[i - 1].known ||
        std::abs(rows[i].t - rows[i - 1].t - dt) > 1e-3 * dt;
    if (ends) {
      spans.emplace_back(start, i - 1);
      start = i;
    }
  }
  const OscillatorParameters params{
      .omega0 = o.omega0, .xi = o.xi, .dt = dt, .equilibrium = o.equilibrium, .units = o.signal_units};
  params.validate();
  const double period = params.period();
  std::vector<PositionResult> positions;
  for (const auto& [first_row, last_row] : spans) {
    PositionResult pos;
    pos.index = positions.size();
    pos.first_line = line_of(first_row);
    pos.last_line = line_of(last_row);
    pos.t_start = rows[first_row].t;
    pos.t_end = rows[last_row].t;
    pos.known = rows[first_row].known;
    std::size_t first = first_row;
    while (first <= last_row && rows[first].t - pos.t_start < o.settle - 1e-9 * dt) ++first;
    const double span = first <= last_row ? rows[last_row].t - rows[first].t + dt : 0.0;
    if (first > last_row || (std::isfinite(period) && span < o.min_periods * period)) {
      std::ostringstream m;
      m.precision(6);
      m << position_name(pos) << ": " << span << " s after the settle time of " << o.settle
        << " s is shorter than min_periods = " << o.min_periods << " damped periods ("
        << o.min_periods * period << " s): the estimator cannot settle";
      throw CalibrationError(m.str());
    }
    pos.samples = last_row - first + 1;
    const Estimate e = estimate_position(rows, first, last_row, o, dt);
    pos.alpha_p = e.alpha_p;
    pos.alpha_p_std = e.alpha_p_std;
    pos.status = e.status;
    const bool settled =
        (e.status == Status::kOk || e.status == Status::kGap || e.status == Status::kOutlier) &&
        std::isfinite(e.alpha_p) && std::isfinite(e.alpha_p_std) && e.alpha_p_std > 0.0;
    if (!settled) {
      throw CalibrationError(position_name(pos) + ": the " + std::string(to_string(o.method)) +
                             " estimator did not settle (last status " + std::string(to_string(e.status)) +
                             "): a longer position, fewer gaps or another --method");
    }
    positions.push_back(pos);
  }
  return fit_positions(std::move(positions), o);
}

}  // namespace accelid
