#include "accelid/estimate/lsq/window_noise_variance.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include <Eigen/QR>

namespace accelid {

double WindowNoiseVariance::cross_form(const Eigen::Ref<const Eigen::VectorXd>& p,
                                       const Eigen::Ref<const Eigen::VectorXd>& q, double phi, int k,
                                       std::vector<double>& work) {
  assert(p.size() == q.size() && phi >= 0.0 && phi < 1.0 && k >= 0);
  const int n = static_cast<int>(p.size());
  if (n == 0) return 0.0;
  if (work.size() < 2 * static_cast<std::size_t>(n)) work.resize(2 * static_cast<std::size_t>(n));
  // conv(m) = sum_i p_i phi^|m - i| = forward(m) + backward(m): forward(m) = sum_{i <= m} p_i phi^{m - i},
  // backward(m) = sum_{i > m} p_i phi^{i - m}; both first-order recursions (no power of phi overflows).
  double* const forward = work.data();
  double* const backward = work.data() + n;
  forward[0] = p(0);
  for (int m = 1; m < n; ++m) forward[m] = phi * forward[m - 1] + p(m);
  backward[n - 1] = 0.0;
  for (int m = n - 2; m >= 0; --m) backward[m] = phi * (backward[m + 1] + p(m + 1));
  // sum_j q_j conv(j + k); past the end conv(m) = forward(n - 1) phi^{m - n + 1}.
  double s = 0.0;
  const int inside = std::max(0, n - k);
  for (int j = 0; j < inside; ++j) s += q(j) * (forward[j + k] + backward[j + k]);
  double tail = inside < n ? forward[n - 1] * std::pow(phi, static_cast<double>(inside + k - n + 1)) : 0.0;
  for (int j = inside; j < n; ++j) {
    s += q(j) * tail;
    tail *= phi;
  }
  return s;
}

namespace {

// out = T(phi) p: out(m) = sum_i p_i phi^|m - i|, by the forward and backward recursions of cross_form().
void apply_kernel(const Eigen::Ref<const Eigen::VectorXd>& p, double phi, Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index n = p.size();
  Eigen::VectorXd backward(n);
  out(0) = p(0);
  for (Eigen::Index m = 1; m < n; ++m) out(m) = phi * out(m - 1) + p(m);
  backward(n - 1) = 0.0;
  for (Eigen::Index m = n - 2; m >= 0; --m) backward(m) = phi * (backward(m + 1) + p(m + 1));
  out += backward;
}

// sum_i p_i q_{i+k}.
double shifted_dot(const Eigen::Ref<const Eigen::VectorXd>& p, const Eigen::Ref<const Eigen::VectorXd>& q,
                   int k) {
  const Eigen::Index n = p.size() - k;
  return n > 0 ? p.head(n).dot(q.tail(n)) : 0.0;
}

// The last grid point whose correlation time is at most half of `longest_lag`.
int max_grid_index(int longest_lag) noexcept {
  const double log_min = std::log(WindowNoiseVariance::kGridMin);
  const double step =
      (std::log(WindowNoiseVariance::kGridMax) - log_min) / (WindowNoiseVariance::kGridSize - 1);
  const int g = static_cast<int>(std::floor((std::log(0.5 * longest_lag) - log_min) / step));
  return std::clamp(g, 0, WindowNoiseVariance::kGridSize - 1);
}

}  // namespace

double WindowNoiseVariance::residual_lagged_sum(const Eigen::MatrixXd& u, const Eigen::MatrixXd& w,
                                                double phi, int k) {
  // tr(J_k^T (T - P T - T P + P T P)), P = U U^T, W = T U, G = U^T W.
  const Eigen::Index n = u.rows();
  if (k >= n) return 0.0;
  double s = static_cast<double>(n - k) * (k == 0 ? 1.0 : std::pow(phi, static_cast<double>(k)));
  const Eigen::Matrix3d g = u.transpose() * w;
  for (int c = 0; c < 3; ++c) {
    s -= shifted_dot(u.col(c), w.col(c), k) + shifted_dot(w.col(c), u.col(c), k);
    for (int d = 0; d < 3; ++d) s += g(c, d) * shifted_dot(u.col(c), u.col(d), k);
  }
  return s;
}

WindowNoiseVariance::WindowNoiseVariance(const Eigen::Ref<const Eigen::VectorXd>& weights,
                                         const Eigen::Ref<const Eigen::VectorXd>& predictor,
                                         const Eigen::MatrixXd& design, const std::vector<int>& lags)
    : lags_(lags), design_(design) {
  assert(weights.size() == predictor.size() && weights.size() >= 1 && design.rows() == weights.size() &&
         design.cols() == 3);
  const Eigen::Index window = weights.size();
  const double l2 = weights.squaredNorm();
  if (!(l2 > 0.0) || !std::isfinite(l2) || lags_.empty() || !design.allFinite()) {
    lags_.clear();
    return;  // off
  }
  // The error filter v = (-g, 1) over the K + 1 samples one prediction error reads, oldest first.
  Eigen::VectorXd v(window + 1);
  v.head(window) = -predictor;
  v(window) = 1.0;
  const double gain = v.squaredNorm();  // 1 + ||g||^2
  const std::size_t rows = 1 + lags_.size();
  std::vector<double> work;
  alpha_.resize(rows);
  alpha_[0] = 1.0;
  for (std::size_t j = 0; j < lags_.size(); ++j) alpha_[j + 1] = shifted_dot(v, v, lags_[j]) / gain;
  // The window's projection: U orthonormal with P = U U^T (a silent, all-zero column of H drops out).
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(design);
  Eigen::MatrixXd u = qr.householderQ() * Eigen::MatrixXd::Identity(window, 3);
  const Eigen::Vector3d diagonal = qr.matrixQR().topLeftCorner<3, 3>().diagonal().cwiseAbs();
  for (int c = 0; c < 3; ++c) {
    if (!(diagonal(c) > 1e-12 * diagonal.maxCoeff())) u.col(c).setZero();
  }
  const double kd = static_cast<double>(window);
  residual_alpha_.resize(rows);
  residual_alpha_[0] = residual_lagged_sum(u, u, 0.0, 0) / kd;
  for (std::size_t j = 0; j < lags_.size(); ++j)
    residual_alpha_[j + 1] = residual_lagged_sum(u, u, 0.0, lags_[j]) / kd;
  phi_.resize(kGridSize);
  q_.resize(kGridSize);
  beta_.resize(kGridSize * rows);
  residual_beta_.resize(kGridSize * rows);
  Eigen::MatrixXd w(window, 3);
  const double log_min = std::log(kGridMin);
  const double step = (std::log(kGridMax) - log_min) / (kGridSize - 1);
  for (int g = 0; g < kGridSize; ++g) {
    const double phi = 1.0 - 1.0 / std::exp(log_min + step * g);
    phi_[static_cast<std::size_t>(g)] = phi;
    q_[static_cast<std::size_t>(g)] = cross_form(weights, weights, phi, 0, work) / l2;
    double* const b = beta_.data() + static_cast<std::size_t>(g) * rows;
    b[0] = cross_form(v, v, phi, 0, work) / gain;
    for (std::size_t j = 0; j < lags_.size(); ++j) b[j + 1] = cross_form(v, v, phi, lags_[j], work) / gain;
    for (int c = 0; c < 3; ++c) apply_kernel(u.col(c), phi, w.col(c));
    double* const r = residual_beta_.data() + static_cast<std::size_t>(g) * rows;
    r[0] = residual_lagged_sum(u, w, phi, 0) / kd;
    for (std::size_t j = 0; j < lags_.size(); ++j) r[j + 1] = residual_lagged_sum(u, w, phi, lags_[j]) / kd;
  }
  observed_.resize(rows);
  residual_.resize(window);
  sums_.assign(rows, 0.0);
  weights_.assign(rows, 0.0);
  int ring = 1;
  while (ring <= lags_.back()) ring *= 2;
  ring_.assign(static_cast<std::size_t>(ring), 0.0);
  ring_mask_ = ring - 1;
}

void WindowNoiseVariance::observe(double nis, double error) noexcept {
  if (!enabled() || !(nis >= 0.0) || std::isnan(error)) return;
  const double u = WhitenessTest::signed_value(nis, error);
  constexpr double lambda = 1.0 - 1.0 / kMemory;
  sums_[0] = lambda * sums_[0] + u * u;
  weights_[0] = lambda * weights_[0] + 1.0;
  for (std::size_t j = 0; j < lags_.size(); ++j) {
    const int k = lags_[j];
    if (total_ < k) break;  // lags ascend
    sums_[j + 1] = lambda * sums_[j + 1] + u * ring_[static_cast<std::size_t>((ring_head_ - k) & ring_mask_)];
    weights_[j + 1] = lambda * weights_[j + 1] + 1.0;
  }
  ring_[static_cast<std::size_t>(ring_head_)] = u;
  ring_head_ = (ring_head_ + 1) & ring_mask_;
  ++total_;
}

void WindowNoiseVariance::reset() noexcept {
  grid_index_ = -1;
  a_ = 1.0;
  b_ = 0.0;
  factor_ = 1.0;
  seed_factor_ = 1.0;
  seeded_ = false;
  model_active_ = false;
  std::fill(sums_.begin(), sums_.end(), 0.0);
  std::fill(weights_.begin(), weights_.end(), 0.0);
  std::fill(ring_.begin(), ring_.end(), 0.0);
  ring_head_ = 0;
  total_ = 0;
}

double WindowNoiseVariance::row_factor(const ConsistencyMonitor& monitor, int window) noexcept {
  const bool active = monitor.noise().active();
  const bool fresh = active && !model_active_;
  model_active_ = active;
  if (!active) return 1.0;
  if (!enabled()) return monitor.std_factor();
  const WhitenessTest& engine = monitor.noise().engine();
  if (engine.count() < WhitenessTest::kMinCount) return seed_factor_;  // 1 unless seeded
  const double f = update(engine, fresh);
  return seeded_ && engine.count() < window ? std::max(f, seed_factor_) : f;
}

double WindowNoiseVariance::fit(const double* alpha, const double* beta, int lags, const double* observed,
                                double& a, double& b) const noexcept {
  double aa = 0.0, ab = 0.0, bb = 0.0, ao = 0.0, bo = 0.0, oo = 0.0;
  for (int j = 0; j <= lags; ++j) {
    const double x = alpha[j], y = beta[j], o = observed[j];
    aa += x * x;
    ab += x * y;
    bb += y * y;
    ao += x * o;
    bo += y * o;
    oo += o * o;
  }
  const double det = aa * bb - ab * ab;
  a = det > 0.0 ? (bb * ao - ab * bo) / det : -1.0;
  b = det > 0.0 ? (aa * bo - ab * ao) / det : -1.0;
  if (!(a >= 0.0 && b >= 0.0)) {
    // The boundary of (a, b) >= 0 with the smaller error: white alone or AR(1) alone.
    const double a_only = aa > 0.0 ? std::max(0.0, ao / aa) : 0.0,
                 b_only = bb > 0.0 ? std::max(0.0, bo / bb) : 0.0;
    const double e_a = oo - 2.0 * a_only * ao + a_only * a_only * aa;
    const double e_b = oo - 2.0 * b_only * bo + b_only * b_only * bb;
    if (e_a <= e_b) {
      a = a_only;
      b = 0.0;
      return e_a;
    }
    a = 0.0;
    b = b_only;
    return e_b;
  }
  return oo - 2.0 * (a * ao + b * bo) + a * a * aa + 2.0 * a * b * ab + b * b * bb;
}

int WindowNoiseVariance::best_fit(const double* alpha, const std::vector<double>& beta, int lags,
                                  const double* observed, int around, double& a, double& b) const noexcept {
  const std::size_t rows = 1 + lags_.size();
  // Correlation times beyond half the longest lag (a quarter of the engine's window) are not identifiable: the
  // window's fit absorbs such slow noise from the errors, so the fit could trade a huge, slow b for nothing
  // (the noise model's plausibility rule, noise_model.cpp, has the same bound).
  const int last = max_grid_index(lags_.back());
  const int from = around < 0 ? 0 : std::max(0, std::min(around, last) - 1);
  const int to = around < 0 ? last : std::min(last, around + 1);
  double best = 0.0;
  int best_g = from;
  for (int g = from; g <= to; ++g) {
    double ag = 0.0, bg = 0.0;
    const double e = fit(alpha, beta.data() + static_cast<std::size_t>(g) * rows, lags, observed, ag, bg);
    if (g == from || e < best) {
      best = e;
      best_g = g;
      a = ag;
      b = bg;
    }
  }
  return best_g;
}

double WindowNoiseVariance::factor_of(int g, double a, double b, double n) const noexcept {
  const double phi = phi_[static_cast<std::size_t>(g)];
  const double span = b > 0.0 ? 2.0 / (1.0 - phi) + 1.0 : 1.0;
  const double inflation = 1.0 + kConfidence * std::sqrt(4.0 * span / n);
  return std::sqrt(std::max(0.0, a + b * q_[static_cast<std::size_t>(g)]) * inflation);
}

double WindowNoiseVariance::update(const WhitenessTest& engine, bool fresh) noexcept {
  if (!enabled() || engine.count() < WhitenessTest::kMinCount) return factor_;
  const double n = weights_[0];
  if (!(n >= WhitenessTest::kMinCount) || !(sums_[0] > 0.0)) return factor_;
  // The lags the engine's rule would use for this many values.
  const int h = WhitenessTest::lags_within(lags_, n);
  double* const observed = observed_.data();
  observed[0] = sums_[0] / n;
  for (int j = 1; j <= h; ++j)
    observed[j] = sums_[static_cast<std::size_t>(j)] / weights_[static_cast<std::size_t>(j)];
  double a = 1.0, b = 0.0;
  const int g = best_fit(alpha_.data(), beta_, h, observed, fresh ? -1 : grid_index_, a, b);
  if (!std::isfinite(a) || !std::isfinite(b)) return factor_;
  grid_index_ = g;
  a_ = a;
  b_ = b;
  factor_ = factor_of(g, a, b, n);
  if (n < static_cast<double>(design_.rows())) factor_ = std::max(factor_, profile_bound(g, h, observed, n));
  return factor_;
}

double WindowNoiseVariance::profile_bound(int best, int h, const double* observed, double n) const noexcept {
  const std::size_t rows = 1 + lags_.size();
  double a = 1.0, b = 0.0;
  const double e_best =
      fit(alpha_.data(), beta_.data() + static_cast<std::size_t>(best) * rows, h, observed, a, b);
  // The sampling variance of one R_u(k): R_u(0)^2 f_u / n (Bartlett), f_u the errors' own long-run ratio.
  double f_u = 1.0, previous = 1.0;
  for (int j = 1; j <= h; ++j) {
    const double r = observed[j] / observed[0];
    if (!(r > 0.0)) break;
    const int width =
        lags_[static_cast<std::size_t>(j - 1)] - (j > 1 ? lags_[static_cast<std::size_t>(j - 2)] : 0);
    f_u += (j == 1 ? 2.0 * r : (previous + r) * width);
    previous = r;
  }
  const double tolerance = kProfileZ * kProfileZ * observed[0] * observed[0] * f_u / n;
  const int last = max_grid_index(lags_.back());
  double bound = 0.0;
  for (int g = best + 1; g <= last; ++g) {
    const double e = fit(alpha_.data(), beta_.data() + static_cast<std::size_t>(g) * rows, h, observed, a, b);
    if (!(e <= e_best + tolerance)) break;
    bound = std::max(bound, std::sqrt(std::max(0.0, a + b * q_[static_cast<std::size_t>(g)])));
  }
  return bound;
}

bool WindowNoiseVariance::seed(const double* y, const Vector3& z, double sigma) noexcept {
  seeded_ = false;
  seed_factor_ = 1.0;
  if (!enabled() || !(sigma > 0.0)) return false;
  const Eigen::Index window = design_.rows();
  for (Eigen::Index j = 0; j < window; ++j) residual_(j) = (y[j] - design_.row(j).dot(z)) / sigma;
  if (!residual_.allFinite()) return false;
  const double kd = static_cast<double>(window);
  double* const observed = observed_.data();
  observed[0] = residual_.squaredNorm() / kd;
  const int h = WhitenessTest::lags_within(lags_, kd);
  for (int j = 0; j < h; ++j)
    observed[j + 1] = shifted_dot(residual_, residual_, lags_[static_cast<std::size_t>(j)]) / kd;
  if (h == 0 || lags_[0] != 1 || !(observed[0] > 0.0)) return false;
  // Under white residuals the r_k of the lag set are nearly independent N(0, 1 / K): their sum, in units of
  // its sd sqrt(h / K), is the seed's one-sided test (the AR(1) raises every r_k).
  double sum_r = 0.0;
  for (int j = 1; j <= h; ++j) sum_r += observed[j] / observed[0];
  if (!(sum_r * std::sqrt(kd / h) > kSeedThreshold)) return false;
  double a = 1.0, b = 0.0;
  const int g = best_fit(residual_alpha_.data(), residual_beta_, h, observed, -1, a, b);
  if (!std::isfinite(a) || !std::isfinite(b) || !(b > 0.0)) return false;
  seed_factor_ = factor_of(g, a, b, kd);
  // The same noise as the prediction errors see it (their variance, lag-1 correlation and AR(1) decay).
  const double* const beta = beta_.data() + static_cast<std::size_t>(g) * (1 + lags_.size());
  const double phi = phi_[static_cast<std::size_t>(g)];
  const double ms = a + b * beta[0];
  const double r1 = (a * alpha_[1] + b * beta[1]) / ms;
  if (!(r1 > 0.0)) return false;
  seed_model_ = NoiseModel::from_moments(r1, 1.0 + 2.0 * r1 / (1.0 - phi), ms);
  seeded_ = seed_model_.phi > 0.0;
  return seeded_;
}

}  // namespace accelid
