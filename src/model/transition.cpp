#include "accelid/model/transition.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

namespace accelid {
namespace {

// sin(x)/x and sinh(x)/x without the 0/0 at x = 0. Below |x| = 1e-4 the two-term Taylor polynomial is exact
// to rounding (the next term, x^4/120, is < 1e-18).
double sinc(double x) noexcept {
  if (std::abs(x) < 1e-4) return 1.0 - x * x / 6.0;
  return std::sin(x) / x;
}
double sinhc(double x) noexcept {
  if (std::abs(x) < 1e-4) return 1.0 + x * x / 6.0;
  return std::sinh(x) / x;
}

// Sign of the restoring term: +1 near the stable equilibrium (sin a ~ a), -1 near the unstable one
// (sin(pi + a) = -sin a), docs/theory.md 2.1.
double restoring_sign(const OscillatorParameters& p) noexcept {
  return p.equilibrium == Equilibrium::kStable ? 1.0 : -1.0;
}

// det(M) of a 2x2 matrix, written out (Eigen's determinant() lives in the LU module).
double determinant_2x2(const Matrix2& m) noexcept { return m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0); }

}  // namespace

void PhiChoice::validate() const {
  if (method != PhiMethod::kSeries) return;
  require_parameter(
      series_terms >= 1 && series_terms <= kMaxSeriesTerms, "series_terms", static_cast<double>(series_terms),
      "must be an integer in [1, " + std::to_string(kMaxSeriesTerms) + "] (highest power kept)");
}

StateModel parse_state_model(std::string_view text, std::string_view what) {
  if (text == "ode") return StateModel::kOde;
  if (text == "precession") return StateModel::kPrecession;
  if (text == "precession-azimuth") return StateModel::kPrecessionAzimuth;
  throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                              "' is not a state model: use ode, precession or precession-azimuth");
}

PhiChoice parse_phi_choice(std::string_view text, std::string_view what) {
  if (text == "closed") return {PhiMethod::kClosedForm, PhiChoice{}.series_terms};
  constexpr std::string_view kSeriesPrefix = "series:";
  if (text.substr(0, kSeriesPrefix.size()) == kSeriesPrefix) {
    const std::string_view digits = text.substr(kSeriesPrefix.size());
    int terms = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), terms);
    if (error == std::errc{} && end == digits.data() + digits.size() && terms >= 1 &&
        terms <= kMaxSeriesTerms) {
      return {PhiMethod::kSeries, terms};
    }
  }
  throw std::invalid_argument(std::string(what) + " = '" + std::string(text) +
                              "' is not a Phi method: use closed or series:N with N in [1, " +
                              std::to_string(kMaxSeriesTerms) + "]");
}

std::string_view to_string(StateModel model) noexcept {
  switch (model) {
    case StateModel::kOde: return "ode";
    case StateModel::kPrecession: return "precession";
    case StateModel::kPrecessionAzimuth: return "precession-azimuth";
  }
  return "unknown";
}

Matrix2 oscillation_block(StateModel model, const OscillatorParameters& p) noexcept {
  const double s = restoring_sign(p);
  const double w0 = p.omega0;
  Matrix2 m;
  if (model == StateModel::kOde) {
    // (a, a'):  a'' = -s w0^2 a - 2 xi a'.
    m << 0.0, 1.0, -s * w0 * w0, -2.0 * p.xi;
  } else if (model == StateModel::kPrecession) {
    // (alpha_ZM, beta~): damping in tilt, on beta~, the same sign at both equilibria (docs/theory.md 2.3 (a)).
    m << 0.0, w0, -s * w0, -2.0 * p.xi;
  } else {
    // (alpha_ZM, beta~): damping in azimuth, its sign follows the directive term (docs/theory.md 2.3 (b)).
    m << -s * 2.0 * p.xi, w0, -s * w0, 0.0;
  }
  return m;
}

Matrix3 continuous_matrix(StateModel model, const OscillatorParameters& p) noexcept {
  const Matrix2 m = oscillation_block(model, p);
  Matrix3 a = Matrix3::Zero();
  if (model == StateModel::kOde) {
    // alpha = a + R with R' = 0: alpha'' = m10 (alpha - R) + m11 alpha'.
    a << 0.0, 1.0, 0.0, m(1, 0), m(1, 1), -m(1, 0), 0.0, 0.0, 0.0;
  } else {
    a(0, 0) = m(0, 0);
    a(0, 2) = m(0, 1);
    a(2, 0) = m(1, 0);
    a(2, 2) = m(1, 1);
  }
  return a;
}

RowVector3 measurement_row(StateModel model) noexcept {
  return model == StateModel::kOde ? RowVector3(1.0, 0.0, 0.0) : RowVector3(1.0, 1.0, 0.0);
}

Matrix2 exp_2x2(const Matrix2& m, double t) noexcept {
  const double tau = 0.5 * m.trace();
  const double discriminant = determinant_2x2(m) - tau * tau;  // mu^2 (> 0) or -nu^2 (< 0)
  const Matrix2 shifted = m - tau * Matrix2::Identity();
  const double rate = std::sqrt(std::abs(discriminant));
  const double x = rate * t;
  // cos/sinc on the trigonometric side, cosh/sinhc on the hyperbolic side; both tend to [I + t(M - tau I)]
  // as the discriminant goes to 0, so the critical case needs no branch of its own.
  const bool trigonometric = discriminant > 0.0;
  const double even = trigonometric ? std::cos(x) : std::cosh(x);
  const double odd_over_rate = t * (trigonometric ? sinc(x) : sinhc(x));
  return std::exp(tau * t) * (even * Matrix2::Identity() + odd_over_rate * shifted);
}

Matrix3 transition_closed_form(StateModel model, const OscillatorParameters& p) noexcept {
  const Matrix2 e = exp_2x2(oscillation_block(model, p), p.dt);
  Matrix3 phi = Matrix3::Zero();
  if (model == StateModel::kOde) {
    // alpha = a + R: the R column keeps alpha - R on the oscillation, so it is (1 - p11, -p21).
    phi << e(0, 0), e(0, 1), 1.0 - e(0, 0), e(1, 0), e(1, 1), -e(1, 0), 0.0, 0.0, 1.0;
  } else {
    phi(0, 0) = e(0, 0);
    phi(0, 2) = e(0, 1);
    phi(2, 0) = e(1, 0);
    phi(2, 2) = e(1, 1);
    phi(1, 1) = 1.0;
  }
  return phi;
}

Matrix3 transition_series(StateModel model, const OscillatorParameters& p, int terms) noexcept {
  const Matrix3 a_dt = continuous_matrix(model, p) * p.dt;
  Matrix3 sum = Matrix3::Identity();
  Matrix3 power_over_factorial = Matrix3::Identity();  // (A dt)^n / n!
  for (int n = 1; n <= terms; ++n) {
    power_over_factorial = (power_over_factorial * a_dt / static_cast<double>(n)).eval();
    sum += power_over_factorial;
  }
  return sum;
}

Matrix3 transition_matrix(StateModel model, const OscillatorParameters& p, const PhiChoice& choice) {
  if (choice.method == PhiMethod::kSeries) return transition_series(model, p, choice.series_terms);
  return transition_closed_form(model, p);
}

OscillationBasis oscillation_basis(StateModel model, const OscillatorParameters& p) noexcept {
  const Matrix2 m = oscillation_block(model, p);
  const double lambda = 0.5 * m.trace();
  const double discriminant = determinant_2x2(m) - lambda * lambda;
  return {lambda, std::sqrt(std::abs(discriminant)), !(discriminant > 0.0)};
}

Vector2 oscillation_state(StateModel model, const Matrix2& block, const Vector3& x) noexcept {
  if (model == StateModel::kOde) return {x(0) - x(2), x(1)};
  return {x(0), block(0, 0) * x(0) + block(0, 1) * x(2)};
}

}  // namespace accelid
