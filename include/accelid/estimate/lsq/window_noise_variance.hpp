// accelid/estimate/lsq/window_noise_variance.hpp: the exact variance of a window estimator's alpha_P under
// white-plus-AR(1) noise, with the noise identified from its one-step prediction errors (sliding LSQ, ADALINE;
// docs/consistency.md, "Window estimators under AR(1) noise").
//
// Why. The noise model (noise_model.hpp) scales alpha_p_std by sqrt(s^2 f), f the long-run variance ratio of
// the normalised prediction errors. For a window estimator that factor is biased low twice over: (a) the
// prediction error e_{n+1} = y_{n+1} - g^T x_n subtracts the window's fit, which holds most of the noise's
// low-frequency power, so the errors' autocorrelations are lowered by about the fit's variance at every lag and
// the truncated sum of r_k stops early, while the alpha_P error is that low-frequency power; (b) a mean over a
// window of K samples is not the asymptotic f / K once the correlation time is a sizeable part of K. Both are
// exact here instead.
//
// The model. The sensor noise of the window is x = sigma (sqrt(a) w + sqrt(b) c), w white, c a unit-variance
// AR(1) with coefficient phi: Cov(x) = sigma^2 (a I + b T(phi)), T(phi)_{ij} = phi^|i - j| (sigma the white
// noise the estimator was told, so a ~ 1 on a white record and b = 0).
//
// The variance of alpha_P = l^T x (l the alpha_P row, oldest sample first) is the sandwich
//     var(alpha_P) = sigma^2 (a l^T l + b l^T T(phi) l),
// for the least-squares rows l = H (H^T H)^{-1} e_1 the e_1^T (H^T H)^{-1} H^T Sigma H (H^T H)^{-1} e_1 of a
// GLS-free fit, and the factor on the white std sigma ||l|| is
//     std_factor = sqrt(a + b Q(phi)),   Q(phi) = l^T T(phi) l / l^T l.
// The quadratic forms sum_{i,j} p_i q_j phi^|k + j - i| are O(K): the geometric kernel is one forward and one
// backward first-order recursion over p (cross_form()).
//
// Identification. The normalised prediction errors u_n = e_n / (sigma sqrt(1 + ||g||^2)) (what the
// consistency monitor's whiteness engine holds, lags k in its lag set, a window of up to four periods) have,
// with the error filter v = (-g, 1) over the K + 1 samples it reads,
//     E[R_u(k)] = (a A(k) + b B(k; phi)) / (1 + ||g||^2),   A(k) = sum_i v_i v_{i+k},
//     B(k; phi) = sum_{i,j} v_i v_j phi^|k + j - i|:
// exactly the (I - P)-type shrinkage of the residuals' autocovariance, so fitting this expectation rather than
// a plain AR(1) to the measured R_u(0) = C_0 / n and R_u(k) = r_k C_0 / n corrects the identification's bias.
// For each phi of a fixed grid (correlation times 1 / (1 - phi) log-spaced over kGridMin .. kGridMax samples,
// A and B tabulated at construction) (a, b) >= 0 is the least-squares fit of those lags in use, and phi the
// grid point of least squared error: once by a full scan when the model turns on, then by moving at most one
// grid point per sample (the window slides by one value, so the optimum moves slowly), O(|lags|) per sample.
// Only correlation times up to half the longest lag are searched: slower noise is absorbed by the window's fit
// before it reaches the errors, so there a huge slow b and none fit alike (noise_model.hpp's plausibility
// rule has the same bound).
//
// Why moments of the prediction errors rather than the window's residuals or a likelihood: the whiteness
// engine already keeps their lagged sums (no second pass over the window per sample), and the errors' filter v
// is fixed, so A and B are tables; a likelihood over the window is O(K) per sample.
//
// The first window. The prediction errors are tested only from the first complete window on, and the engine
// needs kMinCount of them and a significant Ljung-Box statistic before the model turns on: those first rows
// would carry the white std (under tau = 20 s noise their mean z^2 was in the hundreds). But the first complete
// window itself holds K samples of the noise: its residuals r = y - H z have, with P = U U^T the projection on
// H's columns (U orthonormal), E[sum_i r_i r_{i+k}] = tr(J_k^T (I - P) Sigma (I - P)) (J_k the k-shift), O(K)
// per lag and grid point through W = T(phi) U (residual_lagged_sum()), tabulated at construction. The same fit
// of (a, b, phi) to the residuals' lagged sums (lags with 4 k <= K) gives the rows' factor until the engine's
// own identification takes over, and primes the noise model (NoiseModel::prime()) so these rows are tested on
// whitened values; only when the sum of the residuals' r_k over those h lags exceeds kSeedThreshold times its
// white-window sd sqrt(h / K) (each r_k ~ N(0, 1 / K), nearly independent; an AR(1) raises all of them; r_1
// alone missed slow AR(1) noise, whose lag-1 share the white part dilutes), so a white record keeps its
// outputs. One O(|lags| K) pass at the first complete window.
//
// The memory. The noise is stationary, and with a correlation time of a third of the window the engine's
// window (four periods) holds only five correlation times: (a, b, phi) identified from it wandered by a factor
// of ten in the variance from one window to the next, and the rows of a window whose b or phi came out low
// were over-confident. So the lagged sums the fit reads are this object's own, of every raw normalised
// prediction error observe()d, with an exponential memory of kMemory values (on a record of a few thousand
// samples all of them): C_k = lambda C_k + u_n u_{n-k}, and their weights W_k alike (R_u(k) = C_k / W_k), O(|lags|)
// per sample from a ring of the last longest-lag values. A model break's residuals stay in them for about
// kMemory values and make the factor larger, never smaller; whether a row is `ok` is still the monitor's
// (engine's) decision.
//
// The std. a and b come from a record of a few correlation times; the factor is the point estimate times
// f's upper kConfidence-sigma bound (noise_model.hpp, "The std": relative variance 4 L / n, L the lags the
// correlation spans, here 2 / (1 - phi) + 1), so a row whose b came out low is not over-confident. A young
// identification (fewer observed errors than the window has samples) underestimates phi as often as b, and a
// shorter correlation time also shrinks its own L: there the factor is at least the largest sqrt(a + b Q) of
// the slower grid points whose fit is within kProfileZ^2 sampling variances of one R_u(k) (R_u(0)^2 f_u / n,
// Bartlett, f_u the errors' own long-run ratio) of the best fit's error, a profile over the correlation time
// (scanned upward from the best point while within it); while the engine holds fewer values than the window,
// also at least the first window's factor. kConfidence = 1.5 and kProfileZ = 2, measured in docs/consistency.md
// ("Window estimators under AR(1) noise").
//
// Limits. The tables are those of the weights at construction; ADALINE's online adaptation moves them by its
// small steps, and its factor keeps the construction's Q. Construction is O(G |lags| K) for the G grid points.
// observe() and update() are noexcept, allocation-free and O(|lags|) per sample (update(): O(G |lags|) on the
// sample the model turns on).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "accelid/estimate/consistency_monitor.hpp"
#include "accelid/estimate/noise_model.hpp"
#include "accelid/estimate/whiteness_test.hpp"

namespace accelid {

/// g of a window estimator's one-step prediction y_hat = g^T x (consistency_monitor.hpp, "Ramps"):
/// g = L^T h + kappa rho, rho_j = tau_j - d^T l_j, tau_j = j - (K - 1). O(K), allocates the result.
template <class Rows>
Eigen::VectorXd prediction_weights(const Rows& rows, const Vector3& h, const RampPrediction& ramp) {
  const Eigen::Index k = rows.cols();
  Eigen::VectorXd g(k);
  for (Eigen::Index j = 0; j < k; ++j) {
    const Vector3 l = rows.col(j);
    g(j) = h.dot(l) + ramp.kappa * (static_cast<double>(j - (k - 1)) - ramp.d.dot(l));
  }
  return g;
}

class WindowNoiseVariance {
 public:
  /// Shortest and longest correlation time of the grid, samples.
  static constexpr double kGridMin = 1.05;
  static constexpr double kGridMax = 8192.0;
  /// Grid points.
  static constexpr int kGridSize = 97;
  /// z of the upper confidence bound the factor uses (header "The std").
  static constexpr double kConfidence = 1.5;
  /// The first window's residuals seed the model when the sum of their autocorrelations over the lags exceeds
  /// this many of its white-noise standard errors sqrt(h / K) (header "The first window").
  static constexpr double kSeedThreshold = 4.5;
  /// Values of the exponential memory of the identification's lagged sums (header "The memory").
  static constexpr double kMemory = 16384.0;
  /// z of the young identification's profile over the correlation time (header "The std").
  static constexpr double kProfileZ = 2.0;

  /// Off: factor 1.
  WindowNoiseVariance() = default;
  /// `weights`: alpha_P's row l (K values, the oldest sample first); `predictor`: g of the one-step prediction
  /// y_hat_{n+1} = g^T x_n (K values, same order); `design`: H (K x 3, rows oldest first) whose fit z the
  /// first window's residuals y - H z are; `lags`: the whiteness engine's lag set.
  WindowNoiseVariance(const Eigen::Ref<const Eigen::VectorXd>& weights,
                      const Eigen::Ref<const Eigen::VectorXd>& predictor, const Eigen::MatrixXd& design,
                      const std::vector<int>& lags);

  bool enabled() const noexcept { return !q_.empty(); }
  /// One prediction error the monitor tested: its NIS and sign (the raw normalised error u = sign sqrt(nis), as
  /// the monitor's noise model gets it; NaN: none) enters the lagged sums (header "The memory").
  void observe(double nis, double error) noexcept;
  /// Values observe()d since construction or reset().
  long long observed() const noexcept { return total_; }
  /// Refits (a, b, phi) to the lagged sums of the observed errors (header "The memory") and returns
  /// std_factor(); `engine` only says whether there are enough. `fresh`: the model has just turned on (full
  /// scan of the grid).
  double update(const WhitenessTest& engine, bool fresh) noexcept;
  /// Identification from one complete window y (K values, oldest first) and its fit z, sigma the white noise
  /// (header "The first window"): O(|lags| K), allocation-free. Returns seeded().
  bool seed(const double* y, const Vector3& z, double sigma) noexcept;
  /// The last seed() found significant correlation.
  bool seeded() const noexcept { return seeded_; }
  /// The seed's model in the noise model's terms (noise_model.hpp), for NoiseModel::prime().
  const NoiseParameters& seed_model() const noexcept { return seed_model_; }
  /// The seed's factor (1 unless seeded()).
  double seed_factor() const noexcept { return seed_factor_; }
  /// sqrt((a + b Q(phi)) (1 + kConfidence sqrt(4 L / n))), 1 before the first update().
  double std_factor() const noexcept { return factor_; }
  double white_share() const noexcept { return a_; }  ///< a
  double ar1_share() const noexcept { return b_; }  ///< b
  double phi() const noexcept { return grid_index_ >= 0 ? phi_[static_cast<std::size_t>(grid_index_)] : 0.0; }
  /// The std factor of a window estimator's row (SlidingLsq, Adaline) with `monitor`'s noise model and a
  /// window of `window` samples: 1 (the white std) while the model is off, so a white record keeps its
  /// outputs; the monitor's own factor when this is not enabled(); else the sandwich variance's update(), held
  /// at least at the first window's seed until the engine has a window of its own.
  double row_factor(const ConsistencyMonitor& monitor, int window) noexcept;
  void reset() noexcept;

  /// sum_{i,j} p_i q_j phi^|k + j - i| (p, q of equal length N, 0 <= phi < 1, k >= 0), O(N); `work` holds
  /// 2 N values (resized when smaller).
  static double cross_form(const Eigen::Ref<const Eigen::VectorXd>& p,
                           const Eigen::Ref<const Eigen::VectorXd>& q, double phi, int k,
                           std::vector<double>& work);
  /// E[sum_i r_i r_{i+k}] of the residuals r = (I - P) x of a K-sample window, P = U U^T (U: K x 3
  /// orthonormal), Cov(x) = T(phi) (phi = 0: I), O(K) given w = T(phi) U.
  static double residual_lagged_sum(const Eigen::MatrixXd& u, const Eigen::MatrixXd& w, double phi, int k);

 private:
  // Least-squares (a, b) >= 0 at grid point g over the first `lags` lags of tables (alpha, beta rows of
  // 1 + |lags|); returns the squared error.
  double fit(const double* alpha, const double* beta, int lags, const double* observed, double& a,
             double& b) const noexcept;
  // The grid point of least error (full scan, or around `around` when >= 0) and its (a, b).
  int best_fit(const double* alpha, const std::vector<double>& beta, int lags, const double* observed,
               int around, double& a, double& b) const noexcept;
  double factor_of(int g, double a, double b, double n) const noexcept;
  // The largest factor of the slower correlation times whose fit is within the profile's tolerance of the best.
  double profile_bound(int best, int h, const double* observed, double n) const noexcept;

  std::vector<double> phi_;  // the grid
  std::vector<double> q_;  // Q(phi_g)
  std::vector<double> alpha_;  // A(k) / (1 + ||g||^2) for k = 0 and each lag
  std::vector<double> beta_;  // B(k; phi_g) / (1 + ||g||^2), kGridSize rows of 1 + |lags|
  std::vector<double> residual_alpha_;  // E[R_r(k)] of white unit noise, k = 0 and each lag
  std::vector<double> residual_beta_;  // the same of T(phi_g), kGridSize rows
  std::vector<double> observed_;  // R_u(0), R_u(k) of the current window
  std::vector<double> sums_;  // C_0, C_k of the memory (header "The memory")
  std::vector<double> weights_;  // W_0, W_k
  std::vector<double> ring_;  // the last observed values, a power of two > the longest lag
  int ring_mask_ = 0;
  int ring_head_ = 0;  // slot of the next value
  long long total_ = 0;
  std::vector<int> lags_;
  Eigen::MatrixXd design_;  // H, K x 3
  Eigen::VectorXd residual_;  // K, the seed's workspace
  NoiseParameters seed_model_{};
  int grid_index_ = -1;
  double a_ = 1.0;
  double b_ = 0.0;
  double factor_ = 1.0;
  double seed_factor_ = 1.0;
  bool seeded_ = false;
  bool model_active_ = false;  // the noise model was in use at the last row_factor()
};

}  // namespace accelid
