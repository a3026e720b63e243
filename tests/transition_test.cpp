// Tests of model/transition.hpp: A, C, the closed-form Phi (against Eigen's matrix exponential and the
// explicit elements of docs/theory.md 2.2/2.3), the series (13) and its truncation table, and the amplitude basis.
#include "accelid/model/transition.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "test_util.hpp"

namespace accelid {
namespace {

constexpr StateModel kModels[] = {StateModel::kOde, StateModel::kPrecession, StateModel::kPrecessionAzimuth};
constexpr Equilibrium kEquilibria[] = {Equilibrium::kStable, Equilibrium::kUnstable};

// Parameter sets spanning the configurations of docs/theory.md 4.2 and the corners of the closed form:
// undamped, light and heavy damping, near-critical damping (w = 0.014 w0), long steps (w dt = 1), the slow
// element, and (unstable only) over-damping.
struct Case {
  OscillatorParameters p;
  bool unstable_only = false;
};
std::vector<Case> parameter_sets() {
  return {
      {{.omega0 = 0.1, .xi = 0.005, .dt = 0.1}},
      {{.omega0 = 0.1, .xi = 0.0, .dt = 0.1}},
      {{.omega0 = 0.1, .xi = 0.005, .dt = 1.0}},
      {{.omega0 = 1.3, .xi = 0.2, .dt = 0.05}},
      {{.omega0 = 2.0 * 3.14159265358979 / 480.0, .xi = 0.002, .dt = 0.5}},
      {{.omega0 = 0.1, .xi = 0.09999, .dt = 0.1}},
      {{.omega0 = 0.2, .xi = 0.02, .dt = 5.0}},
      {{.omega0 = 0.1, .xi = 0.3, .dt = 0.1}, true},
  };
}

OscillatorParameters with(OscillatorParameters p, Equilibrium e) {
  p.equilibrium = e;
  return p;
}

std::string label(StateModel m, const OscillatorParameters& p) {
  return std::string(to_string(m)) + " " + std::string(to_string(p.equilibrium)) +
      " w0=" + std::to_string(p.omega0) + " xi=" + std::to_string(p.xi) + " dt=" + std::to_string(p.dt);
}

TEST(Transition, ClosedFormMatchesMatrixExponential) {
  // Eigen's MatrixExponential (scaling and squaring with a Pade approximant) is an independent formulation.
  // 1e-12 relative to the largest element is the requirement; both are accurate to ~1e-15.
  for (const Case& c : parameter_sets()) {
    for (Equilibrium e : kEquilibria) {
      if (c.unstable_only && e == Equilibrium::kStable) continue;
      const OscillatorParameters p = with(c.p, e);
      for (StateModel m : kModels) {
        SCOPED_TRACE(label(m, p));
        const Matrix3 reference = (continuous_matrix(m, p) * p.dt).exp();
        const Matrix3 closed = transition_closed_form(m, p);
        EXPECT_LE(test::relative_difference(closed, reference), 1e-12) << closed << "\nvs\n" << reference;
        EXPECT_EQ(transition_matrix(m, p), closed);
      }
    }
  }
}

TEST(Transition, UndampedIsThePurelyTrigonometricAndHyperbolicForm) {
  // docs/theory.md 2.2, the probable (15): xi = 0 written out.
  const double w0 = 0.1, dt = 0.7;
  const double c = std::cos(w0 * dt), s = std::sin(w0 * dt);
  const double ch = std::cosh(w0 * dt), sh = std::sinh(w0 * dt);
  Matrix3 phi_n, phi_s;
  phi_n << c, s / w0, 1 - c, -w0 * s, c, w0 * s, 0, 0, 1;
  phi_s << ch, sh / w0, 1 - ch, w0 * sh, ch, -w0 * sh, 0, 0, 1;
  const OscillatorParameters p{.omega0 = w0, .xi = 0.0, .dt = dt};
  EXPECT_LE(test::relative_difference(transition_closed_form(StateModel::kOde, p), phi_n), 1e-15);
  EXPECT_LE(test::relative_difference(
                transition_closed_form(StateModel::kOde, with(p, Equilibrium::kUnstable)), phi_s),
            1e-15);
}

TEST(Transition, DampedClosedFormMatchesModelElements) {
  // docs/theory.md 2.2 (p11..p22, ordering (a)) and 2.3 (explicit elements with d_a = 2 xi, d_b = 0,
  // w_p = w_h = w0 after the rescaling of beta).
  const double w0 = 0.1, xi = 0.005, dt = 0.3;
  const double env = std::exp(-xi * dt);
  const double w = std::sqrt(w0 * w0 - xi * xi), nu = std::sqrt(w0 * w0 + xi * xi);
  const double c = std::cos(w * dt), s = std::sin(w * dt);
  const double ch = std::cosh(nu * dt), sh = std::sinh(nu * dt);
  const OscillatorParameters pn{.omega0 = w0, .xi = xi, .dt = dt};
  const OscillatorParameters ps = with(pn, Equilibrium::kUnstable);
  {
    const double p11 = env * (c + xi / w * s), p12 = env * s / w, p21 = -env * w0 * w0 / w * s,
                 p22 = env * (c - xi / w * s);
    Matrix3 expected;
    expected << p11, p12, 1 - p11, p21, p22, -p21, 0, 0, 1;
    EXPECT_LE(test::relative_difference(transition_closed_form(StateModel::kOde, pn), expected), 1e-14);
  }
  {
    const double p11 = env * (ch + xi / nu * sh), p12 = env * sh / nu, p21 = env * w0 * w0 / nu * sh,
                 p22 = env * (ch - xi / nu * sh);
    Matrix3 expected;
    expected << p11, p12, 1 - p11, p21, p22, -p21, 0, 0, 1;
    EXPECT_LE(test::relative_difference(transition_closed_form(StateModel::kOde, ps), expected), 1e-14);
  }
  {
    // N: tau = -xi, Phi11 = E[cos + (d_b - d_a)/2 sin/w], Phi13 = E w_p sin/w, Phi31 = -E w_h sin/w.
    Matrix3 expected = Matrix3::Zero();
    expected(0, 0) = env * (c - xi * s / w);
    expected(0, 2) = env * w0 * s / w;
    expected(2, 0) = -env * w0 * s / w;
    expected(2, 2) = env * (c + xi * s / w);
    expected(1, 1) = 1.0;
    EXPECT_LE(test::relative_difference(transition_closed_form(StateModel::kPrecessionAzimuth, pn), expected),
              1e-14);
  }
  {
    // S: tau = (d_a - d_b)/2 = +xi (anti-damped), nu = sqrt(xi^2 + w_p w_h).
    const double grow = std::exp(xi * dt);
    Matrix3 expected = Matrix3::Zero();
    expected(0, 0) = grow * (ch + xi * sh / nu);
    expected(0, 2) = grow * w0 * sh / nu;
    expected(2, 0) = grow * w0 * sh / nu;
    expected(2, 2) = grow * (ch - xi * sh / nu);
    expected(1, 1) = 1.0;
    EXPECT_LE(test::relative_difference(transition_closed_form(StateModel::kPrecessionAzimuth, ps), expected),
              1e-14);
  }
  {
    // Damping in tilt (d_a = 0, d_b = 2 xi), N: tau = -xi, Phi11 = E[cos + xi sin/w], Phi13 = E w_p sin/w,
    // Phi31 = -E w_h sin/w, Phi33 = E[cos - xi sin/w].
    Matrix3 expected = Matrix3::Zero();
    expected(0, 0) = env * (c + xi * s / w);
    expected(0, 2) = env * w0 * s / w;
    expected(2, 0) = -env * w0 * s / w;
    expected(2, 2) = env * (c - xi * s / w);
    expected(1, 1) = 1.0;
    EXPECT_LE(test::relative_difference(transition_closed_form(StateModel::kPrecession, pn), expected),
              1e-14);
  }
  {
    // Damping in tilt, S: tau = -xi (damped, as equation (1)), nu = sqrt(xi^2 + w_p w_h).
    Matrix3 expected = Matrix3::Zero();
    expected(0, 0) = env * (ch + xi * sh / nu);
    expected(0, 2) = env * w0 * sh / nu;
    expected(2, 0) = env * w0 * sh / nu;
    expected(2, 2) = env * (ch - xi * sh / nu);
    expected(1, 1) = 1.0;
    EXPECT_LE(test::relative_difference(transition_closed_form(StateModel::kPrecession, ps), expected),
              1e-14);
  }
}

TEST(Transition, MatricesHaveThePapersStructure) {
  const OscillatorParameters pn{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const OscillatorParameters ps = with(pn, Equilibrium::kUnstable);
  EXPECT_EQ(measurement_row(StateModel::kOde), RowVector3(1, 0, 0));
  EXPECT_EQ(measurement_row(StateModel::kPrecession), RowVector3(1, 1, 0));  // the printed eq. (6)
  Matrix3 a_n, a_s;
  a_n << 0, 1, 0, -0.01, -0.01, 0.01, 0, 0, 0;
  a_s << 0, 1, 0, 0.01, -0.01, -0.01, 0, 0, 0;
  EXPECT_LE(test::relative_difference(continuous_matrix(StateModel::kOde, pn), a_n), 1e-15);
  EXPECT_LE(test::relative_difference(continuous_matrix(StateModel::kOde, ps), a_s), 1e-15);
  // Damping in azimuth, the "xi w" element: minus near the stable equilibrium, plus near the unstable one.
  a_n << -0.01, 0, 0.1, 0, 0, 0, -0.1, 0, 0;
  a_s << 0.01, 0, 0.1, 0, 0, 0, 0.1, 0, 0;
  EXPECT_LE(test::relative_difference(continuous_matrix(StateModel::kPrecessionAzimuth, pn), a_n), 1e-15);
  EXPECT_LE(test::relative_difference(continuous_matrix(StateModel::kPrecessionAzimuth, ps), a_s), 1e-15);
  // Damping in tilt: the damping element on beta~, the same sign at both equilibria.
  a_n << 0, 0, 0.1, 0, 0, 0, -0.1, 0, -0.01;
  a_s << 0, 0, 0.1, 0, 0, 0, 0.1, 0, -0.01;
  EXPECT_LE(test::relative_difference(continuous_matrix(StateModel::kPrecession, pn), a_n), 1e-15);
  EXPECT_LE(test::relative_difference(continuous_matrix(StateModel::kPrecession, ps), a_s), 1e-15);
  EXPECT_EQ(r_index(StateModel::kOde), 2);
  EXPECT_EQ(r_index(StateModel::kPrecession), 1);
}

TEST(Transition, EveryVariantIsObservable) {
  // rank [C; C Phi; C Phi^2] = 3 (docs/theory.md 2.2/2.3): alpha_P is separable from the oscillation.
  for (Equilibrium e : kEquilibria) {
    const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = e};
    for (StateModel m : kModels) {
      SCOPED_TRACE(label(m, p));
      const Matrix3 phi = transition_closed_form(m, p);
      Matrix3 o;
      o << measurement_row(m), measurement_row(m) * phi, measurement_row(m) * phi * phi;
      EXPECT_EQ(Eigen::FullPivLU<Matrix3>(o).rank(), 3);
    }
  }
}

TEST(Transition, EliminatingBetaGivesEquationOneNearNAndAntiDampingNearS) {
  // Characteristic polynomial s^2 - tr(M) s + det(M) of the oscillation block.
  const double w0 = 0.1, xi = 0.005;
  const OscillatorParameters pn{.omega0 = w0, .xi = xi, .dt = 0.1};
  const OscillatorParameters ps = with(pn, Equilibrium::kUnstable);
  const Matrix2 ode_n = oscillation_block(StateModel::kOde, pn);
  const Matrix2 pre_n = oscillation_block(StateModel::kPrecessionAzimuth, pn);
  const Matrix2 ode_s = oscillation_block(StateModel::kOde, ps);
  const Matrix2 pre_s = oscillation_block(StateModel::kPrecessionAzimuth, ps);
  // Damping in tilt (the default approach 1): equation (1) linearised at both equilibria.
  const Matrix2 tilt_n = oscillation_block(StateModel::kPrecession, pn);
  const Matrix2 tilt_s = oscillation_block(StateModel::kPrecession, ps);
  EXPECT_DOUBLE_EQ(tilt_n.trace(), -2 * xi);
  EXPECT_DOUBLE_EQ(tilt_n.determinant(), w0 * w0);
  EXPECT_DOUBLE_EQ(tilt_s.trace(), -2 * xi);
  EXPECT_DOUBLE_EQ(tilt_s.determinant(), -w0 * w0);
  // Near N both are a'' + 2 xi a' + w0^2 a = 0.
  EXPECT_DOUBLE_EQ(pre_n.trace(), -2 * xi);
  EXPECT_DOUBLE_EQ(pre_n.determinant(), w0 * w0);
  EXPECT_DOUBLE_EQ(ode_n.trace(), -2 * xi);
  EXPECT_DOUBLE_EQ(ode_n.determinant(), w0 * w0);
  // Near S: approach 2 is a'' + 2 xi a' - w0^2 a = 0, approach 1 (b) is a'' - 2 xi a' - w0^2 a = 0.
  EXPECT_DOUBLE_EQ(ode_s.trace(), -2 * xi);
  EXPECT_DOUBLE_EQ(pre_s.trace(), +2 * xi);
  EXPECT_DOUBLE_EQ(ode_s.determinant(), -w0 * w0);
  EXPECT_DOUBLE_EQ(pre_s.determinant(), -w0 * w0);
  // So the growing eigenvalue is nu - xi for approach 2 and nu + xi for approach 1.
  const double nu = std::sqrt(w0 * w0 + xi * xi);
  EXPECT_NEAR(Eigen::EigenSolver<Matrix2>(ode_s).eigenvalues().real().maxCoeff(), nu - xi, 1e-15);
  EXPECT_NEAR(Eigen::EigenSolver<Matrix2>(pre_s).eigenvalues().real().maxCoeff(), nu + xi, 1e-15);

  // Near N the two models produce the same measured sequence from corresponding initial states:
  // alpha = alpha_ZM + R and alpha' = -2 xi alpha_ZM + w0 beta~.
  const double a0 = 1800.0, b0 = 700.0, r = 12.0;
  Vector3 x_ode(a0 + r, -2 * xi * a0 + w0 * b0, r);
  Vector3 x_pre(a0, r, b0);
  const Matrix3 phi_ode = transition_closed_form(StateModel::kOde, pn);
  const Matrix3 phi_pre = transition_closed_form(StateModel::kPrecessionAzimuth, pn);
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double z_ode = (measurement_row(StateModel::kOde) * x_ode).value();
    const double z_pre = (measurement_row(StateModel::kPrecession) * x_pre).value();
    worst = std::max(worst, std::abs(z_ode - z_pre));
    x_ode = phi_ode * x_ode;
    x_pre = phi_pre * x_pre;
  }
  // 2000 products of matrices with norm ~1 and rounding 1e-16 each: ~1e-12 of the 1800" amplitude.
  EXPECT_LE(worst, 1e-9);
}

TEST(Transition, BasisFollowsTheModelsEigenStructure) {
  for (Equilibrium e : kEquilibria) {
    const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = e};
    const OscillationBasis ode = oscillation_basis(StateModel::kOde, p);
    const OscillationBasis reference = oscillation_basis(p);
    EXPECT_DOUBLE_EQ(ode.lambda, reference.lambda);
    EXPECT_NEAR(ode.rate, reference.rate, 1e-16);
    EXPECT_EQ(ode.hyperbolic, reference.hyperbolic);
    const OscillationBasis pre = oscillation_basis(StateModel::kPrecessionAzimuth, p);
    EXPECT_DOUBLE_EQ(pre.lambda, e == Equilibrium::kStable ? -p.xi : +p.xi);
    const OscillationBasis tilt = oscillation_basis(StateModel::kPrecession, p);
    EXPECT_DOUBLE_EQ(tilt.lambda, reference.lambda);
    EXPECT_NEAR(tilt.rate, reference.rate, 1e-16);
    EXPECT_NEAR(pre.rate, reference.rate, 1e-16);
    EXPECT_EQ(pre.hyperbolic, reference.hyperbolic);
  }
  // The amplitudes at the current time (types.hpp) predict the future of alpha_ZM exactly under Phi:
  // alpha_ZM(t + tau) = b_C(tau) alpha_C + b_S(tau) alpha_S.
  for (Equilibrium e : kEquilibria) {
    const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = e};
    for (StateModel m : kModels) {
      SCOPED_TRACE(label(m, p));
      const OscillationBasis basis = oscillation_basis(m, p);
      const Matrix2 block = oscillation_block(m, p);
      const Matrix3 phi = transition_closed_form(m, p);
      Vector3 x = m == StateModel::kOde ? Vector3(1812.0, -50.0, 12.0) : Vector3(1800.0, 12.0, 500.0);
      const Vector2 now = oscillation_state(m, block, x);
      const Vector2 amplitudes = basis.amplitudes(now(0), now(1));
      for (int k = 1; k <= 300; ++k) {
        x = phi * x;
        const double predicted = basis.at(k * p.dt).dot(amplitudes);
        ASSERT_NEAR(oscillation_state(m, block, x)(0), predicted, 1e-9 * std::max(1.0, std::abs(predicted)))
            << "k = " << k;
      }
    }
  }
}

TEST(Transition, SeriesTruncationMatchesTheModelTable) {
  // docs/theory.md 2.2: w0 dt = 0.1 (w0 = 0.1, dt = 1 s, xi = 0.005), max |Phi_N - e^{A dt}| for N powers.
  // The table prints two significant digits, so it is honoured to half a unit in the last digit.
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  const Matrix3 exact = transition_closed_form(StateModel::kOde, p);
  const std::vector<std::pair<int, double>> table = {
      {1, 6.6e-3}, {2, 1.6e-3}, {3, 9.1e-6}, {4, 8.0e-7}, {6, 1.9e-10}};
  for (const auto& [terms, printed] : table) {
    const double error = (transition_series(StateModel::kOde, p, terms) - exact).cwiseAbs().maxCoeff();
    const double half_unit = 0.05 * std::pow(10.0, std::floor(std::log10(printed)));
    EXPECT_NEAR(error, printed, half_unit) << "N = " << terms;
  }
}

TEST(Transition, SeriesErrorDecreasesWithinTheTaylorRemainderBound) {
  // For any sub-multiplicative norm, |e^X - sum_{n<=N} X^n/n!| <= |X|^{N+1}/(N+1)! e^{|X|}; the max-abs
  // element is bounded by the infinity norm. Rounding adds ~1e-16 per term.
  for (Equilibrium e : kEquilibria) {
    const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0, .equilibrium = e};
    for (StateModel m : kModels) {
      SCOPED_TRACE(label(m, p));
      const Matrix3 exact = transition_closed_form(m, p);
      const double norm = (continuous_matrix(m, p) * p.dt).cwiseAbs().rowwise().sum().maxCoeff();
      double previous = std::numeric_limits<double>::infinity();
      double factorial = 1.0;
      for (int terms = 1; terms <= 14; ++terms) {
        factorial *= terms + 1;
        const double error = (transition_series(m, p, terms) - exact).cwiseAbs().maxCoeff();
        const double bound = std::pow(norm, terms + 1) / factorial * std::exp(norm) + 1e-15;
        EXPECT_LE(error, bound) << "N = " << terms;
        // Strictly decreasing until the rounding floor.
        if (previous > 1e-14) EXPECT_LT(error, previous) << "N = " << terms;
        previous = error;
      }
      EXPECT_LE(previous, 1e-14);
      EXPECT_EQ(transition_matrix(m, p, {PhiMethod::kSeries, 4}), transition_series(m, p, 4));
    }
  }
}

TEST(Transition, ParsingAndValidation) {
  EXPECT_EQ(parse_state_model("ode"), StateModel::kOde);
  EXPECT_EQ(parse_state_model("precession"), StateModel::kPrecession);
  EXPECT_EQ(to_string(StateModel::kPrecession), "precession");
  EXPECT_EQ(parse_state_model("precession-azimuth"), StateModel::kPrecessionAzimuth);
  EXPECT_EQ(to_string(StateModel::kPrecessionAzimuth), "precession-azimuth");
  try {
    parse_state_model("pendulum", "--model");
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--model"), std::string::npos);
  }
  EXPECT_EQ(parse_phi_choice("closed").method, PhiMethod::kClosedForm);
  const PhiChoice series = parse_phi_choice("series:4");
  EXPECT_EQ(series.method, PhiMethod::kSeries);
  EXPECT_EQ(series.series_terms, 4);
  for (const char* bad : {"series:0", "series:31", "series:", "series:4x", "series:-2", "open", ""}) {
    SCOPED_TRACE(bad);
    try {
      parse_phi_choice(bad, "--phi");
      ADD_FAILURE() << "no throw";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--phi"), std::string::npos);
    }
  }
  EXPECT_NO_THROW((PhiChoice{PhiMethod::kSeries, kMaxSeriesTerms}.validate()));
  EXPECT_NO_THROW((PhiChoice{PhiMethod::kClosedForm, 0}.validate()));  // N unused by the closed form
  try {
    PhiChoice{PhiMethod::kSeries, 0}.validate();
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("series_terms"), std::string::npos);
  }
}

}  // namespace
}  // namespace accelid
