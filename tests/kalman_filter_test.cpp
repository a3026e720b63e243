// Tests of estimate/kalman/kalman_filter.hpp: configuration, equivalence with batch least squares (docs/theory.md 2.5),
// equivalence of the two state models near N, Monte Carlo against the Cramer-Rao bound, NIS consistency,
// following a step with a random walk, the innovation gate, gaps, no allocation per sample.
//
// Every signal here is synthesised in the test from the analytic solution of the linearised motion,
//     alpha*(t_k) = R(t_k) + e^{lambda t_k} (c sin(rate t_k) + s cos(rate t_k)) + sigma n_k   (stable)
// with sinh/cosh near the unstable equilibrium, t_k = k dt, lambda and rate written out per model below.
#include "accelid/estimate/kalman/kalman_filter.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

using Options = KalmanFilter::Options;

constexpr StateModel kModels[] = {StateModel::kOde, StateModel::kPrecession, StateModel::kPrecessionAzimuth};
constexpr Equilibrium kEquilibria[] = {Equilibrium::kStable, Equilibrium::kUnstable};

OscillatorParameters default_parameters(Equilibrium e = Equilibrium::kStable) {
  return {.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = e};
}

std::string label(StateModel m, Equilibrium e) {
  return std::string(to_string(m)) + " " + std::string(to_string(e));
}

// The free linear motion of alpha_ZM, written out from the equations (not from the library):
// stable: a'' + 2 xi a' + w0^2 a = 0 (both models); unstable: a'' + 2 xi a' - w0^2 a = 0 (ode) or
// a'' - 2 xi a' - w0^2 a = 0 (precession-azimuth, the paper-literal damping in azimuth); precession (damping
// in tilt) moves as ode.
struct FreeMotion {
  double lambda = 0.0;
  double rate = 0.0;
  bool hyperbolic = false;
  double c = 0.0;  // amplitude of the sin/sinh term at t = 0
  double s = 0.0;  // amplitude of the cos/cosh term at t = 0

  FreeMotion(StateModel m, const OscillatorParameters& p, double c0, double s0) : c(c0), s(s0) {
    hyperbolic = p.equilibrium == Equilibrium::kUnstable;
    lambda = (hyperbolic && m == StateModel::kPrecessionAzimuth) ? +p.xi : -p.xi;
    rate = hyperbolic ? std::sqrt(p.omega0 * p.omega0 + p.xi * p.xi)
                      : std::sqrt(p.omega0 * p.omega0 - p.xi * p.xi);
  }
  double at(double t) const {
    const double envelope = std::exp(lambda * t);
    if (hyperbolic) return envelope * (c * std::sinh(rate * t) + s * std::cosh(rate * t));
    return envelope * (c * std::sin(rate * t) + s * std::cos(rate * t));
  }
  // Amplitudes at time t in the types.hpp convention (time origin moved to t): from a(t) and a'(t).
  Vector2 amplitudes_at(double t) const {
    // a'(t) by the analytic derivative: d/dt e^{lt}(c f + s g) = l a + e^{lt} rate (c f' + s g').
    const double envelope = std::exp(lambda * t);
    const double f_dot = hyperbolic ? std::cosh(rate * t) : std::cos(rate * t);
    const double g_dot = hyperbolic ? std::sinh(rate * t) : -std::sin(rate * t);
    const double a = at(t);
    const double a_dot = lambda * a + envelope * rate * (c * f_dot + s * g_dot);
    return {(a_dot - lambda * a) / rate, a};
  }
};

std::vector<double> noisy_signal(const FreeMotion& motion, double r, double dt, int count, double sigma,
                                 std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  std::vector<double> z(count);
  for (int k = 0; k < count; ++k) z[k] = r + motion.at(k * dt) + sigma * normal(rng);
  return z;
}

// Batch least squares of docs/theory.md 2.5: z_k = C Phi^k x_0, k = 0..K-1, solved for x_0 by column-pivoting QR.
double batch_ls_r(StateModel m, const OscillatorParameters& p, const std::vector<double>& z, int count) {
  const Matrix3 phi = transition_closed_form(m, p);
  Eigen::MatrixXd h(count, 3);
  RowVector3 row = measurement_row(m);
  for (int k = 0; k < count; ++k) {
    h.row(k) = row;
    row = (row * phi).eval();
  }
  const Eigen::VectorXd x0 =
      h.colPivHouseholderQr().solve(Eigen::Map<const Eigen::VectorXd>(z.data(), count));
  return x0(r_index(m));
}

// Wilson-Hilferty: chi^2_k quantile at the standard-normal quantile z, k (1 - 2/(9k) + z sqrt(2/(9k)))^3.
// Its relative error is < 1e-3 for k >= 100 at |z| <= 4, negligible against the width it sets.
double chi2_quantile(double dof, double z) {
  const double a = 2.0 / (9.0 * dof);
  return dof * std::pow(1.0 - a + z * std::sqrt(a), 3);
}
// Measured values go to the console and to the gtest XML report (no assertion depends on them being printed).
void report(const std::string& name, double value) {
  testing::Test::RecordProperty(name, std::to_string(value));
  std::printf("[ measured ] %s = %.6g\n", name.c_str(), value);
}

// Every statistical bound below is two-sided at |z| = 4: a correct filter fails one with probability 6e-5.
constexpr double kZ = 4.0;

std::string what_of(const OscillatorParameters& p, const Options& o) {
  try {
    KalmanFilter filter(p, o);
  } catch (const std::invalid_argument& e) { return e.what(); }
  return {};
}

TEST(KalmanFilter, InvalidOptionsAreRejectedNamingTheField) {
  const OscillatorParameters p = default_parameters();
  struct Bad {
    Options options;
    const char* field;
  };
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Bad> cases = {
      {{.sigma = 0.0}, "sigma"},
      {{.sigma = -1.0}, "sigma"},
      {{.sigma = inf}, "sigma"},
      {{.q_r = -1e-6}, "q_r"},
      {{.q_r = kNaN}, "q_r"},
      {{.q_osc = -1.0}, "q_osc"},
      {{.gate_chi2 = -1.0}, "gate_chi2"},
      {{.gate_chi2 = kNaN}, "gate_chi2"},
      {{.r0 = inf}, "r0"},
      {{.a_max = 0.0}, "a_max"},
      {{.sigma_r0 = -3.0}, "sigma_r0"},
      {{.phi = {PhiMethod::kSeries, 0}}, "series_terms"},
      {{.phi = {PhiMethod::kSeries, kMaxSeriesTerms + 1}}, "series_terms"},
  };
  for (const Bad& bad : cases) {
    const std::string message = what_of(p, bad.options);
    EXPECT_NE(message.find(bad.field), std::string::npos) << bad.field << ": '" << message << "'";
    EXPECT_NE(message.find("must be"), std::string::npos) << message;  // the valid range is stated
  }
  EXPECT_NE(what_of({.omega0 = -0.1}, {}).find("omega0"), std::string::npos);
  EXPECT_EQ(what_of(p, {}), "");
  EXPECT_EQ(what_of(p, {.gate_chi2 = 0.0}), "");  // 0 switches the gate off
}

TEST(KalmanFilter, DefaultsResolveInTheSignalUnits) {
  // docs/theory.md 4.2: sigma 1", A_max 0.5 deg, sigma_R0 of the order of A_max.
  OscillatorParameters p = default_parameters();
  const Options arcsec = KalmanFilter(p).options();
  EXPECT_DOUBLE_EQ(arcsec.sigma, 1.0);
  EXPECT_DOUBLE_EQ(arcsec.a_max, 1800.0);
  EXPECT_DOUBLE_EQ(arcsec.sigma_r0, 1800.0);
  p.units = AngleUnit::kDeg;
  const Options deg = KalmanFilter(p).options();
  EXPECT_DOUBLE_EQ(deg.sigma, 1.0 / 3600.0);
  EXPECT_DOUBLE_EQ(deg.a_max, 0.5);
  EXPECT_DOUBLE_EQ(deg.sigma_r0, 0.5);
  EXPECT_DOUBLE_EQ(KalmanFilter(p, {.sigma = 2e-4, .sigma_r0 = 0.1}).options().sigma_r0, 0.1);
  // The prior (17) before any sample: R = r0 with std sigma_r0.
  KalmanFilter filter(default_parameters(), {.r0 = 7.0});
  const Estimate prior = filter.step(kNaN);
  EXPECT_EQ(prior.status, Status::kGap);
  EXPECT_DOUBLE_EQ(prior.alpha_p, 7.0);
  EXPECT_DOUBLE_EQ(prior.alpha_p_std, 1800.0);
  EXPECT_FALSE(filter.initialised());
}

TEST(KalmanFilter, DiffuseFilterEqualsBatchLeastSquares) {
  // docs/theory.md 2.5: with Q = 0 and a diffuse prior, R_hat(K) is the batch LS estimate on the same K samples.
  // Checkpoints from one third of a period on (before that the LS problem itself is ill-conditioned);
  // the unstable records are kept to 30 s because the motion grows like e^{0.1 t}.
  const std::uint64_t seed = test::test_seed(3001);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  for (Equilibrium e : kEquilibria) {
    const OscillatorParameters p = default_parameters(e);
    const bool stable = e == Equilibrium::kStable;
    const std::vector<int> checkpoints =
        stable ? std::vector<int>{200, 629, 1257} : std::vector<int>{100, 200, 300};
    for (StateModel m : kModels) {
      SCOPED_TRACE(label(m, e));
      const FreeMotion motion(m, p, stable ? 1500.0 : 300.0, stable ? 900.0 : -200.0);
      const std::vector<double> z = noisy_signal(motion, 12.0, p.dt, checkpoints.back(), 1.0, rng);
      KalmanFilter filter(p, {.model = m, .sigma = 1.0, .diffuse = true});
      std::size_t next = 0;
      for (int k = 0; k < checkpoints.back(); ++k) {
        const Estimate estimate = filter.step(z[k]);
        ASSERT_EQ(estimate.status, Status::kOk);
        if (k + 1 != checkpoints[next]) continue;
        const double r_ls = batch_ls_r(m, p, z, k + 1);
        report(label(m, e) + " K=" + std::to_string(k + 1) + " |KF-LS|/LS",
               std::abs(estimate.alpha_p - r_ls) / std::abs(r_ls));
        // 1e-9 relative, except at the first unstable checkpoint (a sixth of an e-folding of the growth) for the
        // damping-in-tilt precession model, whose rounding there measured 2.2e-9 to 3.3e-9 over five seeds
        // (1e-11 to 2e-10 for ode, 2e-10 to 6e-10 for precession-azimuth; below 3e-10 for all from K = 200).
        const double bound =
            (!stable && m == StateModel::kPrecession && k + 1 == checkpoints.front()) ? 1e-8 : 1e-9;
        EXPECT_LE(std::abs(estimate.alpha_p - r_ls), bound * std::abs(r_ls)) << "K = " << k + 1;
        if (m == StateModel::kOde) {
          // A third formulation: the paper's constant coefficients, alpha_P = sum l_P,j z_j.
          const LsqCoefficients lsq = lsq_coefficients(p, k + 1);
          ASSERT_TRUE(lsq.full_rank());
          const double r_lsq = lsq.rows.row(0).dot(Eigen::Map<const Eigen::RowVectorXd>(z.data(), k + 1));
          EXPECT_LE(std::abs(estimate.alpha_p - r_lsq), 1e-9 * std::abs(r_lsq)) << "K = " << k + 1;
        }
        ++next;
      }
    }
  }
}

TEST(KalmanFilter, ApproachesOneAndTwoAgreeNearTheStableEquilibrium) {
  // Near N both models describe the same alpha_ZM(t) (transition.hpp), and their process noises are the
  // same kicks, so alpha_P, alpha_C, alpha_S and the std agree sample by sample once the priors (which
  // differ) are forgotten.
  const std::uint64_t seed = test::test_seed(3002);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const OscillatorParameters p = default_parameters();
  const FreeMotion motion(StateModel::kOde, p, 1200.0, -1300.0);
  const std::vector<double> z = noisy_signal(motion, 100.0, p.dt, 4000, 1.0, rng);
  struct Variant {
    const char* name;
    Options options;
    int first_compared;  // sample index from which the priors no longer matter
    double tolerance;  // on |difference of alpha_P| / alpha_P std
  };
  // Diffuse priors, Q = 0: both equal batch LS to ~1e-11 relative from one period on (previous test), so
  // they agree to 1e-9 of alpha_P = 100", i.e. 1e-7", which is 3.5e-6 of the smallest std (0.028").
  // Informative (different) priors, random walks on R and on the oscillation: the filter forgets its prior
  // geometrically; measured: 1e-6 std after 1000 samples, 1e-10 after 3000. With Q = 0 on the oscillation it
  // would only fade like 1/K, which is why both random walks are on here.
  const std::vector<Variant> variants = {
      {"diffuse, Q = 0", {.sigma = 1.0, .diffuse = true}, 629, 3.5e-6},
      {"informative, random walks", {.sigma = 1.0, .q_r = 1e-4, .q_osc = 1e-4}, 3000, 1e-9},
  };
  for (const Variant& v : variants) {
    SCOPED_TRACE(v.name);
    Options ode = v.options, precession = v.options;
    ode.model = StateModel::kOde;
    precession.model = StateModel::kPrecession;
    KalmanFilter filter_ode(p, ode), filter_precession(p, precession);
    double worst_p = 0.0, worst_amplitude = 0.0, worst_std = 0.0;
    for (int k = 0; k < static_cast<int>(z.size()); ++k) {
      const Estimate a = filter_ode.step(z[k]);
      const Estimate b = filter_precession.step(z[k]);
      if (k < v.first_compared) continue;
      worst_p = std::max(worst_p, std::abs(a.alpha_p - b.alpha_p) / a.alpha_p_std);
      // The amplitudes are ~1e3 times alpha_P's scale and their std is ~1.4 times alpha_P's.
      worst_amplitude = std::max(
          worst_amplitude,
          std::max(std::abs(a.alpha_c - b.alpha_c), std::abs(a.alpha_s - b.alpha_s)) / a.alpha_p_std);
      worst_std = std::max(worst_std, std::abs(a.alpha_p_std - b.alpha_p_std) / a.alpha_p_std);
    }
    report(std::string(v.name) + ": max |dR|/std", worst_p);
    EXPECT_LE(worst_p, v.tolerance);
    EXPECT_LE(worst_amplitude, 1e3 * v.tolerance);
    EXPECT_LE(worst_std, 1e-6);
  }
}

TEST(KalmanFilter, AmplitudesAreThoseOfTheCurrentTime) {
  // Noise-free data: after enough samples the filter knows the motion exactly, so alpha_C, alpha_S equal the
  // truth at the newest sample (types.hpp convention) in every variant.
  for (Equilibrium e : kEquilibria) {
    const OscillatorParameters p = default_parameters(e);
    const bool stable = e == Equilibrium::kStable;
    for (StateModel m : kModels) {
      SCOPED_TRACE(label(m, e));
      const FreeMotion motion(m, p, stable ? 1500.0 : 300.0, stable ? 900.0 : -200.0);
      KalmanFilter filter(p, {.model = m, .sigma = 1.0, .diffuse = true});
      const int count = stable ? 1257 : 300;
      Estimate estimate;
      for (int k = 0; k < count; ++k) estimate = filter.step(12.0 + motion.at(k * p.dt));
      const Vector2 truth = motion.amplitudes_at((count - 1) * p.dt);
      const double scale = truth.cwiseAbs().maxCoeff();
      EXPECT_NEAR(estimate.alpha_c, truth(0), 1e-9 * scale);
      EXPECT_NEAR(estimate.alpha_s, truth(1), 1e-9 * scale);
      EXPECT_NEAR(estimate.alpha_p, 12.0, 1e-9 * scale);
    }
  }
}

// ---- Monte Carlo (informative prior (16)-(17), 300 runs) ------------------------------------------------
// docs/theory.md 2.5 uses 10 Hz and two periods (K = 1257); the runs here sample at 2 Hz (K = 252 for two periods)
// so that 300 runs stay within a second in an unoptimised build. The statistics do not depend on dt; the
// 10 Hz configuration is checked deterministically (OwnStdIsTheCrbOfModelMd).

struct MonteCarloResult {
  int runs = 0;
  int samples = 0;
  double crb = 0.0;  // sigma^2 [(H^T H)^-1]_11
  double p_rr = 0.0;  // the filter's final P_RR (the same in every run: Q = 0, P is data-free)
  double mean_error = 0.0;
  double mean_square_error = 0.0;  // around the truth
  double sample_variance = 0.0;  // around the sample mean
  double nis_sum = 0.0;
  double nis_count = 0.0;
};

const MonteCarloResult& monte_carlo() {
  static const MonteCarloResult result = [] {
    MonteCarloResult out;
    out.runs = 300;
    out.samples = 252;  // two periods at 2 Hz
    const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.5};
    const double sigma = 1.0, r = 100.0, amplitude = 1800.0;
    out.crb = sigma * sigma * std::pow(lsq_coefficients(p, out.samples).noise_gain(), 2);
    const std::uint64_t seed = test::test_seed(3003);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
    KalmanFilter filter(p, {.sigma = sigma});
    std::vector<double> errors;
    for (int run = 0; run < out.runs; ++run) {
      const double ph = phase(rng);
      const FreeMotion motion(StateModel::kOde, p, amplitude * std::cos(ph), amplitude * std::sin(ph));
      const std::vector<double> z = noisy_signal(motion, r, p.dt, out.samples, sigma, rng);
      filter.reset();
      Estimate estimate;
      for (int k = 0; k < out.samples; ++k) {
        estimate = filter.step(z[k]);
        // The first three innovations are set by the prior (the first is 0 by construction); from the
        // fourth on they are the recursive residuals of a 3-parameter LS fit, independent N(0, S_k).
        if (k >= 3) {
          out.nis_sum += estimate.nis;
          out.nis_count += 1.0;
        }
      }
      errors.push_back(estimate.alpha_p - r);
      out.p_rr = estimate.alpha_p_std * estimate.alpha_p_std;
    }
    for (double e : errors) {
      out.mean_error += e / out.runs;
      out.mean_square_error += e * e / out.runs;
    }
    for (double e : errors) out.sample_variance += std::pow(e - out.mean_error, 2) / (out.runs - 1);
    return out;
  }();
  return result;
}

// One test for the three Monte Carlo properties: ctest runs every TEST in its own process, so separate tests
// would repeat the 75600 filter steps three times.
TEST(KalmanFilter, MonteCarloMatchesTheCrbTheNisAndItsOwnStd) {
  ACCELID_SEED_TRACE(test::test_seed(3003));
  const MonteCarloResult& mc = monte_carlo();
  // (1) RMSE against the Cramer-Rao bound.
  // The estimator is linear and unbiased, so runs * MSE / CRB ~ chi^2(runs) if the variance is the CRB.
  const double ratio = mc.runs * mc.mean_square_error / mc.crb;
  report("RMSE", std::sqrt(mc.mean_square_error));
  report("CRB std", std::sqrt(mc.crb));
  report("RMSE/CRB std", std::sqrt(mc.mean_square_error / mc.crb));
  EXPECT_GE(ratio, chi2_quantile(mc.runs, -kZ))
      << "RMSE " << std::sqrt(mc.mean_square_error) << " CRB " << std::sqrt(mc.crb);
  EXPECT_LE(ratio, chi2_quantile(mc.runs, +kZ))
      << "RMSE " << std::sqrt(mc.mean_square_error) << " CRB " << std::sqrt(mc.crb);
  // Unbiased: the mean error is N(0, CRB / runs).
  EXPECT_LE(std::abs(mc.mean_error), kZ * std::sqrt(mc.crb / mc.runs));

  // (2) The filter's own alpha_p_std against the observed spread: (runs - 1) s^2 / P_RR ~ chi^2(runs - 1).
  const double dof = mc.runs - 1.0;
  const double spread_ratio = dof * mc.sample_variance / mc.p_rr;
  report("observed spread", std::sqrt(mc.sample_variance));
  report("filter alpha_p_std", std::sqrt(mc.p_rr));
  report("P_RR/CRB - 1", mc.p_rr / mc.crb - 1.0);
  EXPECT_GE(spread_ratio, chi2_quantile(dof, -kZ))
      << "spread " << std::sqrt(mc.sample_variance) << " std " << std::sqrt(mc.p_rr);
  EXPECT_LE(spread_ratio, chi2_quantile(dof, +kZ))
      << "spread " << std::sqrt(mc.sample_variance) << " std " << std::sqrt(mc.p_rr);
  // Deterministic: with Q = 0 the filter's P is the posterior of the linear model, (H^T H / sigma^2 +
  // P0^-1)^-1. The prior information (<= 1/(w0 a_max)^2 = 3e-5 per unit^2) is ~1e-7 of the data's
  // (>= ~K/2 per unit^2 along the amplitudes), so P_RR is the CRB to ~1e-7.
  EXPECT_NEAR(mc.p_rr / mc.crb, 1.0, 1e-6);

  // (3) Innovations: mean NIS against chi^2(1).
  report("mean NIS", mc.nis_sum / mc.nis_count);
  report("mean NIS lower bound", chi2_quantile(mc.nis_count, -kZ) / mc.nis_count);
  report("mean NIS upper bound", chi2_quantile(mc.nis_count, +kZ) / mc.nis_count);
  // The sum of N independent chi^2(1) values is chi^2(N), N = runs * (K - 3) = 74700.
  EXPECT_GE(mc.nis_sum, chi2_quantile(mc.nis_count, -kZ)) << "mean NIS " << mc.nis_sum / mc.nis_count;
  EXPECT_LE(mc.nis_sum, chi2_quantile(mc.nis_count, +kZ)) << "mean NIS " << mc.nis_sum / mc.nis_count;
}

TEST(KalmanFilter, OwnStdIsTheCrbOfModelMd) {
  // docs/theory.md 2.5 / 3.3: w0 = 0.1, xi = 0.005, 10 Hz, K = 1257 (two periods), sigma = 1": CRB 0.0283".
  // With Q = 0, P does not depend on the data, so one noise-free pass gives the filter's std.
  const OscillatorParameters p = default_parameters();
  const FreeMotion motion(StateModel::kOde, p, 1000.0, 1500.0);
  KalmanFilter filter(p, {.sigma = 1.0});
  Estimate e;
  for (int k = 0; k < 1257; ++k) e = filter.step(motion.at(k * p.dt));
  const double crb = lsq_coefficients(p, 1257).noise_gain();
  report("alpha_p_std, K = 1257", e.alpha_p_std);
  report("alpha_p_std / CRB - 1", e.alpha_p_std / crb - 1.0);
  EXPECT_NEAR(e.alpha_p_std / crb, 1.0, 1e-6);
  EXPECT_NEAR(e.alpha_p_std, 0.0283, 0.00005);  // the printed digits
}

// ---- Non-stationary alpha_P, outliers, gaps ---------------------------------------------------------------

TEST(KalmanFilter, RandomWalkOnRFollowsAStepAndQZeroDoesNot) {
  // docs/theory.md 2.5: +10" at t = 200 s, sigma = 1", q_R = 1e-4 "^2 per step; 600 s at 10 Hz.
  const std::uint64_t seed = test::test_seed(3004);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  const OscillatorParameters p = default_parameters();
  const FreeMotion motion(StateModel::kOde, p, 1800.0 * std::cos(0.7), 1800.0 * std::sin(0.7));
  KalmanFilter fixed(p, {.sigma = 1.0});
  KalmanFilter walking(p, {.sigma = 1.0, .q_r = 1e-4});
  KalmanFilter walking_precession(p, {.model = StateModel::kPrecession, .sigma = 1.0, .q_r = 1e-4});
  for (int k = 0; k <= 6000; ++k) {
    const double t = k * p.dt;
    const double r = t < 200.0 ? 0.0 : 10.0;
    const double z = r + motion.at(t) + normal(rng);
    const Estimate e_fixed = fixed.step(z);
    const Estimate e_walk = walking.step(z);
    const Estimate e_walk_precession = walking_precession.step(z);
    if (k == 1999) {
      // Just before the step both are unbiased estimates of 0 (a 4-sigma bound on a Gaussian error).
      EXPECT_LE(std::abs(e_fixed.alpha_p), kZ * e_fixed.alpha_p_std);
      EXPECT_LE(std::abs(e_walk.alpha_p), kZ * e_walk.alpha_p_std);
    }
    if (k == 2600 || k == 4000 || k == 6000) {
      const std::string at = "t=" + std::to_string(static_cast<int>(t)) + "s ";
      report(at + "R q_r=1e-4 (ode)", e_walk.alpha_p);
      report(at + "R q_r=1e-4 (precession)", e_walk_precession.alpha_p);
      report(at + "R Q=0", e_fixed.alpha_p);
      report(at + "std q_r=1e-4", e_walk.alpha_p_std);
    }
    if (k == 4000 || k == 6000) {
      SCOPED_TRACE("t = " + std::to_string(t));
      // The random walk has forgotten the old level: memory ~ sqrt(L / q_r) = 100 samples = 10 s, so 200 s
      // later the lag is e^-20 of the step and only the noise is left: within 4 of its own std and within
      // the issue's 1" (its std is ~0.1").
      EXPECT_LE(std::abs(e_walk.alpha_p - 10.0), kZ * e_walk.alpha_p_std);
      EXPECT_LE(std::abs(e_walk.alpha_p - 10.0), 1.0);
      EXPECT_LE(std::abs(e_walk_precession.alpha_p - 10.0), 1.0);
      // Q = 0 is a growing-memory LS fit of a constant: over whole periods l_P ~ 1/K, so it returns about
      // the time average 10 (t - 200) / t = 5" at 400 s and 6.7" at 600 s (docs/theory.md 2.5: 5.0" and 6.7").
      // 0.5" covers the non-uniform l_P of the damped oscillation (measured: < 0.1").
      const double average = 10.0 * (t - 200.0) / t;
      EXPECT_NEAR(e_fixed.alpha_p, average, 0.5);
      EXPECT_GE(std::abs(e_fixed.alpha_p - 10.0), 3.0);
      // ...and it believes itself: its std is ~0.03", two orders below its error.
      EXPECT_LE(e_fixed.alpha_p_std, 0.05);
    }
  }
}

TEST(KalmanFilter, GateRejectsOutliersExactlyLikeGaps) {
  const std::uint64_t seed = test::test_seed(3005);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const OscillatorParameters p = default_parameters();
  const double sigma = 1.0;
  const FreeMotion motion(StateModel::kOde, p, 1000.0, 1500.0);
  std::vector<double> z = noisy_signal(motion, 50.0, p.dt, 2000, sigma, rng);
  // Ten +20 sigma outliers after the first period (before that the innovations are prior-dominated).
  std::vector<bool> is_outlier(z.size(), false);
  for (int k = 700; k < 2000; k += 130) {
    z[k] += 20.0 * sigma;
    is_outlier[k] = true;
  }
  std::vector<double> with_gaps = z;
  for (std::size_t k = 0; k < z.size(); ++k) {
    if (is_outlier[k]) with_gaps[k] = kNaN;
  }
  // Gate 36 (6 sigma): a clean sample exceeds it with probability 2e-9, i.e. 4e-6 over 2000 samples, while
  // a 20 sigma outlier gives NIS >= (20 - 6)^2 = 196 unless the noise itself is a 6 sigma event.
  const double gate = 36.0;
  for (StateModel m : kModels) {
    SCOPED_TRACE(to_string(m));
    KalmanFilter gated(p, {.model = m, .sigma = sigma, .gate_chi2 = gate});
    KalmanFilter gapped(p, {.model = m, .sigma = sigma});
    KalmanFilter ungated(p, {.model = m, .sigma = sigma});
    Estimate last_gated, last_ungated;
    for (std::size_t k = 0; k < z.size(); ++k) {
      const Estimate a = gated.step(z[k]);
      const Estimate b = gapped.step(with_gaps[k]);
      last_ungated = ungated.step(z[k]);
      last_gated = a;
      if (is_outlier[k]) {
        EXPECT_EQ(a.status, Status::kOutlier) << "k = " << k;
        EXPECT_GT(a.nis, gate);
        EXPECT_EQ(b.status, Status::kGap);
      } else {
        EXPECT_EQ(a.status, Status::kOk) << "k = " << k << " nis = " << a.nis;
      }
      // A rejected sample is a gap: the same arithmetic, so the same bits.
      ASSERT_EQ(a.alpha_p, b.alpha_p) << "k = " << k;
      ASSERT_EQ(a.alpha_p_std, b.alpha_p_std) << "k = " << k;
    }
    report(std::string(to_string(m)) + " ungated - gated R", last_ungated.alpha_p - last_gated.alpha_p);
    // Without the gate the outliers pull R by ~10 * 20 sigma / K = 0.1", about 4 std.
    EXPECT_GE(std::abs(last_ungated.alpha_p - last_gated.alpha_p), 2.0 * last_gated.alpha_p_std);
    EXPECT_LE(std::abs(last_gated.alpha_p - 50.0), kZ * last_gated.alpha_p_std);
  }
}

TEST(KalmanFilter, GapsPredictOnlyAndStillWriteAnOutput) {
  const OscillatorParameters p = default_parameters();
  for (StateModel m : kModels) {
    SCOPED_TRACE(to_string(m));
    const FreeMotion motion(m, p, 1000.0, 1500.0);
    KalmanFilter filter(p, {.model = m, .sigma = 1.0});
    // Gaps before the first finite sample keep the prior and do not start the clock.
    EXPECT_EQ(filter.step(kNaN).status, Status::kGap);
    EXPECT_EQ(filter.step(std::numeric_limits<double>::infinity()).status, Status::kGap);
    EXPECT_FALSE(filter.initialised());
    for (int k = 0; k < 300; ++k) EXPECT_EQ(filter.step(5.0 + motion.at(k * p.dt)).status, Status::kOk);
    EXPECT_TRUE(filter.initialised());
    const Vector3 before = filter.state();
    const Matrix3 covariance_before = filter.covariance();
    const Estimate gap = filter.step(-std::numeric_limits<double>::infinity());
    EXPECT_EQ(gap.status, Status::kGap);
    EXPECT_TRUE(std::isnan(gap.nis));
    EXPECT_TRUE(std::isfinite(gap.alpha_p) && std::isfinite(gap.alpha_c) && std::isfinite(gap.alpha_s));
    // Predict only: x- = Phi x+, P- = Phi P+ Phi^T (Q = 0) in the model's coordinates.
    const Matrix3 phi = transition_closed_form(m, p);
    EXPECT_LE(test::relative_difference(filter.state(), Vector3(phi * before)), 1e-14);
    EXPECT_LE(
        test::relative_difference(filter.covariance(), Matrix3(phi * covariance_before * phi.transpose())),
        1e-12);
    EXPECT_EQ(filter.sample_count(), 303);
    // The prediction through the gap is the motion itself: on noise-free data the next innovation is
    // only what the prior still pulls (~1e-5" after 300 samples) against S >= sigma^2 = 1.
    const Estimate after = filter.step(5.0 + motion.at(301 * p.dt));
    EXPECT_EQ(after.status, Status::kOk);
    EXPECT_LE(after.nis, 1e-6);
  }
}

TEST(KalmanFilter, NumericalFailureIsReportedNotThrown) {
  const OscillatorParameters p = default_parameters();
  const FreeMotion motion(StateModel::kOde, p, 1000.0, 1500.0);
  for (double gate : {0.0, 25.0}) {
    SCOPED_TRACE("gate_chi2 = " + std::to_string(gate));
    KalmanFilter filter(p, {.sigma = 1.0, .gate_chi2 = gate});
    KalmanFilter twin(p, {.sigma = 1.0, .gate_chi2 = gate});
    for (int k = 0; k < 100; ++k) {
      filter.step(motion.at(k * p.dt));
      twin.step(motion.at(k * p.dt));
    }
    // y^2 overflows: the sample is unusable; the prediction is kept and reported.
    const Estimate failure = filter.step(1e200);
    const Estimate gap = twin.step(kNaN);
    EXPECT_EQ(failure.status, Status::kNumericalFailure);
    EXPECT_EQ(failure.alpha_p, gap.alpha_p);
    EXPECT_TRUE(filter.state().allFinite());
    // The filter carries on exactly as if the sample had been a gap.
    for (int k = 101; k < 200; ++k) {
      const Estimate a = filter.step(motion.at(k * p.dt));
      const Estimate b = twin.step(motion.at(k * p.dt));
      ASSERT_EQ(a.status, Status::kOk);
      ASSERT_EQ(a.alpha_p, b.alpha_p);
    }
  }
}

TEST(KalmanFilter, ResetAndRunReproduceStep) {
  const std::uint64_t seed = test::test_seed(3006);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const OscillatorParameters p = default_parameters();
  const FreeMotion motion(StateModel::kPrecession, p, 1000.0, 1500.0);
  std::vector<double> z = noisy_signal(motion, 50.0, p.dt, 500, 1.0, rng);
  z[17] = kNaN;
  KalmanFilter filter(p, {.model = StateModel::kPrecession, .phi = {PhiMethod::kSeries, 4}, .q_r = 1e-4});
  EXPECT_EQ(filter.transition(), transition_series(StateModel::kPrecession, p, 4));
  std::vector<Estimate> first(z.size()), second(z.size());
  for (std::size_t k = 0; k < z.size(); ++k) first[k] = filter.step(z[k]);
  filter.reset();
  EXPECT_EQ(filter.sample_count(), 0);
  filter.run(z, second);
  for (std::size_t k = 0; k < z.size(); ++k) {
    ASSERT_EQ(first[k].alpha_p, second[k].alpha_p) << k;
    ASSERT_EQ(first[k].status, second[k].status) << k;
  }
  EXPECT_EQ(first[17].status, Status::kGap);
}

TEST(KalmanFilter, TruncatedSeriesBiasesTheEstimateAndEnoughTermsDoNot) {
  // With Q = 0 a truncated Phi is a wrong model (transition.hpp): on noise-free data at w0 dt = 0.1 (dt = 1 s)
  // N = 2 leaves a bias, N = 12 is exact to rounding like the closed form.
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 1.0};
  const FreeMotion motion(StateModel::kOde, p, 1000.0, 1500.0);
  auto final_r = [&](PhiChoice phi) {
    KalmanFilter filter(p, {.phi = phi, .sigma = 1.0, .diffuse = true});
    Estimate e;
    for (int k = 0; k < 200; ++k) e = filter.step(20.0 + motion.at(k * p.dt));
    return e.alpha_p;
  };
  EXPECT_NEAR(final_r({}), 20.0, 1e-8);
  EXPECT_NEAR(final_r({PhiMethod::kSeries, 12}), 20.0, 1e-8);
  EXPECT_GE(std::abs(final_r({PhiMethod::kSeries, 2}) - 20.0), 1e-3);
}

// ---- Real-time guarantee ------------------------------------------------------------------------------

TEST(KalmanFilter, StepNeverAllocates) {
#ifdef EIGEN_RUNTIME_NO_MALLOC
  std::vector<KalmanFilter> filters;
  filters.emplace_back(default_parameters(),
                       Options{.sigma = 1.0, .q_r = 1e-4, .q_osc = 1e-3, .gate_chi2 = 30.0});
  filters.emplace_back(
      default_parameters(),
      Options{.model = StateModel::kPrecession, .phi = {PhiMethod::kSeries, 6}, .diffuse = true});
  filters.emplace_back(default_parameters(Equilibrium::kUnstable), Options{.model = StateModel::kPrecession});
  const FreeMotion motion(StateModel::kOde, default_parameters(), 1000.0, 1500.0);
  std::vector<double> z(400);
  for (std::size_t k = 0; k < z.size(); ++k) z[k] = motion.at(static_cast<double>(k) * 0.1);
  z[0] = kNaN;  // gap before initialisation
  z[50] = kNaN;  // gap
  z[300] += 1e4;  // outlier (gated in the first filter)
  z[350] = 1e200;  // numerical failure
  std::vector<Estimate> out(z.size());
  int statuses = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  for (KalmanFilter& filter : filters) {
    for (std::size_t k = 0; k < z.size(); ++k) {
      out[k] = filter.step(z[k]);
      // The consistency test may alarm after the outlier and the failure: kModelMismatch is a full update too.
      statuses += out[k].status == Status::kOk || out[k].status == Status::kModelMismatch ? 1 : 0;
    }
    filter.reset();
    filter.run(z, out);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GT(statuses, 3 * 390);
  EXPECT_EQ(out[50].status, Status::kGap);
#else
  GTEST_SKIP() << "EIGEN_RUNTIME_NO_MALLOC is defined in Debug builds only";
#endif
}

TEST(KalmanFilterDeathTest, TheAllocationGuardFires) {
  // The meta-test: without it, StepNeverAllocates would also pass if the guard were compiled out.
#ifdef EIGEN_RUNTIME_NO_MALLOC
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::MatrixXd m(16, 16);
        m.setOnes();
        std::printf("%g\n", m.sum());
      },
      "");
#else
  GTEST_SKIP() << "EIGEN_RUNTIME_NO_MALLOC is defined in Debug builds only";
#endif
}

}  // namespace
}  // namespace accelid
