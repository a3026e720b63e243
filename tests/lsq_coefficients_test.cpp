// Tests of lsq_coefficients.hpp and lsq_analysis.hpp: the closed forms of docs/theory.md 3.1-3.4 against the QR
// coefficients, a second numerical formulation (SVD pseudo-inverse), and the analysis helpers.
#include "accelid/estimate/lsq/lsq_coefficients.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/estimate/lsq/lsq_analysis.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kPi = std::numbers::pi;

struct WindowCase {
  const char* name;
  OscillatorParameters params;
  int window;
};

// Stable damped (2 periods, and a non-whole window), undamped, coarse sampling, and the unstable equilibrium.
std::vector<WindowCase> window_cases() {
  return {
      {"stable_2_periods", {.omega0 = 0.1, .xi = 0.005, .dt = 0.1}, 1257},
      {"stable_0.8_periods", {.omega0 = 0.1, .xi = 0.005, .dt = 0.1}, 500},
      {"undamped_1.96_periods", {.omega0 = 0.1, .xi = 0.0, .dt = 0.1}, 1231},
      {"coarse_0.64_periods", {.omega0 = 0.1, .xi = 0.005, .dt = 1.0}, 40},
      {"unstable", {.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = Equilibrium::kUnstable}, 200},
  };
}

// The pseudo-inverse by SVD, V S^-1 U^T: a second formulation, independent of the pivoted QR.
Eigen::MatrixXd svd_pseudo_inverse(const Eigen::MatrixXd& h) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(h, Eigen::ComputeThinU | Eigen::ComputeThinV);
  return svd.matrixV() * svd.singularValues().cwiseInverse().asDiagonal() * svd.matrixU().transpose();
}

double condition_number(const Eigen::MatrixXd& h) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(h);
  return svd.singularValues()(0) / svd.singularValues()(2);
}

// A design matrix whose time origin is moved by `origin_shift`: rows [1, b(tau_j + origin_shift)].
Eigen::MatrixXd shifted_design(const OscillationBasis& basis, double dt, int window, double origin_shift) {
  Eigen::MatrixXd h(window, 3);
  for (int j = 0; j < window; ++j) {
    const double tau = static_cast<double>(j - window + 1) * dt + origin_shift;
    h(j, 0) = 1.0;
    h.block<1, 2>(j, 1) = basis.at(tau).transpose();
  }
  return h;
}

// docs/theory.md 3.1's geometric-sum closed form, rewritten for our current-time origin. With m = K-1-j the local
// time is tau = -m dt, so e^{(lambda + i mu) tau} = b_S + i b_C = z^m with z = e^{-(lambda + i mu) dt}:
//     C1 + i S1 = sum b_S + i sum b_C = (1 - z^K) / (1 - z)
//     E2 = sum e^{2 lambda tau} = (1 - r^K) / (1 - r),  r = e^{-2 lambda dt}   (= K when lambda = 0)
//     Q2 = sum e^{2 lambda tau} e^{2 i mu tau} = (1 - z^{2K}) / (1 - z^2)
//     ss = (E2 - Re Q2)/2, cc = (E2 + Re Q2)/2, sc = Im Q2 / 2
//     G = [[K, S1, C1], [S1, ss, sc], [C1, sc, cc]],   L = adj(G) H^T / det G.
// The adjugate is written out (the 3 x 3 cofactors), as docs/theory.md does for g11, g12, g13.
Eigen::MatrixXd closed_form_coefficients(const OscillationBasis& basis, double dt, int window) {
  using Complex = std::complex<double>;
  const double k = static_cast<double>(window);
  const Complex z = std::exp(-Complex(basis.lambda, basis.rate) * dt);
  const Complex first = (1.0 - std::pow(z, window)) / (1.0 - z);
  const double r = std::exp(-2.0 * basis.lambda * dt);
  const double e2 = basis.lambda == 0.0 ? k : (1.0 - std::pow(r, k)) / (1.0 - r);
  const Complex q2 = (1.0 - std::pow(z, 2 * window)) / (1.0 - z * z);
  const double c1 = first.real(), s1 = first.imag();
  const double ss = (e2 - q2.real()) / 2.0, cc = (e2 + q2.real()) / 2.0, sc = q2.imag() / 2.0;
  Matrix3 g;
  g << k, s1, c1, s1, ss, sc, c1, sc, cc;
  Matrix3 adjugate;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      // Cofactor C_ji (adjugate = transpose of the cofactor matrix), cyclic index form.
      const int r0 = (j + 1) % 3, r1 = (j + 2) % 3, q0 = (i + 1) % 3, q1 = (i + 2) % 3;
      adjugate(i, j) = g(r0, q0) * g(r1, q1) - g(r0, q1) * g(r1, q0);
    }
  }
  const double det = g.row(0).dot(adjugate.col(0));
  return adjugate * lsq_design_matrix(basis, dt, window).transpose() / det;
}

TEST(LsqCoefficients, EqualTheSvdPseudoInverse) {
  for (const auto& c : window_cases()) {
    SCOPED_TRACE(c.name);
    const auto basis = oscillation_basis(c.params);
    const Eigen::MatrixXd h = lsq_design_matrix(basis, c.params.dt, c.window);
    const LsqCoefficients lsq = lsq_coefficients(c.params, c.window);
    ASSERT_EQ(lsq.rank, 3);
    // Both are backward stable: each pseudo-inverse is within ~ K eps kappa(H) of the exact one (Golub &
    // Van Loan 5.3.8); 10x that covers the constants.
    const double tolerance = 10.0 * c.window * kEps * condition_number(h);
    EXPECT_LE(test::relative_difference(lsq.rows, svd_pseudo_inverse(h)), tolerance);
    // L H = I: in particular sum_j l_P,j = 1 (the first column of H is ones) and l_C, l_S sum to 0.
    EXPECT_LE((lsq.rows * h - Matrix3::Identity()).cwiseAbs().maxCoeff(), tolerance);
  }
}

TEST(LsqCoefficients, EqualTheGeometricSumClosedForm) {
  for (const auto& c : window_cases()) {
    if (c.params.equilibrium == Equilibrium::kUnstable)
      continue;  // docs/theory.md 3.1's sums are trigonometric
    SCOPED_TRACE(c.name);
    const auto basis = oscillation_basis(c.params);
    const LsqCoefficients lsq = lsq_coefficients(c.params, c.window);
    const Eigen::MatrixXd closed = closed_form_coefficients(basis, c.params.dt, c.window);
    // The sums (1 - z^K)/(1 - z) lose log10(1/|1 - z|) digits to cancellation (|1 - z| ~ w dt) and the
    // adjugate multiplies relative errors by cond(H)^2 = cond(G): tolerance 10 K eps cond(G) / (w dt).
    const Eigen::MatrixXd h = lsq_design_matrix(basis, c.params.dt, c.window);
    const double cond_g = std::pow(condition_number(h), 2);
    const double tolerance = 10.0 * c.window * kEps * cond_g / (basis.rate * c.params.dt);
    EXPECT_LE(test::relative_difference(lsq.rows, closed), tolerance);
  }
}

// Whole periods, xi = 0 (K w dt = 2 pi m). Over K equally spaced phases covering m whole turns,
// sum_j e^{i w tau_j} = 0 and sum_j e^{2 i w tau_j} = 0 (for 2 w dt not a multiple of 2 pi), whatever the
// origin of tau. So the columns of H are orthogonal with H^T H = diag(K, K/2, K/2), and L = (H^T H)^{-1} H^T:
//     l_P,j = 1/K,   l_C,j = (2/K) sin(w tau_j),   l_S,j = (2/K) cos(w tau_j),   tau_j = (j - K + 1) dt,
// the docs/theory.md 3.1 forms with our current-time origin (docs/theory.md's t_j = j dt is tau_j + K dt).
TEST(LsqCoefficients, WholePeriodsUndampedAreAMovingAverageAndAQuadratureFilter) {
  for (const int window : {20, 40, 61, 126}) {
    for (const int periods : {1, 2, 3}) {
      SCOPED_TRACE("K = " + std::to_string(window) + ", m = " + std::to_string(periods));
      const double omega0 = 0.1;
      const OscillatorParameters p{
          .omega0 = omega0, .xi = 0.0, .dt = 2.0 * kPi * periods / (window * omega0)};
      const LsqCoefficients lsq = lsq_coefficients(p, window);
      ASSERT_EQ(lsq.rank, 3);
      Eigen::MatrixXd expected(3, window);
      for (int j = 0; j < window; ++j) {
        const double tau = static_cast<double>(j - window + 1) * p.dt;
        expected.col(j) << 1.0 / window, 2.0 / window * std::sin(omega0 * tau),
            2.0 / window * std::cos(omega0 * tau);
      }
      // Rounding only (the identities are exact): K eps relative, with a factor 10 for the constants.
      EXPECT_LE(test::relative_difference(lsq.rows, expected), 10.0 * window * kEps);
      // The bound is then sigma / sqrt(K) exactly: docs/theory.md 3.1, K [(H^T H)^-1]_11 = 1.
      EXPECT_NEAR(lsq_inflation(lsq), 1.0, 10.0 * window * kEps);
    }
  }
}

TEST(LsqCoefficients, SumOfOffsetCoefficientsIsOne) {
  // Any window, whole or not, damped or not: L H = I applied to the column of ones.
  for (const auto& c : window_cases()) {
    SCOPED_TRACE(c.name);
    const LsqCoefficients lsq = lsq_coefficients(c.params, c.window);
    const double tolerance = 10.0 * c.window * kEps * lsq.rows.row(0).cwiseAbs().sum();
    EXPECT_NEAR(lsq.rows.row(0).sum(), 1.0, tolerance);
    EXPECT_NEAR(std::abs(lsq_frequency_response(lsq, c.params.dt, 0.0)), 1.0, tolerance);
  }
}

// docs/theory.md 3.2: l_P does not depend on the window's time origin (the span of {b_C, b_S} is shift
// invariant), while the amplitude rows rotate: amplitudes referred to origin o + d are M(d)^T a, so the
// coefficient rows for that origin are M(d)^T [l_C; l_S].
TEST(LsqCoefficients, OffsetRowIsIndependentOfTheWindowPosition) {
  for (const auto& c : window_cases()) {
    SCOPED_TRACE(c.name);
    const auto basis = oscillation_basis(c.params);
    const LsqCoefficients lsq = lsq_coefficients(c.params, c.window);
    const double window_s = c.window * c.params.dt;
    // The window-start origin of docs/theory.md 3.2 (d = -K dt), an arbitrary one, and one in the future.
    for (const double origin_shift : {-window_s, -0.37 * window_s, 0.5 * window_s}) {
      SCOPED_TRACE("origin shift = " + std::to_string(origin_shift));
      // Design with the origin at o + d: tau' = tau - d, i.e. basis evaluated at tau - d.
      const Eigen::MatrixXd h_shifted = shifted_design(basis, c.params.dt, c.window, -origin_shift);
      const Eigen::MatrixXd rows_shifted = svd_pseudo_inverse(h_shifted);
      const double tolerance = 10.0 * c.window * kEps * condition_number(h_shifted);
      EXPECT_LE(test::relative_difference(rows_shifted.row(0), lsq.rows.row(0)), tolerance);
      const Eigen::MatrixXd rotated = basis_shift(basis, origin_shift).transpose() * lsq.rows.bottomRows(2);
      EXPECT_LE(test::relative_difference(rows_shifted.bottomRows(2), rotated), tolerance);
    }
  }
}

// docs/theory.md 3.3: sqrt(K g11) for xi = 0 and 20 samples per period. Cauchy-Schwarz with sum l_P = 1 gives
// ||l_P||^2 >= 1/K, with equality iff l_P is constant, which happens for whole periods; so the inflation is 1
// at 1 and >= 2 whole periods and > 1 otherwise. The table's printed values (3 significant digits) are
// cross-checked to half a unit of their last digit: they come from the team's independent numpy check.
TEST(LsqAnalysis, InflationTableOfModelSection33) {
  const double omega0 = 0.1;
  const OscillatorParameters p{.omega0 = omega0, .xi = 0.0, .dt = 2.0 * kPi / (20.0 * omega0)};
  for (const int window : {20, 40, 60, 100, 200}) {
    SCOPED_TRACE("K = " + std::to_string(window));
    EXPECT_NEAR(lsq_inflation(lsq_coefficients(p, window)), 1.0, 10.0 * window * kEps);
  }
  struct Row {
    int window;
    double printed;
    double half_unit;
  };
  for (const Row row : {Row{5, 11.4, 0.05}, Row{10, 2.34, 0.005}, Row{15, 1.14, 0.005}, Row{25, 1.03, 0.005},
                        Row{30, 1.05, 0.005}}) {
    SCOPED_TRACE("K = " + std::to_string(row.window));
    const double inflation = lsq_inflation(lsq_coefficients(p, row.window));
    EXPECT_GT(inflation, 1.0 + 1e-6);
    EXPECT_NEAR(inflation, row.printed, row.half_unit);
  }
}

TEST(LsqAnalysis, CrlbIsSigmaTimesTheNoiseGain) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  const LsqCoefficients lsq = lsq_coefficients(p, 40);
  // Second formulation: sigma sqrt([(H^T H)^-1]_11) from an LDLT solve of the normal matrix.
  const Eigen::MatrixXd h = lsq_design_matrix(oscillation_basis(p), p.dt, 40);
  const Matrix3 gram = h.transpose() * h;
  const Vector3 g1 = gram.ldlt().solve(Vector3::UnitX());
  const double sigma = 1.7;
  EXPECT_NEAR(lsq_crlb(lsq, sigma), sigma * std::sqrt(g1(0)), 1e-10 * sigma * std::sqrt(g1(0)));
  EXPECT_NEAR(lsq.unit_covariance()(0, 0), g1(0), 1e-10 * g1(0));
}

// The output filters annihilate the model's own oscillation and pass the amplitude they estimate:
// with s = lambda + i mu, e^{s tau} = b_S + i b_C, so H_P(s) = 0, H_C(s) = i, H_S(s) = 1 (and H_P(0) = 1).
// Near the unstable equilibrium the rates are real, e^{(lambda +/- nu) tau} = b_S +/- b_C.
TEST(LsqAnalysis, ResponseAtTheModelRatesIsExact) {
  using Complex = std::complex<double>;
  for (const auto& c : window_cases()) {
    SCOPED_TRACE(c.name);
    const auto basis = oscillation_basis(c.params);
    const LsqCoefficients lsq = lsq_coefficients(c.params, c.window);
    const Eigen::MatrixXd h = lsq_design_matrix(basis, c.params.dt, c.window);
    const double tolerance = 10.0 * c.window * kEps * condition_number(h) * lsq.rows.cwiseAbs().maxCoeff() *
        h.cwiseAbs().maxCoeff() * c.window;
    const double dt = c.params.dt;
    auto expect_response = [&](Complex s, Complex p_expected, Complex c_expected, Complex s_expected) {
      EXPECT_LE(std::abs(lsq_response(lsq, dt, s, LsqOutput::kAlphaP) - p_expected), tolerance);
      EXPECT_LE(std::abs(lsq_response(lsq, dt, s, LsqOutput::kAlphaC) - c_expected), tolerance);
      EXPECT_LE(std::abs(lsq_response(lsq, dt, s, LsqOutput::kAlphaS) - s_expected), tolerance);
    };
    expect_response(0.0, 1.0, 0.0, 0.0);
    if (basis.hyperbolic) {
      expect_response(basis.lambda + basis.rate, 0.0, 1.0, 1.0);
      expect_response(basis.lambda - basis.rate, 0.0, -1.0, 1.0);
    } else {
      expect_response({basis.lambda, basis.rate}, 0.0, Complex(0.0, 1.0), 1.0);
      // And the frequency response on the imaginary axis is exactly 0 at w only when undamped.
      if (basis.lambda == 0.0) EXPECT_LE(std::abs(lsq_frequency_response(lsq, dt, basis.rate)), tolerance);
    }
  }
}

// Whole periods, xi = 0: l_P = 1/K, so H_P(i W) is the Dirichlet kernel, |H_P| = |sin(K W dt/2)| / (K
// |sin(W dt/2)|), and at W = w (1 + eps) it is |sin(pi m eps)| / (K sin(pi (1+eps) m / K)) ~ |eps|
// (docs/theory.md 3.4's rule of thumb, independent of m), to relative order (pi m eps)^2/6 + |eps| + (pi m/K)^2/6.
TEST(LsqAnalysis, WholePeriodResponseIsTheDirichletKernel) {
  const double omega0 = 0.1;
  for (const int periods : {1, 2, 5}) {
    const int window = 126 * periods;
    SCOPED_TRACE("m = " + std::to_string(periods));
    const OscillatorParameters p{.omega0 = omega0, .xi = 0.0, .dt = 2.0 * kPi * periods / (window * omega0)};
    const LsqCoefficients lsq = lsq_coefficients(p, window);
    for (const double ratio : {0.3, 0.8, 0.95, 0.99, 1.01, 1.05, 1.2, 2.7}) {
      const double w = ratio * omega0;
      const double dirichlet =
          std::abs(std::sin(window * w * p.dt / 2.0)) / (window * std::abs(std::sin(w * p.dt / 2.0)));
      EXPECT_NEAR(std::abs(lsq_frequency_response(lsq, p.dt, w)), dirichlet, 100.0 * window * kEps);
      const double eps = ratio - 1.0;
      const double x = kPi * periods * eps, y = kPi * periods * (1.0 + eps) / window;
      if (std::abs(eps) <= 0.05) {
        const double relative_order = x * x / 6.0 + std::abs(eps) + y * y / 6.0;
        EXPECT_NEAR(dirichlet / std::abs(eps), 1.0, 1.01 * relative_order);
      }
    }
  }
}

TEST(LsqAnalysis, WindowLengthFromSecondsAndPeriods) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  EXPECT_EQ(lsq_window_from_seconds(p, 125.7), 1257);
  EXPECT_EQ(lsq_window_from_seconds(p, 0.3), 3);
  const double samples_per_period = 2.0 * kPi / (p.damped_rate() * p.dt);
  for (const double periods : {0.5, 1.0, 2.0, 2.5}) {
    EXPECT_EQ(lsq_window_from_periods(p, periods),
              static_cast<int>(std::lround(periods * samples_per_period)));
  }
  const int one_period = lsq_window_from_periods(p, 1.0);
  EXPECT_NEAR(lsq_window_periods(p, one_period), 1.0, 0.5 / samples_per_period);
  EXPECT_TRUE(lsq_window_shorter_than_period(p, one_period - 2));
  EXPECT_FALSE(lsq_window_shorter_than_period(p, one_period + 1));

  auto message = [](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) { return std::string(e.what()); }
    return std::string();
  };
  EXPECT_NE(message([&] { lsq_window_from_seconds(p, 0.2); }).find("window_s"), std::string::npos);
  EXPECT_NE(message([&] { lsq_window_from_seconds(p, kNaN); }).find(">= 3"), std::string::npos);
  EXPECT_NE(message([&] { lsq_window_from_periods(p, 0.0); }).find("window_periods"), std::string::npos);
  OscillatorParameters unstable = p;
  unstable.equilibrium = Equilibrium::kUnstable;
  EXPECT_NE(message([&] { lsq_window_from_periods(unstable, 2.0); }).find("window_periods"),
            std::string::npos);
  EXPECT_FALSE(lsq_window_shorter_than_period(unstable, 10));
}

TEST(LsqAnalysis, SummaryCollectsTheWindowFacts) {
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  const LsqCoefficients lsq = lsq_coefficients(p, 40);
  const LsqWindowSummary s = summarise_lsq_window(p, lsq);
  EXPECT_EQ(s.window, 40);
  EXPECT_DOUBLE_EQ(s.seconds, 40.0);
  EXPECT_DOUBLE_EQ(s.periods, lsq_window_periods(p, 40));
  EXPECT_TRUE(s.shorter_than_period);
  EXPECT_EQ(s.rank, 3);
  EXPECT_DOUBLE_EQ(s.noise_gain, lsq.noise_gain());
  EXPECT_DOUBLE_EQ(s.inflation, lsq_inflation(lsq));
  EXPECT_NEAR(s.sum_l_p, 1.0, 1e-12);
  EXPECT_GT(s.condition, 1.0);
}

// Amplitudes referred to origin o describe alpha_ZM(o + tau) = a . b(tau); re-referred to o + d by
// shift_amplitude_origin they must describe the same curve: a . b(tau) = a' . b(tau - d).
TEST(LsqAnalysis, AmplitudeOriginShiftDescribesTheSameOscillation) {
  const std::uint64_t seed = test::test_seed(20240604);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (const auto& c : window_cases()) {
    SCOPED_TRACE(c.name);
    const auto basis = oscillation_basis(c.params);
    for (int trial = 0; trial < 20; ++trial) {
      const Vector2 a(1800.0 * uniform(rng), 1800.0 * uniform(rng));
      const double d = 30.0 * uniform(rng);
      const Vector2 shifted = shift_amplitude_origin(basis, a, d);
      for (const double tau : {-20.0, -3.3, 0.0, 7.1}) {
        const double before = a.dot(basis.at(tau)), after = shifted.dot(basis.at(tau - d));
        EXPECT_NEAR(after, before, 1e-12 * 1800.0 * std::exp(std::abs(basis.lambda * d) + basis.rate * 60.0));
      }
      // Shifting back recovers the amplitudes.
      EXPECT_LE(test::relative_difference(shift_amplitude_origin(basis, shifted, -d), a),
                1e-13 * std::exp(4.0));
    }
  }
  // docs/theory.md 3.2 written out: window start tau on the absolute clock, stable equilibrium.
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const auto basis = oscillation_basis(p);
  const double w = p.damped_rate(), xi = p.xi, tau = 47.3;
  const Vector2 absolute(1200.0, -700.0);
  const Vector2 local(
      std::exp(-xi * tau) * (absolute(0) * std::cos(w * tau) - absolute(1) * std::sin(w * tau)),
      std::exp(-xi * tau) * (absolute(0) * std::sin(w * tau) + absolute(1) * std::cos(w * tau)));
  EXPECT_LE(test::relative_difference(shift_amplitude_origin(basis, absolute, tau), local), 4.0 * kEps);
  // The named conversions are the shifts -K dt and -t_now.
  EXPECT_EQ(amplitudes_at_window_start(basis, p.dt, 1257, local),
            shift_amplitude_origin(basis, local, -125.7));
  EXPECT_EQ(amplitudes_at_absolute_origin(basis, 600.0, local), shift_amplitude_origin(basis, local, -600.0));
}

TEST(LsqCoefficients, AtNyquistTheSilentSineIsDroppedAndAlphaPIsSeparable) {
  // w dt = pi: the sine column vanishes at every sample, so alpha_C does not enter the samples; alpha_P and
  // alpha_S remain identifiable (y_j = alpha_P + alpha_S e^{lambda tau_j} (-1)^j). A second formulation: the
  // QR least squares of the two-column H = [1, b_S] must give the same rows.
  for (const double xi : {0.0, 0.01}) {
    const OscillatorParameters nyquist{.omega0 = 0.1, .xi = xi, .dt = kPi / std::sqrt(0.01 - xi * xi)};
    const int window = 11;
    const LsqCoefficients lsq = lsq_coefficients(nyquist, window);
    EXPECT_EQ(lsq.rank, 2);
    EXPECT_EQ(lsq.silent_column, 1);
    EXPECT_TRUE(lsq.separable());
    EXPECT_FALSE(lsq.full_rank());
    EXPECT_EQ(lsq.rows.row(1).cwiseAbs().maxCoeff(), 0.0);
    Eigen::MatrixXd h2(window, 2);
    const OscillationBasis basis = oscillation_basis(nyquist);
    for (int j = 0; j < window; ++j) {
      h2(j, 0) = 1.0;
      h2(j, 1) = basis.at(static_cast<double>(j - window + 1) * nyquist.dt)(1);
    }
    const Eigen::MatrixXd reference =
        h2.colPivHouseholderQr().solve(Eigen::MatrixXd::Identity(window, window));
    EXPECT_LE((lsq.rows.row(0) - reference.row(0)).cwiseAbs().maxCoeff(), 64.0 * kEps);
    EXPECT_LE((lsq.rows.row(2) - reference.row(1)).cwiseAbs().maxCoeff(), 64.0 * kEps);
    // L H = I on the identifiable columns, and the DC gain is 1.
    EXPECT_NEAR(lsq.rows.row(0).sum(), 1.0, 64.0 * kEps);
  }
  // w dt = 2 pi (one sample per period): the cosine is the constant at every sample; alpha_P is lost.
  const OscillatorParameters once{.omega0 = 0.1, .xi = 0.0, .dt = 2.0 * kPi / 0.1};
  const LsqCoefficients aliased = lsq_coefficients(once, 10);
  EXPECT_LT(aliased.rank, 3);
  EXPECT_FALSE(aliased.separable());
  EXPECT_EQ(aliased.rows.cwiseAbs().maxCoeff(), 0.0);
  // A tiny window: 3 samples spanning 2e-6 rad of phase cannot tell the cosine from the offset
  // (rcond ~ (w dt)^2 / 10 ~ 1e-13, far below kDefaultRankTolerance).
  const OscillatorParameters fast{.omega0 = 0.1, .xi = 0.005, .dt = 1e-5};
  EXPECT_LT(lsq_coefficients(fast, 3).rank, 3);
  // The same window with enough phase is fine.
  EXPECT_EQ(lsq_coefficients(OscillatorParameters{.omega0 = 0.1, .xi = 0.005, .dt = 1.0}, 3).rank, 3);
}

TEST(LsqCoefficients, InvalidWindowIsRejected) {
  const OscillatorParameters p{};
  for (const int window : {2, 0, -5}) {
    try {
      (void)lsq_coefficients(p, window);
      ADD_FAILURE() << "window " << window << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("window"), std::string::npos);
      EXPECT_NE(std::string(e.what()).find(">= 3"), std::string::npos);
    }
  }
  // Near the unstable equilibrium cosh(nu tau) overflows over (nu + xi) K dt > ~710.
  const OscillatorParameters unstable{
      .omega0 = 0.1, .xi = 0.005, .dt = 1.0, .equilibrium = Equilibrium::kUnstable};
  EXPECT_THROW((void)lsq_coefficients(unstable, 10000), std::invalid_argument);
  EXPECT_NO_THROW((void)lsq_coefficients(unstable, 100));
  EXPECT_THROW((void)lsq_coefficients(oscillation_basis(p), 0.0, 10), std::invalid_argument);
  EXPECT_THROW((void)lsq_coefficients(p, 10, 0.0), std::invalid_argument);
  EXPECT_THROW((void)lsq_coefficients(p, 10, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace accelid
