#include "accelid/estimate/window_fit/window_fit.hpp"
#include "accelid/estimate/window_fit/window_fit_options_table.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "accelid/estimate/adaptive/adaptive_model.hpp"
#include "accelid/estimate/lsq/lsq_analysis.hpp"

namespace accelid {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kParameters = 5;
constexpr int kResidualColumn = 5;
// The fewest samples in a window: a few periods' worth of rows per parameter is far more, but below this
// even the three-parameter fit has too few degrees of freedom for a scale.
constexpr int kMinimumWindow = 16;
// Finite samples a window needs for a fit: five parameters and a residual degree of freedom for the scale.
constexpr long kMinimumUsed = kParameters + 3;
// Sine of the angle between a column and the span of the earlier ones below which it counts as dependent
// (RowQr::kDefaultRankTolerance, the same reasoning).
constexpr double kRankTolerance = 1e-8;
// Identification of w0 and xi (adaptive_fit.cpp, the same criterion and reasons).
constexpr double kMaximumRelativeStd = 0.01;
constexpr double kMaximumDampingStd = 0.1;
// The Newey-West bias factor depends only on the design (Q, R), which changes by O(1/K) per sample: it is
// recomputed every kBiasRefresh samples (5 extra Bartlett passes per quantity), not every sample.
constexpr int kBiasRefresh = 32;
// Floor of that factor: a bandwidth so long that the fit removes nearly all of the Bartlett window's band
// leaves no information on the long-run variance, and the white sandwich is the floor anyway.
constexpr double kMinimumBias = 0.05;
// Windows over which the Newey-West inflation of the white sandwich is averaged (header).
constexpr double kInflationWindows = 8.0;
// Step halvings of the acquisition before it gives up on a direction.
constexpr int kMaximumHalvings = 12;
// Rows of the acquisition's median residual per piece of the bounded step (each an exp, a sin and a cos).
constexpr long kScaleRowsPerPiece = 64;
// Work units of a row of the frequency search's grid, of its start values' fit (an exp, a sin, a cos and a
// row of a QR update) and of the median residual: a unit is a window row of a tracking sweep, and these rows
// cost about 5, 10 and 4 of those (BM_WorstStep/window-fit with the budget). A grid row counts 3: a grid
// point is one piece of up to K rows, which must fit in the smallest budget, 4 (K + 1) units (its steps
// then take 5/3 of the budget's time, still below a tracking step's worst).
constexpr long kSearchRowUnits = 3;
constexpr long kStartRowUnits = 10;
constexpr long kScaleRowUnits = 4;

const OscillatorParameters& validated(const OscillatorParameters& p) {
  p.validate();
  if (p.equilibrium != Equilibrium::kStable) {
    throw std::invalid_argument(
        "equilibrium: window-fit fits a damped sinusoid, which exists only near the stable equilibrium");
  }
  return p;
}
const WindowFitOptions& validated(const WindowFitOptions& o) {
  o.validate();
  return o;
}

int resolve_window(const OscillatorParameters& p, const WindowFitOptions& o) {
  const int k = o.window > 0 ? o.window : lsq_window_from_periods(p, o.window_periods);
  require_parameter(k >= kMinimumWindow, o.window > 0 ? "window" : "window_periods",
                    o.window > 0 ? static_cast<double>(o.window) : o.window_periods,
                    "must give a window of >= 16 samples");
  return k;
}

// E[min(Z^2, c^2)], Z ~ N(0, 1): Huber's Proposal 2 consistency constant (1 for c = inf).
double huber_beta(double c) noexcept {
  if (!std::isfinite(c)) return 1.0;
  const double phi = std::exp(-0.5 * c * c) / std::sqrt(2.0 * std::numbers::pi);
  const double tail = 0.5 * std::erfc(c / std::numbers::sqrt2);  // 1 - Phi(c)
  return (1.0 - 2.0 * tail) - 2.0 * c * phi + 2.0 * c * c * tail;
}

}  // namespace

void WindowFitOptions::validate() const {
  validate_rows<WindowFitOptions>(*this, kWindowFitOptionRows);
  kWindowFitSearchNested.validate(*this);
}

WindowFit::WindowFit(const OscillatorParameters& first_guess, const Options& options)
    : first_guess_(validated(first_guess)),
      options_(validated(options)),
      window_(resolve_window(first_guess_, options_)),
      bandwidth_(1),
      beta_c_(huber_beta(options_.huber_k)),
      searcher_(first_guess_, options_.search, 0),
      // At least a tracking step's 2 iterations + 2 sweeps, so that the replay outruns the samples.
      budget_(options_.sweep_budget == 0
                  ? kUnlimitedWork
                  : static_cast<long>(std::max(options_.sweep_budget, 2 * options_.iterations + 2)) *
                      (window_ + 1)),
      max_lag_(0),
      capacity_(window_),
      search_copy_(static_cast<std::size_t>(window_)),
      columns_(window_, 6),
      weights_(window_, 3),
      prefix_(window_ + 1, 3),
      abs_residuals_(static_cast<std::size_t>(window_)),
      monitor_(ConsistencyOptions{.alarm_rate = options_.alarm_rate,
                                  .window = options_.consistency_window,
                                  .noise_model = options_.noise_model},
               options_.consistency_window > 0 ? options_.consistency_window
                                               : default_consistency_window(first_guess_)) {
  const double period_samples = first_guess_.samples_per_period();
  // The HAC covariance is this method's own allowance for correlated residuals (hac_lag_periods 0: the white
  // sandwich); the noise model acts on the monitor and the std scaling as in every method.
  bandwidth_ =
      std::clamp(static_cast<int>(std::lround(options_.hac_lag_periods * period_samples)), 1, window_);
  monitor_.set_scale_dof(static_cast<double>(window_ - kParameters));
  residual3_.resize(window_);
  // The lag one acquisition and its replay can reach (twice its steps at the budget) and a window of
  // waiting samples; the ring holds the oldest window the copy may still need.
  const long acquisition_steps = budget_ == kUnlimitedWork ? 0 : acquisition_work_bound() / budget_ + 1;
  max_lag_ = 2 * acquisition_steps + window_;
  capacity_ = static_cast<long long>(window_) + max_lag_ + 1;
  ring_.assign(2 * static_cast<std::size_t>(capacity_), kNaN);
  reset();
}

long WindowFit::acquisition_work_bound() const noexcept {
  // The search (its finite count, every trial rate and the two neighbours, the start rows), the median
  // residual's rows and the median, every iteration with every halving, the final pass and covariance.
  const auto job = searcher_.search_begin(std::span<const double>(search_copy_));
  const long k = window_;
  const long rows = static_cast<long>((job.window.size() + job.stride - 1) / job.stride);
  const long search = static_cast<long>(job.window.size()) * (1 + kStartRowUnits) +
      kSearchRowUnits * (static_cast<long>(job.points + 2) * rows + 1) + kStartRowUnits;
  const long iteration = 2 * k + (kMaximumHalvings + 1) * k;
  return search + (kScaleRowUnits + 1) * k + options_.acquisition_iterations * iteration + 4 * k;
}

void WindowFit::reset() noexcept {
  std::fill(ring_.begin(), ring_.end(), kNaN);
  count_ = 0;
  cursor_ = 0;
  step_work_ = max_step_work_ = drops_ = 0;
  row_ = Estimate{};
  phase_ = Phase::kSample;
  next_acquisition_ = 0;
  started_ = false;
  frozen_ = false;
  acquisitions_ = 0;
  theta_ = Theta::Constant(kNaN);
  scale_ = kNaN;
  stds_ = Eigen::Vector3d::Constant(kNaN);
  gram_inverse_.setZero();
  nis_ = kNaN;
  bias_ = {1.0, 1.0, 1.0};
  bias_columns_ = 0;
  since_bias_ = 0;
  inflation_ = {1.0, 1.0, 1.0};
  inflation_count_ = 0;
  monitor_.reset();
}

WindowFit::Theta WindowFit::shifted(const Theta& theta, double by) const noexcept {
  // alpha_ZM(t + by + tau) in the basis at t + by: (C, S) -> e^{-xi by} [[cos, -sin], [sin, cos]] (C, S).
  const double decay = std::exp(-theta(4) * by);
  const double c = std::cos(theta(3) * by);
  const double s = std::sin(theta(3) * by);
  Theta out = theta;
  out(1) = decay * (theta(1) * c - theta(2) * s);
  out(2) = decay * (theta(1) * s + theta(2) * c);
  return out;
}

bool WindowFit::in_range(const Theta& theta) const noexcept {
  return theta.allFinite() && theta(3) > 0.0 && theta(3) < std::numbers::pi / first_guess_.dt &&
      std::abs(theta(4)) < theta(3);
}

WindowFit::Pass WindowFit::build(const double* y, const Theta& theta, double scale, int columns) noexcept {
  Pass out;
  out.columns = columns;
  const double p0 = theta(0), c0 = theta(1), s0 = theta(2), mu = theta(3), xi = theta(4);
  const double dt = first_guess_.dt;
  // One step back in time: b(tau - dt) = e^{xi dt} R(-mu dt) b(tau).
  const double growth = std::exp(xi * dt);
  const double cd = std::cos(mu * dt);
  const double sd = std::sin(mu * dt);
  const double clip = std::isfinite(scale) ? options_.huber_k * scale : kInf;
  double clipped = 0.0, objective = 0.0;
  long used = 0;
  double* col0 = columns_.col(0).data();
  double* col1 = columns_.col(1).data();
  double* col2 = columns_.col(2).data();
  double* col3 = columns_.col(3).data();
  double* col4 = columns_.col(4).data();
  double* col5 = columns_.col(kResidualColumn).data();
  {
    // The basis b_C = e^{-xi tau} sin(mu tau), b_S = e^{-xi tau} cos(mu tau) into columns 1, 2 by two
    // interleaved rotation recurrences (rows K-1, K-3, ... and K-2, K-4, ...), each stepping 2 dt back:
    // independent chains, so the loop is not bound by one multiply-add chain's latency. The growth is not
    // folded into the rotation: that product carries the last-bit differences of the platforms' exp, sin and
    // cos into every value, and the ARM builds' rows would leave the 1e-12 agreement (scripts/cross-test).
    const double growth2 = growth * growth;
    const double cd2 = cd * cd - sd * sd;
    const double sd2 = 2.0 * sd * cd;
    double a_c = 0.0, a_s = 1.0;  // tau = 0
    double b_c = -growth * sd, b_s = growth * cd;  // tau = -dt
    int j = window_ - 1;
    for (; j >= 1; j -= 2) {
      col1[j] = a_c;
      col2[j] = a_s;
      col1[j - 1] = b_c;
      col2[j - 1] = b_s;
      const double next_ac = growth2 * (a_c * cd2 - a_s * sd2);
      const double next_as = growth2 * (a_s * cd2 + a_c * sd2);
      const double next_bc = growth2 * (b_c * cd2 - b_s * sd2);
      const double next_bs = growth2 * (b_s * cd2 + b_c * sd2);
      a_c = next_ac;
      a_s = next_as;
      b_c = next_bc;
      b_s = next_bs;
    }
    if (j == 0) {
      col1[0] = a_c;
      col2[0] = a_s;
    }
  }
  for (int j = window_ - 1; j >= 0; --j) {
    const double tau = -static_cast<double>(window_ - 1 - j) * dt;
    const double value = y[j];
    const double b_c = col1[j];
    const double b_s = col2[j];
    if (std::isfinite(value)) {
      const double r = value - (p0 + c0 * b_c + s0 * b_s);
      const double a = std::abs(r);
      double sw = 1.0;
      if (a <= clip) {
        clipped += r * r;
        objective += 0.5 * r * r;
      } else {
        clipped += clip * clip;
        objective += clip * (a - 0.5 * clip);
        sw = std::sqrt(clip / a);
      }
      col0[j] = sw;
      col1[j] = sw * b_c;
      col2[j] = sw * b_s;
      const double sw_tau = sw * tau;
      col3[j] = sw_tau * (c0 * b_s - s0 * b_c);
      col4[j] = -sw_tau * (c0 * b_c + s0 * b_s);
      col5[j] = sw * r;
      ++used;
    } else {
      col0[j] = col1[j] = col2[j] = col3[j] = col4[j] = col5[j] = 0.0;
    }
  }
  out.clipped_ssq = clipped;
  out.objective = objective;
  out.used = used;
  return out;
}

void WindowFit::orthogonalise(Pass& out) noexcept {
  if (out.used < kMinimumUsed || !std::isfinite(out.objective)) return;
  // Modified Gram-Schmidt on the columns in order, then the residual column. The columns' norms before
  // orthogonalisation are the scale of the rank test.
  const int columns = out.columns;
  std::array<double, kParameters> norms{};
  for (int i = 0; i < columns; ++i) norms[static_cast<std::size_t>(i)] = columns_.col(i).norm();
  out.rank = 0;
  for (int i = 0; i < columns; ++i) {
    const double norm = columns_.col(i).norm();
    if (!(norm > kRankTolerance * norms[static_cast<std::size_t>(i)])) break;
    columns_.col(i) *= 1.0 / norm;
    out.r(i, i) = norm;
    if (columns == kParameters) {
      // The later columns and the residual column are contiguous: their projections on q_i in one
      // matrix-vector product, and their update in one rank-one update (one pass over each, q_i read once).
      const int later = kResidualColumn - i;
      auto rest = columns_.middleCols(i + 1, later);
      Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, 6> proj(later);
      proj.noalias() = columns_.col(i).transpose() * rest;
      out.r.block(i, i + 1, 1, later) = proj;
      rest.noalias() -= columns_.col(i) * proj;
      out.rank = i + 1;
      continue;
    }
    for (int k = i + 1; k < columns; ++k) {
      const double proj = columns_.col(i).dot(columns_.col(k));
      out.r(i, k) = proj;
      columns_.col(k) -= proj * columns_.col(i);
    }
    const double proj = columns_.col(i).dot(columns_.col(kResidualColumn));
    out.r(i, kResidualColumn) = proj;
    columns_.col(kResidualColumn) -= proj * columns_.col(i);
    out.rank = i + 1;
  }
  out.ok = out.rank == columns;
  if (out.ok) out.step = solve(out, columns);
}

WindowFit::Theta WindowFit::solve(const Pass& p, int columns) noexcept {
  Theta x = Theta::Zero();
  x.head(columns) = p.r.col(kResidualColumn).head(columns);
  p.r.topLeftCorner(columns, columns).triangularView<Eigen::Upper>().solveInPlace(x.head(columns));
  return x;
}

void WindowFit::update_scale(const Pass& p) noexcept {
  const double dof = static_cast<double>(p.used - p.columns);
  if (dof > 0.0) scale_ = std::sqrt(p.clipped_ssq / (dof * beta_c_));
}

Eigen::Matrix<double, 5, 5> WindowFit::upper_inverse(const Pass& p, int columns) noexcept {
  Eigen::Matrix<double, 5, 5> inv = Eigen::Matrix<double, 5, 5>::Identity();
  p.r.topLeftCorner(columns, columns)
      .triangularView<Eigen::Upper>()
      .solveInPlace(inv.topLeftCorner(columns, columns));
  if (columns < kParameters) {
    inv.bottomRows(kParameters - columns).setZero();
    inv.rightCols(kParameters - columns).setZero();
  }
  return inv;
}

namespace {

// (1/B) sum_i H_i^2 for N series g_q = a_q .* b_q at once, H_i the sum of g over [i, i + B) within the window:
// the Bartlett-weighted sum_l (1 - |l|/B) sum_j g_j g_{j+l}. prefix_q(n) = sum_{j<n} g_j, built as four
// interleaved partial prefixes (independent chains), then offset. The series share the loops but not their
// sums, so each result is what a pass of its own gives, with N times the independent chains.
template <int N>
void bartlett_sums(int k, int width, const std::array<const double*, N>& a,
                   const std::array<const double*, N>& b, const std::array<double*, N>& prefix,
                   std::array<double, N>& out) noexcept {
  const int quarter = k / 4;
  std::array<double, N> s0{}, s1{}, s2{}, s3{};
  for (int q = 0; q < N; ++q) prefix[q][0] = 0.0;
  for (int j = 0; j < quarter; ++j) {
    for (int q = 0; q < N; ++q) {
      const double* x = a[q];
      const double* y = b[q];
      double* p = prefix[q];
      s0[q] += x[j] * y[j];
      s1[q] += x[j + quarter] * y[j + quarter];
      s2[q] += x[j + 2 * quarter] * y[j + 2 * quarter];
      s3[q] += x[j + 3 * quarter] * y[j + 3 * quarter];
      p[j + 1] = s0[q];
      p[j + 1 + quarter] = s1[q];
      p[j + 1 + 2 * quarter] = s2[q];
      p[j + 1 + 3 * quarter] = s3[q];
    }
  }
  for (int q = 0; q < N; ++q) {
    const double* x = a[q];
    const double* y = b[q];
    double* p = prefix[q];
    for (int j = 4 * quarter; j < k; ++j) {
      s3[q] += x[j] * y[j];
      p[j + 1] = s3[q];
    }
    const double o1 = p[quarter], o2 = o1 + p[2 * quarter], o3 = o2 + p[3 * quarter];
    for (int j = quarter + 1; j <= 2 * quarter; ++j) p[j] += o1;
    for (int j = 2 * quarter + 1; j <= 3 * quarter; ++j) p[j] += o2;
    for (int j = 3 * quarter + 1; j <= k; ++j) p[j] += o3;
  }
  std::array<double, N> blocks{};
  // Blocks starting before the window ([i, i + B) with i < 0: p[i + B] - p[0]), inside it, and running past
  // its end (p[K] - p[i]).
  for (int n = 1; n < width; ++n) {
    for (int q = 0; q < N; ++q) blocks[q] += prefix[q][n] * prefix[q][n];
  }
  for (int i = 0; i + width <= k; ++i) {
    for (int q = 0; q < N; ++q) {
      const double block = prefix[q][i + width] - prefix[q][i];
      blocks[q] += block * block;
    }
  }
  for (int i = std::max(k - width + 1, 0); i < k; ++i) {
    for (int q = 0; q < N; ++q) {
      const double block = prefix[q][k] - prefix[q][i];
      blocks[q] += block * block;
    }
  }
  for (int q = 0; q < N; ++q) out[q] = blocks[q] / static_cast<double>(width);
}

}  // namespace

template <int N>
void WindowFit::long_run_variances(int columns, const double* residual, double used, bool refresh) noexcept {
  std::array<const double*, N> weights, res;
  std::array<double*, N> prefix;
  for (int q = 0; q < N; ++q) {
    weights[q] = weights_.col(q).data();  // L: the quantity's weights of the (weighted) samples
    res[q] = residual;
    prefix[q] = prefix_.col(q).data();
  }
  std::array<double, N> white{};
  for (int j = 0; j < window_; ++j) {
    for (int q = 0; q < N; ++q) {
      const double h = weights[q][j] * residual[j];  // the influence series h_j = L_j e_j
      white[q] += h * h;
    }
  }
  for (int q = 0; q < N; ++q) {
    white[q] *= used / std::max(used - columns, 1.0);
    if (bandwidth_ <= 1) stds_(q) = std::sqrt(white[q]);
  }
  if (bandwidth_ <= 1) return;
  std::array<double, N> sums;
  if (refresh) {
    // E[V_NW] / truth for noise whose spectrum is flat over the fitted band: tr(D K_B D M) / tr(D^2),
    // D = diag(L), M = I - Q Q^T, K_B the Bartlett weights; = 1 - sum_c (L .* q_c)^T K_B (L .* q_c) / |L|^2.
    std::array<double, N> removed{};
    for (int c = 0; c < columns; ++c) {
      std::array<const double*, N> column;
      column.fill(columns_.col(c).data());
      bartlett_sums<N>(window_, bandwidth_, weights, column, prefix, sums);
      for (int q = 0; q < N; ++q) removed[q] += sums[q];
    }
    for (int q = 0; q < N; ++q) {
      bias_[static_cast<std::size_t>(q)] =
          std::max(1.0 - removed[q] / weights_.col(q).squaredNorm(), kMinimumBias);
    }
  }
  bartlett_sums<N>(window_, bandwidth_, weights, res, prefix, sums);
  // The inflation V_NW / V_0 is a property of the noise's correlation, which one window measures with only a
  // few degrees of freedom: it is averaged over the last kInflationWindows windows (exponentially).
  const double memory = std::min(static_cast<double>(inflation_count_), kInflationWindows * window_);
  for (int q = 0; q < N; ++q) {
    const double newey_west = sums[q] / bias_[static_cast<std::size_t>(q)];
    double& inflation = inflation_[static_cast<std::size_t>(q)];
    const double ratio = white[q] > 0.0 ? newey_west / white[q] : 1.0;
    inflation += (ratio - inflation) / memory;
    stds_(q) = std::sqrt(white[q] * std::max(1.0, inflation));
  }
}

void WindowFit::covariance(const Pass& p, const Theta& theta, bool five,
                           const Eigen::Ref<const Eigen::VectorXd>& residual) noexcept {
  const int columns = five ? kParameters : 3;
  const bool refresh = columns != bias_columns_ || since_bias_ >= kBiasRefresh;
  since_bias_ = refresh ? 1 : since_bias_ + 1;
  bias_columns_ = columns;
  const Eigen::Matrix<double, 5, 5> inv = upper_inverse(p, columns);
  gram_inverse_ = inv * inv.transpose();
  // Rows of R^{-1}: the weights of Q's columns in each quantity (w0 by the delta method); absent columns 0.
  Eigen::Matrix<double, 5, 3> m = Eigen::Matrix<double, 5, 3>::Zero();
  m.col(0) = inv.row(0).transpose();
  if (five) {
    const double mu = theta(3), xi = theta(4);
    const double w0 = std::hypot(mu, xi);
    m.col(1) = (mu * inv.row(3) + xi * inv.row(4)).transpose() / w0;
    m.col(2) = inv.row(4).transpose();
  }
  // L = Q m, each row's sum over Q's columns in their order (vectorised over the rows; the columns beyond
  // `columns` are finite and weigh 0).
  for (int quantity = 0; quantity < 3; ++quantity) {
    weights_.col(quantity) = m(0, quantity) * columns_.col(0) + m(1, quantity) * columns_.col(1) +
        m(2, quantity) * columns_.col(2) + m(3, quantity) * columns_.col(3) +
        m(4, quantity) * columns_.col(4);
  }
  const double used = static_cast<double>(p.used);
  ++inflation_count_;
  // alpha_P's std, and w0's and xi's when they are fitted (else they keep their last values).
  if (five) {
    long_run_variances<3>(columns, residual.data(), used, refresh);
  } else {
    long_run_variances<1>(columns, residual.data(), used, refresh);
  }
}

bool WindowFit::identified(const Pass& p, const Theta& theta) const noexcept {
  if (p.rank < kParameters) return false;
  Eigen::Matrix<double, 5, 5> inv = Eigen::Matrix<double, 5, 5>::Identity();
  p.r.topLeftCorner(kParameters, kParameters).triangularView<Eigen::Upper>().solveInPlace(inv);
  const Eigen::Matrix<double, 5, 5> g = inv * inv.transpose();
  const double s2 = scale_ * scale_;
  const double mu = theta(3), xi = theta(4);
  const double w0 = std::hypot(mu, xi);
  const double var_w0 = s2 * (mu * mu * g(3, 3) + 2.0 * mu * xi * g(3, 4) + xi * xi * g(4, 4)) / (w0 * w0);
  const double var_xi = s2 * g(4, 4);
  return std::sqrt(var_w0) < kMaximumRelativeStd * w0 && std::sqrt(var_xi) < kMaximumDampingStd * w0;
}

double WindowFit::prediction_factor(const Theta& theta) const noexcept {
  // h of the model at tau = dt in the frame of `theta`'s window.
  const double dt = first_guess_.dt;
  const double envelope = std::exp(-theta(4) * dt);
  const double b_c = envelope * std::sin(theta(3) * dt);
  const double b_s = envelope * std::cos(theta(3) * dt);
  Theta h;
  h << 1.0, b_c, b_s, dt * (theta(1) * b_s - theta(2) * b_c), -dt * (theta(1) * b_c + theta(2) * b_s);
  // The prediction's own variance, with the correlation inflation of the std (alpha_P's, which dominates).
  return 1.0 + h.dot(gram_inverse_ * h) * std::max(1.0, inflation_[0]);
}

Estimate WindowFit::estimate(Status status) const noexcept {
  Estimate e;
  e.status = status;
  e.alpha_p = theta_(0);
  e.alpha_c = theta_(1);
  e.alpha_s = theta_(2);
  e.alpha_p_std = stds_(0);
  e.nis = nis_;
  e.omega0 = std::hypot(theta_(3), theta_(4));
  e.omega0_std = stds_(1);
  e.xi = theta_(4);
  e.xi_std = stds_(2);
  return e;
}

Estimate WindowFit::step(double alpha) noexcept {
  const double value = std::isfinite(alpha) ? alpha : kNaN;
  const auto slot = static_cast<std::size_t>(count_ % capacity_);
  ring_[slot] = value;
  ring_[slot + static_cast<std::size_t>(capacity_)] = value;
  ++count_;
  if (count_ - cursor_ > max_lag_) {
    // The backlog would outlive the ring: the copy drops it and acquires on the newest window.
    ++drops_;
    phase_ = Phase::kSample;
    started_ = false;
    cursor_ = count_ - 1;
    next_acquisition_ = count_;
  }
  long left = budget_;
  long work = 0;
  while (cursor_ < count_) {
    const long cost = next_cost();
    if (cost > left) break;
    run_piece();
    left -= cost;
    work += cost;
  }
  step_work_ = work;
  max_step_work_ = std::max(max_step_work_, work);
  if (cursor_ < count_) {
    Estimate e;
    e.status = Status::kWarmup;
    return e;
  }
  return row_;
}

void WindowFit::finish_sample(const Estimate& row) noexcept {
  row_ = row;
  ++cursor_;
  phase_ = Phase::kSample;
}

void WindowFit::finish_sample(Status status) noexcept {
  Estimate e;
  e.status = status;
  finish_sample(e);
}

long WindowFit::next_cost() const noexcept {
  const long k = window_;
  switch (phase_) {
    case Phase::kSample: return 1;
    case Phase::kSearch:
      switch (search_job_.phase) {
        case AdaptiveFitter::SearchJob::Phase::kCount: return static_cast<long>(search_job_.window.size());
        case AdaptiveFitter::SearchJob::Phase::kGrid:
        case AdaptiveFitter::SearchJob::Phase::kBelow:
        case AdaptiveFitter::SearchJob::Phase::kAbove:
          return kSearchRowUnits *
              static_cast<long>((search_job_.window.size() + search_job_.stride - 1) / search_job_.stride);
        case AdaptiveFitter::SearchJob::Phase::kStartRows: return kStartRowUnits;
        default: return kSearchRowUnits;
      }
    case Phase::kScaleRows: return kScaleRowUnits * std::min<long>(kScaleRowsPerPiece, k - rows_done_);
    case Phase::kMedian: return k;
    case Phase::kTrial: return in_range(trial_) ? k : 1;
    case Phase::kFinalCovariance:
    case Phase::kTrackCovariance: {
      const int columns = phase_ == Phase::kFinalCovariance || (pass_.ok && !frozen_) ? kParameters : 3;
      const bool refresh = columns != bias_columns_ || since_bias_ >= kBiasRefresh;
      return refresh && bandwidth_ > 1 ? 2 * k : k;
    }
    default: return k;
  }
}

void WindowFit::run_piece() noexcept {
  const double dt = first_guess_.dt;
  const long long vcount = cursor_ + 1;  // the copy's count once it has this sample
  switch (phase_) {
    case Phase::kSample: {
      const double value = ring_[static_cast<std::size_t>(cursor_ % capacity_)];
      gap_ = !std::isfinite(value);
      nis_ = kNaN;
      if (vcount < window_) return finish_sample(Status::kWarmup);
      if (!started_) {
        if (vcount < next_acquisition_) return finish_sample(Status::kRankDeficient);
        // A failed acquisition is retried an eighth of a window later, which bounds its cost per sample.
        next_acquisition_ = vcount + std::max(1, window_ / 8);
        frozen_ = false;
        ++acquisitions_;
        const double* y = window_at(vcount);
        std::copy(y, y + window_, search_copy_.begin());
        search_job_ = searcher_.search_begin(std::span<const double>(search_copy_));
        phase_ = Phase::kSearch;
        return;
      }
      // The previous fit carried to this sample, and the new sample's prediction error.
      const double factor = prediction_factor(theta_);
      job_theta_ = shifted(theta_, dt);
      status_ = gap_ ? Status::kGap : Status::kOk;
      if (!gap_) {
        const double error = value - (job_theta_(0) + job_theta_(2));
        nis_ = error * error / (scale_ * scale_ * factor);
        if (!(std::sqrt(nis_) <= options_.outlier_gate)) status_ = Status::kOutlier;
      }
      iteration_ = 0;
      phase_ = Phase::kTrackBuild;
      return;
    }
    case Phase::kSearch: {
      searcher_.search_step(search_job_);
      if (search_job_.phase != AdaptiveFitter::SearchJob::Phase::kDone) return;
      const adaptive::State x = search_job_.start;
      if (!x.allFinite()) return finish_sample(Status::kRankDeficient);
      const double per_unit = radians_per_unit(first_guess_.units);
      const double xi = x(adaptive::kXi);
      const double mu = std::sqrt(std::max(x(adaptive::kOmega0) * x(adaptive::kOmega0) - xi * xi, 1e-12));
      const double a0 = x(adaptive::kAngle) / per_unit;
      const double a0_dot = x(adaptive::kRate) / per_unit;
      Theta start;
      start << x(adaptive::kOffset) / per_unit, (a0_dot + xi * a0) / mu, a0, mu, xi;
      job_theta_ = shifted(start, static_cast<double>(window_ - 1) * dt);
      if (!in_range(job_theta_)) return finish_sample(Status::kRankDeficient);
      rows_done_ = 0;
      rows_used_ = 0;
      phase_ = Phase::kScaleRows;
      return;
    }
    case Phase::kScaleRows: {
      // Scale from the median absolute residual at the start values.
      const double* y = window_at(vcount);
      const Theta& start = job_theta_;
      const long end = std::min<long>(rows_done_ + kScaleRowsPerPiece, window_);
      for (long j = rows_done_; j < end; ++j) {
        if (!std::isfinite(y[j])) continue;
        const double tau = -static_cast<double>(window_ - 1 - j) * dt;
        const double envelope = std::exp(-start(4) * tau);
        const double model =
            start(0) + envelope * (start(1) * std::sin(start(3) * tau) + start(2) * std::cos(start(3) * tau));
        abs_residuals_[static_cast<std::size_t>(rows_used_++)] = std::abs(y[j] - model);
      }
      rows_done_ = end;
      if (rows_done_ == window_) phase_ = Phase::kMedian;
      return;
    }
    case Phase::kMedian: {
      const long n = rows_used_;
      if (n < kMinimumUsed) return finish_sample(Status::kRankDeficient);
      const auto middle = abs_residuals_.begin() + n / 2;
      std::nth_element(abs_residuals_.begin(), middle, abs_residuals_.begin() + n);
      scale_ = adaptive::kMadToStd * *middle;
      if (!(scale_ > 0.0)) scale_ = kInf;  // noise-free data: no clipping until the scale is estimated
      // The acquisition's Gauss-Newton iterations with step halving, in pieces.
      job_scale_ = scale_;
      iteration_ = 0;
      phase_ = options_.acquisition_iterations > 0 ? Phase::kIterateBuild : Phase::kFinalBuild;
      return;
    }
    case Phase::kIterateBuild:
      pass_ = build(window_at(vcount), job_theta_, job_scale_, kParameters);
      phase_ = Phase::kIterateOrthogonalise;
      return;
    case Phase::kIterateOrthogonalise: {
      orthogonalise(pass_);
      if (!pass_.ok) {
        phase_ = Phase::kFinalBuild;
        break;
      }
      const double dof = static_cast<double>(pass_.used - kParameters);
      next_scale_ = std::sqrt(pass_.clipped_ssq / (dof * beta_c_));
      lambda_ = 1.0;
      trial_ = job_theta_ + pass_.step;
      halving_ = 0;
      phase_ = Phase::kTrial;
      return;
    }
    case Phase::kTrial: {
      bool accepted = false;
      if (in_range(trial_)) {
        const Pass q = build(window_at(vcount), trial_, job_scale_, 0);
        accepted = q.used >= kMinimumUsed && q.objective <= pass_.objective * (1.0 + 1e-12);
      }
      if (!accepted) {
        lambda_ *= 0.5;
        trial_ = job_theta_ + lambda_ * pass_.step;
        if (++halving_ <= kMaximumHalvings) return;
        phase_ = Phase::kFinalBuild;
        break;
      }
      const double change = (trial_ - job_theta_).cwiseAbs().maxCoeff();
      job_theta_ = trial_;
      job_scale_ = next_scale_;
      const bool converged = change <= 1e-12 * (job_theta_.cwiseAbs().maxCoeff() + 1e-300);
      phase_ = !converged && ++iteration_ < options_.acquisition_iterations ? Phase::kIterateBuild
                                                                            : Phase::kFinalBuild;
      break;
    }
    case Phase::kFinalBuild:
      pass_ = build(window_at(vcount), theta_, scale_, kParameters);
      phase_ = Phase::kFinalOrthogonalise;
      return;
    case Phase::kFinalOrthogonalise:
      orthogonalise(pass_);
      if (!pass_.ok || !identified(pass_, theta_)) return finish_sample(Status::kRankDeficient);
      phase_ = Phase::kFinalCovariance;
      return;
    case Phase::kFinalCovariance:
      covariance(pass_, theta_, true, columns_.col(kResidualColumn));
      started_ = true;
      monitor_.reset();
      return finish_sample(estimate(gap_ ? Status::kGap : Status::kOk));
    case Phase::kTrackBuild:
      pass_ = build(window_at(vcount), job_theta_, scale_, kParameters);
      phase_ = Phase::kTrackOrthogonalise;
      return;
    case Phase::kTrackOrthogonalise: {
      orthogonalise(pass_);
      const Pass& p = pass_;
      if (p.rank < 3) {
        theta_ = job_theta_;
        return finish_sample(estimate(Status::kRankDeficient));
      }
      const bool five = p.ok && identified(p, job_theta_);
      Theta next = job_theta_;
      if (five) {
        next += p.step;
      } else {
        // Three-parameter fit at the last identified mu, xi: the leading block of the same factorisation.
        next.head(3) += solve(p, 3).head(3);
      }
      if (!in_range(next)) {
        theta_ = job_theta_;
        started_ = false;
        next_acquisition_ = vcount + 1;
        return finish_sample(estimate(Status::kNumericalFailure));
      }
      update_scale(p);
      job_theta_ = next;
      frozen_ = !five;
      phase_ = ++iteration_ == options_.iterations ? Phase::kTrackCovariance : Phase::kTrackBuild;
      return;
    }
    case Phase::kTrackCovariance: {
      if (!frozen_) {
        covariance(pass_, job_theta_, true, columns_.col(kResidualColumn));
      } else {
        // The three-parameter residual: the final column plus its parts along q_3, q_4 of the five.
        residual3_ = columns_.col(kResidualColumn);
        for (int i = 3; i < pass_.rank; ++i) residual3_ += pass_.r(i, kResidualColumn) * columns_.col(i);
        covariance(pass_, job_theta_, false, residual3_);
      }
      theta_ = job_theta_;
      Status status = status_;
      if (status == Status::kOk && std::isfinite(nis_)) {
        monitor_.push(nis_);
        status = monitor_.apply(status);
      }
      return finish_sample(estimate(status));
    }
  }
  // The acquisition's iterations are over: commit their fit and scale, and check them.
  if (phase_ == Phase::kFinalBuild) {
    theta_ = job_theta_;
    scale_ = job_scale_;
    if (!(in_range(theta_) && std::isfinite(scale_) && scale_ > 0.0)) finish_sample(Status::kRankDeficient);
  }
}

void WindowFit::extra_outputs(double t, const Estimate& /*estimate*/, std::span<double> out) const noexcept {
  assert(out.size() == 1 && "WindowFit::extra_outputs: one output (t_ref)");
  out[0] = t - 0.5 * static_cast<double>(window_ - 1) * first_guess_.dt;
}

}  // namespace accelid
