// Tests of sliding_lsq.hpp: the streamed constant-coefficient LS estimator (direct and recursive forms).
#include "accelid/estimate/lsq/sliding_lsq.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/estimate/estimator.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kPi = std::numbers::pi;

// The model signal with amplitudes `absolute` referred to t = 0: alpha* = alpha_P + a . b(t), t = n dt.
struct ModelSignal {
  OscillationBasis basis;
  double dt;
  double alpha_p;
  Vector2 absolute;

  double time(long long n) const { return static_cast<double>(n) * dt; }
  double at(long long n) const { return alpha_p + absolute.dot(basis.at(time(n))); }
  /// The true current-time amplitudes at sample n (origin moved from 0 to t_n).
  Vector2 current_amplitudes(long long n) const { return shift_amplitude_origin(basis, absolute, time(n)); }
};

Vector3 as_vector(const Estimate& e) { return {e.alpha_p, e.alpha_c, e.alpha_s}; }

// The LS solution on the rows of H where `present` is true, by SVD: a second formulation of the gap path.
struct ReducedSolution {
  Vector3 z;
  double g11;  // [(H_r^T H_r)^{-1}]_11
};
ReducedSolution reduced_solution(const Eigen::MatrixXd& h, const std::vector<double>& y,
                                 const std::vector<bool>& present) {
  const int rows = static_cast<int>(std::count(present.begin(), present.end(), true));
  Eigen::MatrixXd hr(rows, 3);
  Eigen::VectorXd yr(rows);
  for (int j = 0, r = 0; j < static_cast<int>(present.size()); ++j) {
    if (!present[j]) continue;
    hr.row(r) = h.row(j);
    yr(r++) = y[j];
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(hr, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Vector3d v0 = svd.matrixV().row(0).transpose().cwiseQuotient(svd.singularValues());
  return {svd.solve(yr), v0.squaredNorm()};
}

TEST(SlidingLsq, RecoversTheModelExactlyAtEveryFullWindow) {
  struct Case {
    const char* name;
    OscillatorParameters params;
    int window;
  };
  for (const Case c : {Case{"stable", {.omega0 = 0.1, .xi = 0.005, .dt = 0.1}, 700},
                       Case{"undamped_coarse", {.omega0 = 0.1, .xi = 0.0, .dt = 1.0}, 40},
                       Case{"unstable",
                            {.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = Equilibrium::kUnstable},
                            150}}) {
    for (const LsqForm form : {LsqForm::kDirect, LsqForm::kRecursive}) {
      SCOPED_TRACE(std::string(c.name) + (form == LsqForm::kDirect ? " direct" : " recursive"));
      SlidingLsq lsq(c.params, {.window = c.window, .form = form, .reanchor_period = 50, .sigma = 1.0});
      const ModelSignal signal{oscillation_basis(c.params), c.params.dt, 100.0, {1500.0, -800.0}};
      const Eigen::MatrixXd h = lsq_design_matrix(signal.basis, c.params.dt, c.window);
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(h);
      const double kappa = svd.singularValues()(0) / svd.singularValues()(2);
      double worst = 0.0;
      for (long long n = 0; n < 3 * c.window; ++n) {
        const Estimate e = lsq.step(signal.at(n));
        if (n < c.window - 1) {
          ASSERT_EQ(e.status, Status::kWarmup);
          ASSERT_TRUE(std::isnan(e.alpha_p));
          continue;
        }
        ASSERT_EQ(e.status, Status::kOk);
        Vector3 truth;
        truth << signal.alpha_p, signal.current_amplitudes(n);
        worst = std::max(worst, (as_vector(e) - truth).cwiseAbs().maxCoeff() / truth.cwiseAbs().maxCoeff());
        EXPECT_DOUBLE_EQ(e.alpha_p_std, lsq_crlb(lsq.coefficients(), 1.0));
      }
      // Rounding only: the dot products (K eps) times the conditioning of the fit; the signal's own growth
      // into the past (unstable: e^{(nu + xi) K dt}) is part of kappa(H).
      EXPECT_LE(worst, 10.0 * c.window * kEps * kappa);
    }
  }
}

// t_ref (sliding_lsq.hpp): alpha_P of a ramp c t (no oscillation, no noise) is c t_ref exactly, L H = I being
// exact for the constant and the oscillation, so the ramp's error at t is -c (t - t_ref); also with a gap in
// the window (the reduced window's own centroid). Rounding: the dot products and the QR (a few K eps).
TEST(SlidingLsq, RampIsEstimatedAtTheCentroidTimeReference) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const int window = 1257;
  SlidingLsq lsq(p, {.window = window, .sigma = 1.0});
  const double c = 0.01;  // "/s
  std::vector<double> extra(3);
  int full = 0, with_gap = 0;
  for (long long n = 0; n < 3 * window; ++n) {
    const double t = static_cast<double>(n) * p.dt;
    const bool missing = n == 2 * window;
    const Estimate e = lsq.step(missing ? kNaN : c * t);
    lsq.extra_outputs(t, e, extra);
    if (e.status == Status::kWarmup) {
      EXPECT_TRUE(std::isnan(extra[2]));
      continue;
    }
    ASSERT_TRUE(std::isfinite(extra[2])) << n;
    EXPECT_NEAR(e.alpha_p, c * extra[2], 100.0 * window * kEps * (1.0 + c * t)) << n;
    (e.status == Status::kGap ? with_gap : full) += 1;
  }
  EXPECT_GT(full, 0);
  EXPECT_EQ(with_gap, window);
  // The default element's K = 1257 window: the centroid lies 61.8 s before the newest sample (docs/cli.md).
  std::printf("t_ref - t = %.4f s\n", lsq.full_window_t_ref_offset());
  EXPECT_LT(lsq.full_window_t_ref_offset(), 0.0);
  EXPECT_GT(lsq.full_window_t_ref_offset(), -(window - 1) * p.dt);
}

// Monte Carlo against the Cramer-Rao bound. Windows are taken back to back (outputs every K samples), so the
// R errors e_r = l_P . noise_r are independent N(0, v), v = sigma^2 ||l_P||^2 (exact: the model is linear and
// the signal fits it). Then R * MSE / v ~ chi^2_R (mean R, variance 2R): for R = 4000 a 5-sigma bound is
// |MSE / v - 1| <= 5 sqrt(2 / R) = 0.11 (false alarm ~ 6e-7); the sample mean is N(0, v / R): |mean| <=
// 5 sqrt(v / R). Neither window (0.64 and 1.49 periods) is whole, so the CRLB exceeds sigma / sqrt(K); for
// K = 40 (inflation^2 = 2.04) the bound is tight enough to tell the two apart (asserted: the test has power).
TEST(SlidingLsq, MonteCarloRmseMatchesTheCramerRaoBound) {
  const std::uint64_t seed = accelid::test::test_seed(4004);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  const double sigma = 1.0;
  constexpr int kRuns = 4000;
  const double mse_bound = 5.0 * std::sqrt(2.0 / kRuns);
  for (const int window : {40, 94}) {
    SCOPED_TRACE("K = " + std::to_string(window));
    // The stream joins independent windows, which no one record of the model explains: the consistency test
    // (rightly) flags the joins, so it is off here; this test is about the estimate.
    SlidingLsq lsq(p, {.window = window, .sigma = sigma, .alarm_rate = 0.0});
    const double crlb = lsq_crlb(lsq.coefficients(), sigma);
    ASSERT_GT(std::abs(lsq_window_periods(p, window) - std::round(lsq_window_periods(p, window))), 0.1);
    if (window == 40) EXPECT_GT(std::pow(lsq_inflation(lsq.coefficients()), 2) - 1.0, 2.0 * mse_bound);
    std::mt19937_64 rng(seed + static_cast<std::uint64_t>(window));
    std::normal_distribution<double> noise(0.0, sigma);
    std::uniform_real_distribution<double> amplitude(-1800.0, 1800.0);
    // Row j of H is (1, b_C(tau_j), b_S(tau_j)): the basis at the window's sample times, computed once.
    const Eigen::MatrixXd h = lsq_design_matrix(oscillation_basis(p), p.dt, window);
    const double alpha_p = 100.0;
    double sum = 0.0, sum_sq = 0.0;
    for (int run = 0; run < kRuns; ++run) {
      // A fresh oscillation state per window, given at the window's newest sample.
      const Vector3 truth(alpha_p, amplitude(rng), amplitude(rng));
      Estimate e;
      for (int j = 0; j < window; ++j) e = lsq.step(h.row(j).dot(truth) + noise(rng));
      ASSERT_EQ(e.status, Status::kOk);
      ASSERT_EQ(e.alpha_p_std, crlb);
      const double error = e.alpha_p - alpha_p;
      sum += error;
      sum_sq += error * error;
    }
    const double mse_ratio = sum_sq / kRuns / (crlb * crlb);
    std::cout << "K = " << window << ": RMSE / CRLB = " << std::sqrt(mse_ratio) << ", CRLB = " << crlb
              << ", sigma/sqrt(K) = " << sigma / std::sqrt(window) << "\n";
    EXPECT_NEAR(mse_ratio, 1.0, mse_bound);
    EXPECT_LE(std::abs(sum / kRuns), 5.0 * crlb / std::sqrt(kRuns));
  }
}

// docs/theory.md 3.4. The assumed w is off: the true signal is A e^{-xi_t t} sin(w_t t + phi0) with w_t = w (1 + eps).
// At the newest sample t_n its amplitude and phase are A_n = A e^{-xi_t t_n}, phi_n = w_t t_n + phi0, and
// alpha_ZM(t_n + tau) = Im(A_n e^{i phi_n} e^{s_t tau}), s_t = -xi_t + i w_t. With sum l_P = 1 the error of
// alpha_P_hat is therefore exactly Im(A_n e^{i phi_n} H_P(s_t)) (checked sample by sample), and its worst case
// over phase is A_n |H_P(s_t)|. The outputs sample the phase in steps of Delta = w_t dt over more than a turn,
// so the largest observed |error| / A_n lies in [|H_P| cos(Delta / 2), |H_P|]. For whole periods and xi = 0,
// |H_P| ~ |eps| (the Dirichlet kernel, lsq_coefficients_test), so |bias| ~ |eps| A.
TEST(SlidingLsq, MismatchBiasFollowsTheClosedFormResponse) {
  struct Case {
    const char* name;
    double xi;
    int window;
    double dt;
  };
  const double omega = 0.1;
  const double whole_dt = 2.0 * kPi * 2.0 / (252.0 * omega);  // K = 252 is 2 whole periods when xi = 0
  for (const Case c :
       {Case{"2_whole_periods_undamped", 0.0, 252, whole_dt}, Case{"1.3_periods_damped", 0.005, 130, 0.63}}) {
    for (const double eps : {0.01, -0.03, 0.05}) {
      SCOPED_TRACE(std::string(c.name) + ", eps = " + std::to_string(eps));
      const OscillatorParameters assumed{
          .omega0 = std::sqrt(omega * omega + c.xi * c.xi), .xi = c.xi, .dt = c.dt};
      SlidingLsq lsq(assumed, {.window = c.window});
      const double w_true = assumed.damped_rate() * (1.0 + eps);
      const std::complex<double> s_true(-c.xi, w_true);
      const std::complex<double> response = lsq_response(lsq.coefficients(), c.dt, s_true);
      const double amplitude = 1800.0, phase0 = 0.7, alpha_p = 100.0;
      const long long samples = c.window + static_cast<long long>(std::ceil(2.0 * kPi / (w_true * c.dt))) + 5;
      double worst_ratio = 0.0;
      for (long long n = 0; n < samples; ++n) {
        const double t = static_cast<double>(n) * c.dt;
        const double a_n = amplitude * std::exp(-c.xi * t), phi_n = w_true * t + phase0;
        const Estimate e = lsq.step(alpha_p + a_n * std::sin(phi_n));
        if (e.status == Status::kWarmup) continue;
        const double error = e.alpha_p - alpha_p;
        const double predicted = std::imag(a_n * std::exp(std::complex<double>(0.0, phi_n)) * response);
        // The signal values are exact to eps A; the window's dot product adds K eps ||l_P||_1 A.
        EXPECT_NEAR(error, predicted,
                    10.0 * c.window * kEps * amplitude * lsq.coefficients().rows.row(0).cwiseAbs().sum());
        worst_ratio = std::max(worst_ratio, std::abs(error) / a_n);
      }
      const double gain = std::abs(response);
      const double rounding = 1e-10;
      EXPECT_LE(worst_ratio, gain + rounding);
      EXPECT_GE(worst_ratio, gain * std::cos(w_true * c.dt / 2.0) - rounding);
      if (c.xi == 0.0) {
        // Rule of thumb |bias| ~ |eps| A, to the relative order of the Dirichlet expansion (m = 2 periods).
        const double x = 2.0 * kPi * eps, y = 2.0 * kPi * (1.0 + eps) / c.window;
        EXPECT_NEAR(worst_ratio / std::abs(eps), 1.0,
                    1.01 * (x * x / 6.0 + std::abs(eps) + y * y / 6.0) + 0.01);
      }
    }
  }
}

// The recursive form against the direct one, output by output, with gaps and several re-anchor periods.
// Error model: the sums u = H^T y pick up ~eps |u| per step, old errors grow by e^{g dt} per step (g = xi, or
// xi + nu near the unstable equilibrium), and Z = (H^T H)^{-1} u turns an absolute error in u into a relative
// error in Z of up to kappa(H)^2 times it. So after N steps: ~ N eps kappa(H)^2 e^{g N dt}; we allow 10x.
// The stable case (kappa ~ 5) must meet the 1e-12; the 10 s window near the unstable equilibrium
// (kappa ~ 73) meets its derived bound only.
TEST(SlidingLsq, RecursiveFormAgreesWithDirectFormSampleBySample) {
  const std::uint64_t seed = accelid::test::test_seed(77);
  ACCELID_SEED_TRACE(seed);
  struct Case {
    const char* name;
    OscillatorParameters params;
    int window;
    std::vector<int> reanchor_periods;
  };
  const std::vector<Case> cases = {
      {"stable", {.omega0 = 0.1, .xi = 0.005, .dt = 0.1}, 300, {0, 1, 17, 1000}},
      {"unstable",
       {.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = Equilibrium::kUnstable},
       100,
       {0, 1, 17}}};
  for (const Case& c : cases) {
    const auto basis = oscillation_basis(c.params);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(lsq_design_matrix(basis, c.params.dt, c.window));
    const double kappa = svd.singularValues()(0) / svd.singularValues()(2);
    const double growth_rate = -basis.lambda + (basis.hyperbolic ? basis.rate : 0.0);
    for (const int reanchor : c.reanchor_periods) {
      SCOPED_TRACE(std::string(c.name) + ", reanchor_period = " + std::to_string(reanchor));
      // White: the forms' innovations differ by rounding, which an identified noise model would scale into
      // the std; the noise model has its own tests (noise_model_test.cpp).
      SlidingLsq direct(c.params, {.window = c.window, .sigma = 1.0, .noise_model = NoiseModelKind::kWhite});
      SlidingLsq recursive(c.params,
                           {.window = c.window,
                            .form = LsqForm::kRecursive,
                            .reanchor_period = reanchor,
                            .sigma = 1.0,
                            .noise_model = NoiseModelKind::kWhite});
      const int n_steps = recursive.reanchor_period();
      const double derived =
          10.0 * n_steps * kEps * kappa * kappa * std::exp(growth_rate * n_steps * c.params.dt);
      const double tolerance = basis.hyperbolic ? derived : 1e-12;
      std::mt19937_64 rng(seed);
      std::normal_distribution<double> noise(0.0, 1.0);
      const ModelSignal signal{basis, c.params.dt, 100.0, {1500.0, -800.0}};
      double worst = 0.0;
      for (long long n = 0; n < 1300; ++n) {
        const bool gap = (n >= 700 && n < 703) || n == 1100;
        const double y = gap ? kNaN : signal.at(n % 600) + noise(rng);  // re-released every 60 s
        const Estimate d = direct.step(y), r = recursive.step(y);
        ASSERT_EQ(d.status, r.status) << "n = " << n;
        if (d.status == Status::kWarmup) continue;
        const Vector3 zd = as_vector(d);
        worst = std::max(worst, (as_vector(r) - zd).cwiseAbs().maxCoeff() / zd.cwiseAbs().maxCoeff());
        EXPECT_EQ(d.alpha_p_std, r.alpha_p_std);
      }
      std::cout << c.name << ", N = " << n_steps << ": max relative difference " << worst << " (allowed "
                << tolerance << ")\n";
      EXPECT_LE(worst, tolerance);
    }
  }
}

// The issue asks for 1e-12 relative agreement over 1e7 samples. In a Debug build that takes longer than a
// test should, so Debug runs 1e6 and the optimised (NDEBUG) build runs the full 1e7. The reference at a
// checkpoint is the coefficient rows times the window, kept by the test itself. Checkpoints every 997 samples
// visit every phase of the re-anchor cycle (997 and K = 1257 are coprime).
TEST(SlidingLsq, RecursiveFormStaysWithinRoundingOverALongRun) {
#ifdef NDEBUG
  constexpr long long kSamples = 10'000'000;
#else
  constexpr long long kSamples = 1'000'000;
#endif
  const std::uint64_t seed = accelid::test::test_seed(1234567);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const int window = 1257;
  SlidingLsq recursive(p, {.window = window, .form = LsqForm::kRecursive});
  const CoefficientMatrix& rows = recursive.coefficients().rows;
  std::vector<double> ring(window, 0.0);
  Eigen::VectorXd ordered(window);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const ModelSignal signal{oscillation_basis(p), p.dt, 100.0, {1500.0, -800.0}};
  std::vector<double> release(3000);  // released again every 300 s
  for (long long n = 0; n < 3000; ++n) release[n] = signal.at(n);
  double worst = 0.0;
  long long checkpoints = 0;
  for (long long n = 0; n < kSamples; ++n) {
    const double y = release[n % 3000] + noise(rng);
    ring[n % window] = y;
    const Estimate e = recursive.step(y);
    if (n < window - 1 || n % 997 != 0) continue;
    for (int j = 0; j < window; ++j) ordered(j) = ring[(n + 1 + j) % window];
    const Vector3 reference = rows * ordered;
    worst =
        std::max(worst, (as_vector(e) - reference).cwiseAbs().maxCoeff() / reference.cwiseAbs().maxCoeff());
    ++checkpoints;
  }
  std::cout << kSamples << " samples, " << checkpoints << " checkpoints: max relative difference " << worst
            << "\n";
  RecordProperty("max_relative_difference", std::to_string(worst));
  EXPECT_LE(worst, 1e-12);
}

// The direct form evaluates Z = (L B) B^T y (a sum, two dot products with an orthonormal basis and a 3 x 3 map)
// instead of L y: a second formulation of the same linear map. Both are exact to rounding: the difference is
// bounded by the dot products' K eps sum_j |l_kj y_j| plus L's own representation error eps kappa(H) ||l_k|| ||y||
// (B spans the row space of L to eps kappa(H)); the tolerance takes 10x the sum of the two.
TEST(SlidingLsq, DirectFormEqualsTheCoefficientRowsTimesTheWindow) {
  const std::uint64_t seed = accelid::test::test_seed(4242);
  ACCELID_SEED_TRACE(seed);
  struct Case {
    const char* name;
    OscillatorParameters params;
    int window;
    int check_every = 1;  // outputs between two comparisons (the K = 5000 case: each costs 15,000 products)
  };
  const std::vector<Case> cases = {
      {"stable, 2 periods", {.omega0 = 0.1, .xi = 0.005, .dt = 0.1}, 1257},
      {"stable, K = 3", {.omega0 = 0.1, .xi = 0.005, .dt = 0.1}, 3},
      {"stable, K = 37, short of a period", {.omega0 = 0.1, .xi = 0.005, .dt = 0.1}, 37},
      {"stable, K = 1001", {.omega0 = 0.1, .xi = 0.005, .dt = 0.1}, 1001},
      {"stable, K = 5000 > kSumRecomputePeriod", {.omega0 = 0.1, .xi = 0.005, .dt = 0.1}, 5000, 97},
      {"unstable, K = 100",
       {.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = Equilibrium::kUnstable},
       100},
      {"unstable, K = 600",
       {.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = Equilibrium::kUnstable},
       600}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto basis = oscillation_basis(c.params);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(lsq_design_matrix(basis, c.params.dt, c.window));
    const double kappa = svd.singularValues()(0) / svd.singularValues()(svd.singularValues().size() - 1);
    SlidingLsq direct(c.params, {.window = c.window});
    ASSERT_EQ(direct.rank(), 3);
    const CoefficientMatrix& rows = direct.coefficients().rows;
    std::vector<double> ring(c.window, 0.0);
    Eigen::VectorXd ordered(c.window);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    const ModelSignal signal{basis, c.params.dt, 100.0, {1500.0, -800.0}};
    double worst_ratio = 0.0;
    // The window's sum slides across two of its recomputes (at most every max(K, kSumRecomputePeriod) samples).
    const long long samples = 2LL * std::max(c.window, SlidingLsq::kSumRecomputePeriod) + c.window + 200;
    for (long long n = 0; n < samples; ++n) {
      const double y = signal.at(n % 500) + noise(rng);
      ring[n % c.window] = y;
      const Estimate e = direct.step(y);
      if (n < c.window - 1) continue;
      ASSERT_EQ(e.status, Status::kOk);
      if ((n - c.window + 1) % c.check_every != 0 && n + 1 != samples) continue;
      for (int j = 0; j < c.window; ++j) ordered(j) = ring[(n + 1 + j) % c.window];
      const Vector3 reference = rows * ordered;
      for (int k = 0; k < 3; ++k) {
        const double dot_rounding = c.window * kEps * rows.row(k).cwiseAbs().dot(ordered.cwiseAbs());
        const double span_rounding = kEps * kappa * rows.row(k).norm() * ordered.norm();
        const double allowed = 10.0 * (dot_rounding + span_rounding);
        const double difference = std::abs(as_vector(e)(k) - reference(k));
        worst_ratio = std::max(worst_ratio, difference / allowed);
        ASSERT_LE(difference, allowed) << "n = " << n << ", component " << k;
      }
    }
    std::cout << c.name << ": kappa(H) = " << kappa << ", worst difference / allowed = " << worst_ratio
              << "\n";
  }
}

// The window's sum slides (add the new sample, remove the old one). Once a spike far larger than the signal
// (alone, or followed by a gap), or two samples whose sum overflows, have left the window, every output equals
// L y of its own window within the bound of the test above: the compensated sum keeps ~4e-24 of the spike
// (compensated_sum.hpp). A plain running sum would keep its rounding (~eps 1e12 in sum y, ~5e-7 in alpha_P:
// 460x that bound, checked by mutating the code), and one that overflowed would stay NaN.
TEST(SlidingLsq, DirectFormForgetsSpikesAndOverflowOnceTheyLeaveTheWindow) {
  const std::uint64_t seed = accelid::test::test_seed(5150);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const int window = 1257;
  const auto basis = oscillation_basis(p);
  const ModelSignal signal{basis, p.dt, 100.0, {1500.0, -800.0}};
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(lsq_design_matrix(basis, p.dt, window));
  const double kappa = svd.singularValues()(0) / svd.singularValues()(2);
  struct Case {
    const char* name;
    std::vector<double> spike;
  };
  const double huge = std::numeric_limits<double>::max();
  for (const Case& c :
       {Case{"spike 1e12", {1e12}}, Case{"spike -3e15, 7e14", {-3e15, 7e14}},
        Case{"overflowing pair", {huge, huge}}, Case{"spike 1e12, then a gap", {1e12, kNaN}}}) {
    SCOPED_TRACE(c.name);
    SlidingLsq direct(p, {.window = window});
    const CoefficientMatrix& rows = direct.coefficients().rows;
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    std::vector<double> stream;
    const long long spike_at = 1500;
    const long long end = spike_at + 2 * window + 100;
    for (long long n = 0; n < end; ++n) {
      const auto offset = static_cast<std::size_t>(n - spike_at);
      const bool in_spike = n >= spike_at && offset < c.spike.size();
      stream.push_back(in_spike ? c.spike[offset] : signal.at(n) + noise(rng));
    }
    Eigen::VectorXd ordered(window);
    double worst_ratio = 0.0;
    for (long long n = 0; n < end; ++n) {
      const Estimate e = direct.step(stream[static_cast<std::size_t>(n)]);
      const long long left_at = spike_at + static_cast<long long>(c.spike.size()) + window - 1;
      if (n < left_at) continue;  // the spike is still in the window ending at n
      ASSERT_EQ(e.status, Status::kOk);
      for (int j = 0; j < window; ++j) ordered(j) = stream[static_cast<std::size_t>(n - window + 1 + j)];
      const Vector3 reference = rows * ordered;
      for (int k = 0; k < 3; ++k) {
        const double allowed = 10.0 *
            (window * kEps * rows.row(k).cwiseAbs().dot(ordered.cwiseAbs()) +
             kEps * kappa * rows.row(k).norm() * ordered.norm());
        const double difference = std::abs(as_vector(e)(k) - reference(k));
        worst_ratio = std::max(worst_ratio, difference / allowed);
        ASSERT_LE(difference, allowed) << "n = " << n << ", component " << k;
      }
    }
    std::cout << c.name << ": worst difference / allowed after it left = " << worst_ratio << "\n";
  }
}

TEST(SlidingLsq, GapsAreSolvedFromThePresentSamples) {
  const std::uint64_t seed = accelid::test::test_seed(99);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  const int window = 40;
  const double sigma = 0.5;
  for (const LsqForm form : {LsqForm::kDirect, LsqForm::kRecursive}) {
    SCOPED_TRACE(form == LsqForm::kDirect ? "direct" : "recursive");
    SlidingLsq lsq(p, {.window = window, .form = form, .sigma = sigma});
    SlidingLsq flagging(p, {.window = window, .form = form, .gaps = LsqGapPolicy::kFlag});
    const Eigen::MatrixXd h = lsq_design_matrix(oscillation_basis(p), p.dt, window);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, sigma);
    const ModelSignal signal{oscillation_basis(p), p.dt, 100.0, {900.0, 400.0}};
    std::vector<double> values;
    std::vector<bool> present;
    int gap_outputs = 0;
    for (long long n = 0; n < 200; ++n) {
      // A gap during the warm-up, a NaN, an Inf, an Inf in the last slot before the ring wraps (n = 79), a gap in
      // the slot of n = 60 once that has left (n = 100), and a burst of three.
      const bool gap = n == 5 || n == 60 || n == 61 || n == 79 || n == 100 || (n >= 120 && n < 123);
      const bool inf = n == 61 || n == 79;
      const double y =
          !gap ? signal.at(n) + noise(rng) : (inf ? std::numeric_limits<double>::infinity() : kNaN);
      values.push_back(gap ? 0.0 : y);
      present.push_back(!gap);
      const Estimate e = lsq.step(y), f = flagging.step(y);
      if (n < window - 1) {
        EXPECT_EQ(e.status, Status::kWarmup);
        EXPECT_EQ(lsq.gaps_in_window(), n >= 5 ? 1 : 0);
        continue;
      }
      const std::vector<double> y_window(values.end() - window, values.end());
      const std::vector<bool> p_window(present.end() - window, present.end());
      const bool any_gap = std::find(p_window.begin(), p_window.end(), false) != p_window.end();
      EXPECT_EQ(lsq.gaps_in_window(), std::count(p_window.begin(), p_window.end(), false));
      if (!any_gap) {
        EXPECT_EQ(e.status, Status::kOk) << "n = " << n;
        EXPECT_EQ(f.status, Status::kOk);
        continue;
      }
      ++gap_outputs;
      ASSERT_EQ(e.status, Status::kGap) << "n = " << n;
      const ReducedSolution reference = reduced_solution(h, y_window, p_window);
      EXPECT_LE(accelid::test::relative_difference(as_vector(e), reference.z), 1e-11);
      EXPECT_NEAR(e.alpha_p_std, sigma * std::sqrt(reference.g11), 1e-12 * e.alpha_p_std);
      EXPECT_GT(e.alpha_p_std, lsq.crlb());  // fewer samples, larger bound
      EXPECT_EQ(f.status, Status::kGap);
      EXPECT_TRUE(std::isnan(f.alpha_p) && std::isnan(f.alpha_c) && std::isnan(f.alpha_s));
    }
    // The warm-up gap (n = 5) is in the first full window (outputs 39..44); 60, 61, 79, 100 and 120..122 keep a
    // gap in view from output 60 to output 122 + K - 1 = 161.
    EXPECT_EQ(gap_outputs, (5 + 1) + (122 + window - 1 - 60 + 1));
  }
}

TEST(SlidingLsq, TracksAlphaPAtNyquistInEveryForm) {
  // w dt = pi: two samples per period. alpha_C is silent at the samples (lsq_coefficients.hpp), alpha_P and
  // alpha_S are not: a noise-free record gives alpha_P exactly and alpha_C = 0, in both forms and with a gap.
  const double xi = 0.005;
  const OscillatorParameters p{.omega0 = 0.1, .xi = xi, .dt = std::numbers::pi / std::sqrt(0.01 - xi * xi)};
  const double alpha_p = 250.0, amplitude = 800.0;
  const auto sample = [&](int n) {
    const double t = n * p.dt;
    return alpha_p + amplitude * std::exp(-xi * t) * std::cos(p.damped_rate() * t + 0.4);
  };
  for (const LsqForm form : {LsqForm::kDirect, LsqForm::kRecursive}) {
    SlidingLsq lsq(p, {.window = 21, .form = form, .sigma = 1.0});
    EXPECT_EQ(lsq.rank(), 2);
    int ok = 0, gap = 0;
    for (int n = 0; n < 80; ++n) {
      const Estimate e = lsq.step(n == 40 ? std::numeric_limits<double>::quiet_NaN() : sample(n));
      if (n < 20) {
        EXPECT_EQ(e.status, Status::kWarmup);
        continue;
      }
      ASSERT_TRUE(e.status == Status::kOk || e.status == Status::kGap) << "n = " << n;
      (e.status == Status::kOk ? ok : gap) += 1;
      EXPECT_NEAR(e.alpha_p, alpha_p, 1e-9 * amplitude) << "n = " << n;
      EXPECT_EQ(e.alpha_c, 0.0) << "n = " << n;
      // sigma ||l_P||: the std of the two-parameter fit, larger while the gap is in the window.
      EXPECT_GT(e.alpha_p_std, 0.0);
      EXPECT_LT(e.alpha_p_std, 1.0);
    }
    EXPECT_EQ(gap, 21);
    EXPECT_EQ(ok, 60 - 21);
  }
}

TEST(SlidingLsq, TooFewSamplesAreRankDeficient) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  // K = 3 with one gap leaves two samples for three unknowns.
  SlidingLsq tiny(p, {.window = 3, .sigma = 1.0});
  EXPECT_EQ(tiny.rank(), 3);
  EXPECT_EQ(tiny.step(1.0).status, Status::kWarmup);
  EXPECT_EQ(tiny.step(kNaN).status, Status::kWarmup);
  Estimate e = tiny.step(2.0);
  EXPECT_EQ(e.status, Status::kRankDeficient);
  EXPECT_TRUE(std::isnan(e.alpha_p) && std::isnan(e.alpha_c) && std::isnan(e.alpha_s) &&
              std::isnan(e.alpha_p_std));
  EXPECT_EQ(tiny.step(3.0).status, Status::kRankDeficient);  // the gap is still in the window
  EXPECT_EQ(tiny.step(4.0).status, Status::kOk);
  // K = 3 spanning 2e-6 rad of phase: the cosine is the offset to rounding; every full window reports it.
  SlidingLsq blind(OscillatorParameters{.omega0 = 0.1, .xi = 0.005, .dt = 1e-5}, {.window = 3});
  EXPECT_LT(blind.rank(), 3);
  for (int n = 0; n < 6; ++n) {
    e = blind.step(1.0 + n);
    EXPECT_EQ(e.status, n < 2 ? Status::kWarmup : Status::kRankDeficient);
    EXPECT_TRUE(std::isnan(e.alpha_p));
  }
  // With a gap in it too, whatever the gap policy: the window cannot be solved with or without the gap.
  for (const LsqGapPolicy gaps : {LsqGapPolicy::kRecompute, LsqGapPolicy::kFlag}) {
    for (const LsqForm form : {LsqForm::kDirect, LsqForm::kRecursive}) {
      SlidingLsq blind_gap(OscillatorParameters{.omega0 = 0.1, .xi = 0.005, .dt = 1e-5},
                           {.window = 3, .form = form, .gaps = gaps});
      for (int n = 0; n < 8; ++n) {
        e = blind_gap.step(n == 4 ? kNaN : 1.0 + n);
        EXPECT_EQ(e.status, n < 2 ? Status::kWarmup : Status::kRankDeficient) << "n = " << n;
        EXPECT_TRUE(std::isnan(e.alpha_p));
      }
    }
  }
}

TEST(SlidingLsq, ResetAfterGapsEqualsAFreshEstimator) {
  // Gaps in the first and the last slot of the ring (K = 10: n = 0 and 9, 19; K = 11: n = 0 and 10), a NaN and
  // an Inf, several wraps. After reset() an estimator that has seen other gaps must repeat a fresh one bit for bit.
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  const auto sample = [](int n) {
    if (n == 0 || n == 10 || n == 25) return kNaN;
    if (n == 9 || n == 19) return std::numeric_limits<double>::infinity();
    return std::sin(0.37 * n) + 0.01 * n;
  };
  for (const int window : {10, 11}) {
    for (const LsqForm form : {LsqForm::kDirect, LsqForm::kRecursive}) {
      SCOPED_TRACE(testing::Message()
                   << "K = " << window << (form == LsqForm::kDirect ? ", direct" : ", recursive"));
      SlidingLsq fresh(p, {.window = window, .form = form, .sigma = 1.0});
      SlidingLsq reused(p, {.window = window, .form = form, .sigma = 1.0});
      for (int n = 0; n < 37; ++n) reused.step(n % 7 == 3 ? kNaN : 2.0 * std::cos(0.2 * n));
      reused.reset();
      for (int n = 0; n < 80; ++n) {
        const Estimate a = fresh.step(sample(n)), b = reused.step(sample(n));
        ASSERT_EQ(a.status, b.status) << "n = " << n;
        for (const auto field :
             {&Estimate::alpha_p, &Estimate::alpha_c, &Estimate::alpha_s, &Estimate::alpha_p_std}) {
          const double x = a.*field, y = b.*field;
          EXPECT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << "n = " << n << ": " << x << " vs " << y;
        }
        EXPECT_EQ(fresh.gaps_in_window(), reused.gaps_in_window());
      }
      EXPECT_EQ(fresh.step(1.0).status, Status::kOk);  // the last gap (n = 25) has long left
    }
  }
}

TEST(SlidingLsq, WarmupAndReset) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  for (const LsqForm form : {LsqForm::kDirect, LsqForm::kRecursive}) {
    SlidingLsq lsq(p, {.window = 10, .form = form});
    std::vector<Estimate> first;
    for (int n = 0; n < 30; ++n) first.push_back(lsq.step(std::sin(0.37 * n) + 0.01 * n * n));
    for (int n = 0; n < 9; ++n) {
      EXPECT_EQ(first[n].status, Status::kWarmup);
      EXPECT_TRUE(std::isnan(first[n].alpha_p));
    }
    EXPECT_EQ(first[9].status, Status::kOk);
    lsq.reset();
    for (int n = 0; n < 30; ++n) {
      const Estimate e = lsq.step(std::sin(0.37 * n) + 0.01 * n * n);
      EXPECT_EQ(e.status, first[n].status);
      if (e.status == Status::kOk) EXPECT_EQ(e.alpha_p, first[n].alpha_p);  // same operations, same bits
    }
  }
}

#ifdef EIGEN_RUNTIME_NO_MALLOC
// No heap allocation in step() or reset(): warm-up, full windows, gaps (the QR path), rank deficiency, both
// forms. Results are collected into a fixed array and checked after the guard is lifted, because a failing
// gtest assertion itself allocates.
TEST(SlidingLsq, StepNeverAllocates) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.5};
  for (const LsqForm form : {LsqForm::kDirect, LsqForm::kRecursive}) {
    SlidingLsq lsq(p, {.window = 64, .form = form, .reanchor_period = 7, .sigma = 1.0});
    std::array<int, 6> status_count{};
    Eigen::internal::set_is_malloc_allowed(false);
    for (int round = 0; round < 2; ++round) {
      for (int n = 0; n < 400; ++n) {
        // Mostly data; a gap burst; then a stretch with more gaps than samples (rank deficient).
        const bool gap = n == 100 || (n >= 250 && n < 330 && n != 300);
        const Estimate e = lsq.step(gap ? kNaN : 3.0 * std::sin(0.05 * n) + 1.0);
        ++status_count[static_cast<int>(e.status)];
      }
      lsq.reset();
    }
    Eigen::internal::set_is_malloc_allowed(true);
    for (const Status s : {Status::kOk, Status::kWarmup, Status::kGap, Status::kRankDeficient}) {
      EXPECT_GT(status_count[static_cast<int>(s)], 0) << to_string(s);
    }
  }
}

// The guard the test above relies on is live: an allocation with it set aborts.
TEST(SlidingLsqDeathTest, MallocGuardFires) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(1000);
        v.setOnes();
        std::cerr << v.sum();
      },
      "");
}
#endif

TEST(SlidingLsq, InvalidOptionsAreRejectedWithTheirName) {
  const OscillatorParameters p{};
  auto message = [&](const SlidingLsqOptions& o, const OscillatorParameters& params) {
    try {
      SlidingLsq lsq(params, o);
    } catch (const std::invalid_argument& e) { return std::string(e.what()); }
    return std::string();
  };
  EXPECT_NE(message({.window = 2}, p).find("window"), std::string::npos);
  EXPECT_NE(message({.window = 0}, p).find(">= 3"), std::string::npos);
  EXPECT_NE(message({.window = -7}, p).find("window"), std::string::npos);
  EXPECT_NE(message({.window = 100, .reanchor_period = -1}, p).find("reanchor_period"), std::string::npos);
  EXPECT_NE(message({.window = 100, .sigma = 0.0}, p).find("sigma"), std::string::npos);
  EXPECT_NE(message({.window = 100, .sigma = -1.0}, p).find("sigma"), std::string::npos);
  EXPECT_NE(message({.window = 100, .sigma = std::numeric_limits<double>::infinity()}, p).find("sigma"),
            std::string::npos);
  EXPECT_NE(message({.window = 100, .rank_tolerance = 0.0}, p).find("rank_tolerance"), std::string::npos);
  EXPECT_NE(message({.window = 100, .rank_tolerance = 1.0}, p).find("(0, 1)"), std::string::npos);
  EXPECT_NE(message({.window = 100}, {.omega0 = 0.0}).find("omega0"), std::string::npos);
  EXPECT_EQ(message({.window = 3}, p), "");
}

TEST(SlidingLsq, WarnsWhenShorterThanOnePeriod) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};  // ~63 samples per period
  EXPECT_TRUE(SlidingLsq(p, {.window = 40}).shorter_than_period());
  EXPECT_FALSE(SlidingLsq(p, {.window = 64}).shorter_than_period());
  // The warning is about precision, not validity: the bound is inflated, as lsq_analysis reports.
  EXPECT_GT(SlidingLsq(p, {.window = 40, .sigma = 1.0}).crlb(), 1.0 / std::sqrt(40.0));
}

// docs/theory.md 3.2: the current-time amplitudes, converted to the absolute time axis, are the constant
// amplitudes that generated the signal, at every output.
TEST(SlidingLsq, AmplitudesOnTheAbsoluteAxisAreConstant) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.5};
  const ModelSignal signal{oscillation_basis(p), p.dt, -20.0, {1100.0, 300.0}};
  SlidingLsq lsq(p, {.window = 200});
  for (long long n = 0; n < 600; ++n) {
    const Estimate e = lsq.step(signal.at(n));
    if (e.status != Status::kOk) continue;
    const Vector2 absolute =
        amplitudes_at_absolute_origin(signal.basis, signal.time(n), {e.alpha_c, e.alpha_s});
    // e^{xi t_n} <= e^{1.5} amplifies the current-time rounding.
    EXPECT_LE(accelid::test::relative_difference(absolute, signal.absolute), 1e-11);
  }
}

TEST(SlidingLsq, WorksBehindTheRunTimeInterface) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  const std::unique_ptr<Estimator> erased =
      make_estimator<SlidingLsq>("lsq", p, SlidingLsqOptions{.window = 30});
  SlidingLsq concrete(p, {.window = 30});
  EXPECT_EQ(erased->name(), "lsq");
  for (int n = 0; n < 80; ++n) {
    const double y = 5.0 + std::cos(0.1 * n);
    const Estimate a = erased->step(y), b = concrete.step(y);
    EXPECT_EQ(a.status, b.status);
    if (b.status == Status::kOk) EXPECT_EQ(a.alpha_p, b.alpha_p);
  }
}

// docs/theory.md 2.5: with Q = 0 and a diffuse prior the Kalman filter is recursive least squares, so after K
// samples its estimate equals the sliding LSQ estimate of the first full window. The filter's own diffuse
// factor bounds the agreement at ~1e-9 relative (kalman_filter.hpp).
TEST(SlidingLsq, EqualsTheDiffuseKalmanFilterOnTheSameSamples) {
  const std::uint64_t seed = accelid::test::test_seed(2005);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const int window = 1257;
  SlidingLsq lsq(p, {.window = window});
  KalmanFilter kalman(p, {.sigma = 1.0, .diffuse = true});
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const ModelSignal signal{oscillation_basis(p), p.dt, 12.0, {1500.0, -800.0}};
  Estimate from_lsq, from_kalman;
  for (long long n = 0; n < window; ++n) {
    const double y = signal.at(n) + noise(rng);
    from_lsq = lsq.step(y);
    from_kalman = kalman.step(y);
  }
  ASSERT_EQ(from_lsq.status, Status::kOk);
  const Vector3 z = as_vector(from_lsq);
  EXPECT_LE((as_vector(from_kalman) - z).cwiseAbs().maxCoeff() / z.cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(from_kalman.alpha_p, from_lsq.alpha_p, 1e-6);  // docs/theory.md 2.5: to 1e-6 arcsec
}

// The consistency test's prediction with the ramp term (consistency_monitor.hpp, "Ramps") is the one-step
// prediction of the least-squares fit with a fourth column, the window's times: a second formulation by pivoted
// QR of H4 = [H, tau] on the same windows, at the first tested sample and after the first moment has slid and
// been recomputed, in both forms, with an offset of 1e5 (the survey's element reads ~1e5 arcsec).
TEST(SlidingLsq, ConsistencyPredictionIsTheFitWithASlopeColumn) {
  const std::uint64_t seed = accelid::test::test_seed(2011);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const int window = 629;
  const OscillationBasis basis = oscillation_basis(p);
  Eigen::MatrixXd h4(window, 4);
  h4.leftCols<3>() = lsq_design_matrix(basis, p.dt, window);
  for (int j = 0; j < window; ++j) h4(j, 3) = static_cast<double>(j - (window - 1));
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(h4);
  Eigen::Vector4d next;
  next << 1.0, basis.at(p.dt)(0), basis.at(p.dt)(1), 1.0;
  // var(e) / sigma^2 = 1 + h4^T (H4^T H4)^{-1} h4 = 1 + ||R^{-T} P^T h4||^2.
  Eigen::Vector4d v = qr.colsPermutation().transpose() * next;
  qr.matrixR().topLeftCorner<4, 4>().triangularView<Eigen::Upper>().transpose().solveInPlace(v);
  const double factor = 1.0 + v.squaredNorm();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const ModelSignal signal{basis, p.dt, 1e5, {40.0, -25.0}};
  const int n_samples = 3 * window + 17;
  std::vector<double> y(static_cast<std::size_t>(n_samples));
  for (int n = 0; n < n_samples; ++n) y[static_cast<std::size_t>(n)] = signal.at(n) + 0.003 * n + noise(rng);
  for (const LsqForm form : {LsqForm::kDirect, LsqForm::kRecursive}) {
    SlidingLsq lsq(p, {.window = window, .form = form, .sigma = 2.0});
    EXPECT_NEAR(lsq.prediction_variance_factor(), factor, 1e-12 * factor);
    int checked = 0;
    for (int n = 0; n < n_samples; ++n) {
      const Estimate e = lsq.step(y[static_cast<std::size_t>(n)]);
      if (n < window) continue;
      const Eigen::Map<const Eigen::VectorXd> previous(y.data() + n - window, window);
      const double predicted = next.dot(qr.solve(Eigen::VectorXd(previous)));
      const double error = y[static_cast<std::size_t>(n)] - predicted;
      // nis = e^2 / (sigma^2 factor); the error is O(1), the samples 1e5: agreement to ~1e-8 of the error.
      ASSERT_NEAR(std::sqrt(e.nis * 4.0 * factor), std::abs(error), 1e-7) << "sample " << n;
      ++checked;
    }
    EXPECT_EQ(checked, n_samples - window);
  }
}

// A ramp of alpha_P of 0.5" per period-long window (the survey's anomaly flanks) against sigma 1": the estimate
// follows it with the centroid's delay, as documented, so the rows stay ok (without the ramp term the prediction
// sat 0.25" off and the whiteness test flagged them); the same ramp with a 1" harmonic at 7.85 w0, which the
// model lacks, is still flagged.
TEST(SlidingLsq, ARampOfAlphaPIsNotAMismatchButAHarmonicStillIs) {
  const std::uint64_t seed = accelid::test::test_seed(2012);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const int window = 629;
  const double slope = 0.5 / (window * p.dt);  // arcsec/s
  const ModelSignal signal{oscillation_basis(p), p.dt, 100.0, {30.0, -20.0}};
  const int n_samples = 30000;
  test::expect_ramp_passes_and_harmonic_is_flagged(
      [&] { return SlidingLsq(p, {.window = window, .sigma = 1.0}); }, [&](int n) { return signal.at(n); },
      p.dt, p.omega0, slope, n_samples, 1258, seed);
}

// The first complete window has no prediction to test it: its own residuals do, r^T r / sigma^2 ~ chi^2(K - 3)
// under the model. At alarm_rate a the share of runs whose first row is flagged is binomial(runs, a) on
// model records (bound: 4 sd); a frequency 5 % off, which the window's fit cannot absorb, is flagged in every run.
TEST(SlidingLsq, TheFirstWindowIsTestedByItsResiduals) {
  const std::uint64_t seed = accelid::test::test_seed(2013);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const int window = 629;
  const double rate = 0.05;
  const int runs = 400;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const ModelSignal signal{oscillation_basis(p), p.dt, 3.0, {30.0, -20.0}};
  const ModelSignal detuned{
      oscillation_basis({.omega0 = 0.105, .xi = 0.005, .dt = 0.1}), p.dt, 3.0, {30.0, -20.0}};
  int flagged = 0, detuned_flagged = 0;
  for (int run = 0; run < runs; ++run) {
    SlidingLsq lsq(p, {.window = window, .sigma = 1.0, .alarm_rate = rate});
    SlidingLsq off(p, {.window = window, .sigma = 1.0, .alarm_rate = rate});
    Estimate e, d;
    for (int n = 0; n < window; ++n) {
      e = lsq.step(signal.at(n) + noise(rng));
      d = off.step(detuned.at(n) + noise(rng));
    }
    ASSERT_TRUE(e.status == Status::kOk || e.status == Status::kModelMismatch) << to_string(e.status);
    ASSERT_TRUE(std::isnan(e.nis)) << "the first row has no prediction";
    flagged += e.status == Status::kModelMismatch;
    detuned_flagged += d.status == Status::kModelMismatch;
  }
  const double sd = std::sqrt(runs * rate * (1.0 - rate));
  std::cout << "first rows flagged: " << flagged << " of " << runs << " (expected " << runs * rate << " +- "
            << sd << "); detuned: " << detuned_flagged << "\n";
  EXPECT_NEAR(flagged, runs * rate, 4.0 * sd);
  EXPECT_EQ(detuned_flagged, runs);
}

}  // namespace
}  // namespace accelid
