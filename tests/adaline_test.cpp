#include "accelid/estimate/adaline/adaline.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "accelid/model/oscillation.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

/// docs/theory.md 3.5: K = 126 samples at dt = 1 s is 2 periods of the default element.
OscillatorParameters model35_parameters() { return {.omega0 = 0.1, .xi = 0.005, .dt = 1.0}; }

/// A noise-free linear signal alpha(t_n) = P + a(t_n), a = A e^{lambda t} sin(rate t + phi), and its truth
/// (P, alpha_C, alpha_S) at every sample in the current-time convention of types.hpp.
struct LinearSignal {
  std::vector<double> alpha;
  std::vector<Vector3> truth;
};

LinearSignal linear_signal(const OscillatorParameters& p, int samples, double alpha_p, double amplitude,
                           double phase) {
  const OscillationBasis basis = oscillation_basis(p);
  LinearSignal s;
  for (int n = 0; n < samples; ++n) {
    const double t = n * p.dt;
    const double envelope = amplitude * std::exp(basis.lambda * t);
    const double a = envelope * std::sin(basis.rate * t + phase);
    const double a_dot = envelope *
        (basis.lambda * std::sin(basis.rate * t + phase) + basis.rate * std::cos(basis.rate * t + phase));
    const Vector2 cs = basis.amplitudes(a, a_dot);
    s.alpha.push_back(alpha_p + a);
    s.truth.emplace_back(alpha_p, cs(0), cs(1));
  }
  return s;
}

std::string invalid_argument_message(const Adaline::Options& options) {
  try {
    Adaline adaline(options);
  } catch (const std::invalid_argument& e) { return e.what(); }
  return {};
}

TEST(Adaline, OutputIsThreeDotProductsWithTheLatestSamplesAcrossRingWraparound) {
  const std::uint64_t seed = test::test_seed(501);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int k = 17;
  AdalineWeights weights(3, k);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < k; ++j) weights(i, j) = normal(rng);
  }
  Adaline adaline({.nominal = model35_parameters(), .window = k}, weights);
  std::vector<double> history;
  for (int n = 0; n < 5 * k + 3; ++n) {  // several passes of the ring buffer, ending mid-way
    const double x = 100.0 + normal(rng);
    history.push_back(x);
    const Estimate e = adaline.step(x);
    if (n < k - 1) {
      EXPECT_EQ(e.status, Status::kWarmup);
      EXPECT_TRUE(std::isnan(e.alpha_p));
      continue;
    }
    ASSERT_EQ(e.status, Status::kOk) << "n = " << n;
    const Vector3 got(e.alpha_p, e.alpha_c, e.alpha_s);
    for (int i = 0; i < 3; ++i) {
      double expected = 0.0;
      double magnitude = 0.0;
      for (int j = 0; j < k; ++j) {
        const double term = weights(i, j) * history[history.size() - static_cast<std::size_t>(k - j)];
        expected += term;
        magnitude += std::abs(term);
      }
      // Two summation orders of K terms differ by at most ~2 K eps sum |terms| (Higham, Accuracy and
      // Stability of Numerical Algorithms, 2nd ed., sec. 4.2).
      EXPECT_NEAR(got(i), expected, 2.0 * k * kEps * magnitude) << "n = " << n << ", neuron " << i;
    }
    // The delay line is the window itself, oldest first.
    for (int j = 0; j < k; ++j) {
      ASSERT_EQ(adaline.delay_line()(j), history[history.size() - static_cast<std::size_t>(k - j)]);
    }
  }
}

TEST(Adaline, LeastSquaresWeightsRecoverANoiseFreeSignalExactly) {
  const OscillatorParameters p = model35_parameters();
  const int k = 126;
  Adaline adaline({.nominal = p, .window = k});
  const LinearSignal s = linear_signal(p, 4 * k, 12.0, 1800.0, 0.7);
  const LsqCoefficients lsq = lsq_coefficients(p, k);
  double worst = 0.0;
  for (std::size_t n = 0; n < s.alpha.size(); ++n) {
    const Estimate e = adaline.step(s.alpha[n]);
    if (n + 1 < static_cast<std::size_t>(k)) continue;
    ASSERT_EQ(e.status, Status::kOk);
    const Vector3 err = Vector3(e.alpha_p, e.alpha_c, e.alpha_s) - s.truth[n];
    worst = std::max(worst, err.cwiseAbs().maxCoeff());
  }
  // The LS rows reproduce any signal in span(H) exactly up to rounding: the rows are accurate to about
  // cond(H) eps and each output sums K products of size |l| (|P| + A); 1e3 eps covers both for this
  // well-conditioned (2-period) window.
  const double scale = lsq.rows.cwiseAbs().rowwise().sum().maxCoeff() * (12.0 + 1800.0);
  EXPECT_LE(worst, 1e3 * kEps * scale * lsq.condition) << "worst = " << worst;
}

TEST(Adaline, GapsArePredictedThroughAndDoNotDisturbANoiseFreeEstimate) {
  const OscillatorParameters p = model35_parameters();
  const int k = 126;
  Adaline adaline({.nominal = p, .window = k});
  const LinearSignal s = linear_signal(p, 5 * k, -40.0, 900.0, 2.1);
  const LsqCoefficients lsq = lsq_coefficients(p, k);
  const double scale = lsq.rows.cwiseAbs().rowwise().sum().maxCoeff() * (40.0 + 900.0);
  std::vector<bool> missing(s.alpha.size(), false);
  missing[3] = true;  // during warm-up: nothing to predict with
  for (const int n : {200, 201, 202, 300, 380}) missing[static_cast<std::size_t>(n)] = true;  // after
  int gaps_reported = 0;
  for (std::size_t n = 0; n < s.alpha.size(); ++n) {
    const double x = missing[n] ? std::numeric_limits<double>::quiet_NaN() : s.alpha[n];
    const Estimate e = adaline.step(x);
    if (missing[n]) {
      EXPECT_EQ(e.status, Status::kGap) << "n = " << n;
      ++gaps_reported;
    }
    if (n < 3u + static_cast<std::size_t>(k)) {  // the warm-up gap must leave the window first
      EXPECT_TRUE(std::isnan(e.alpha_p)) << "n = " << n;
      continue;
    }
    ASSERT_TRUE(std::isfinite(e.alpha_p)) << "n = " << n;
    // With the true parameters the one-step prediction is exact, so imputed samples equal the missing
    // ones up to rounding: the same tolerance as without gaps, times the few steps of propagation.
    const Vector3 err = Vector3(e.alpha_p, e.alpha_c, e.alpha_s) - s.truth[n];
    EXPECT_LE(err.cwiseAbs().maxCoeff(), 1e4 * kEps * scale * lsq.condition) << "n = " << n;
  }
  EXPECT_EQ(gaps_reported, 6);
}

TEST(Adaline, OnlineAdaptationIsTheWidrowHoffRuleAppliedToEachWindow) {
  const std::uint64_t seed = test::test_seed(502);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const OscillatorParameters p = model35_parameters();
  const int k = 126;
  const Adaline::Options options{.nominal = p, .window = k, .gamma = 0.3};
  Adaline adaline(options);
  AdalineWeights reference_weights = adaline.weights();
  const LinearSignal s = linear_signal(p, 6 * k, 5.0, 300.0, 0.2);
  std::vector<double> history;
  for (std::size_t n = 0; n < s.alpha.size(); ++n) {
    const double x = s.alpha[n] + noise(rng);
    history.push_back(x);
    const Vector3 target = s.truth[n] + Vector3(0.5, 0.0, 0.0);  // a reference the weights must move to
    const Estimate e = adaline.step(x, target, kNeuronP | kNeuronS);
    if (n + 1 < static_cast<std::size_t>(k)) continue;
    // Second formulation: the same update from the window rebuilt from the history.
    const Eigen::Map<const Eigen::VectorXd> window(history.data() + (n + 1 - static_cast<std::size_t>(k)), k);
    const Vector3 outputs = reference_weights * window;
    EXPECT_NEAR(e.alpha_p, outputs(0), 1e-9 * std::abs(outputs(0)) + 1e-12);
    widrow_hoff_update(reference_weights, window, window.squaredNorm(), target - outputs, kNeuronP | kNeuronS,
                       options.gamma, options.eps);
  }
  EXPECT_EQ(adaline.adaptation_count(), static_cast<long>(s.alpha.size()) - k + 1);
  // The running x^T x differs from the recomputed one only by rounding (recomputed every K samples), and
  // the rows drift apart only through those few-ulp differences in the step size.
  EXPECT_LE(test::relative_difference(adaline.weights(), reference_weights), 1e-10);
  // The alpha_C neuron had no reference bit: it kept its start weights exactly.
  EXPECT_EQ(adaline.weights().row(1), Adaline(options).weights().row(1));
  EXPECT_NE(adaline.weights().row(0), Adaline(options).weights().row(0));
}

TEST(Adaline, OnlineAdaptationIsSkippedWhileTheWindowHoldsAnImputedSample) {
  const OscillatorParameters p = model35_parameters();
  const int k = 126;
  Adaline adaline({.nominal = p, .window = k, .gamma = 0.3});
  const LinearSignal s = linear_signal(p, 3 * k, 5.0, 300.0, 0.2);
  for (std::size_t n = 0; n < s.alpha.size(); ++n) {
    const bool gap = n == 150;
    adaline.step(gap ? std::numeric_limits<double>::quiet_NaN() : s.alpha[n], s.truth[n] + Vector3(1.0, 0, 0),
                 kNeuronP);
  }
  // Updates happen for the windows ending at K-1 .. 149 and from 150 + K on, none in between.
  const long expected = (150 - (k - 1)) + (static_cast<long>(s.alpha.size()) - (150 + k));
  EXPECT_EQ(adaline.adaptation_count(), expected);
}

TEST(Adaline, ResetRestoresTheConstructionState) {
  const OscillatorParameters p = model35_parameters();
  const int k = 40;
  Adaline adaline({.nominal = p, .window = k, .gamma = 0.2});
  const AdalineWeights start = adaline.weights();
  const LinearSignal s = linear_signal(p, 3 * k, 1.0, 50.0, 0.4);
  std::vector<Estimate> first;
  for (std::size_t n = 0; n < s.alpha.size(); ++n)
    first.push_back(adaline.step(s.alpha[n], s.truth[n] * 2.0, kAllNeurons));
  EXPECT_NE(adaline.weights(), start);
  adaline.reset();
  EXPECT_EQ(adaline.weights(), start);
  EXPECT_EQ(adaline.adaptation_count(), 0);
  for (std::size_t n = 0; n < s.alpha.size(); ++n) {
    const Estimate e = adaline.step(s.alpha[n], s.truth[n] * 2.0, kAllNeurons);
    ASSERT_EQ(e.status, first[n].status);
    if (e.status == Status::kOk) {
      EXPECT_EQ(e.alpha_p, first[n].alpha_p);  // bit-identical replay
      EXPECT_EQ(e.alpha_s, first[n].alpha_s);
    }
  }
}

TEST(Adaline, ReportsTheWhiteNoiseStandardDeviationOfItsOutput) {
  const OscillatorParameters p = model35_parameters();
  const int k = 126;
  Adaline adaline({.nominal = p, .window = k, .sigma = 2.0});
  for (int n = 0; n < k; ++n) {
    const Estimate e = adaline.step(1.0);
    if (n + 1 == k) {
      // Var(l_P^T v) = sigma^2 ||l_P||^2, the Cramer-Rao bound of the window (lsq_coefficients.hpp).
      EXPECT_DOUBLE_EQ(e.alpha_p_std, 2.0 * lsq_coefficients(p, k).noise_gain());
    }
  }
  Adaline quiet({.nominal = p, .window = k});
  for (int n = 0; n < k; ++n) EXPECT_TRUE(std::isnan(quiet.step(1.0).alpha_p_std));
}

TEST(Adaline, ZeroInitStartsFromZeroWeights) {
  Adaline adaline({.nominal = model35_parameters(), .window = 10, .init = WeightInit::kZero});
  EXPECT_EQ(adaline.weights(), AdalineWeights::Zero(3, 10));
  EXPECT_EQ(parse_weight_init("zero"), WeightInit::kZero);
  EXPECT_EQ(parse_weight_init(to_string(WeightInit::kLeastSquares)), WeightInit::kLeastSquares);
  EXPECT_THROW(parse_weight_init("random"), std::invalid_argument);
}

TEST(Adaline, RejectsBadConfigurationNamingTheParameter) {
  const OscillatorParameters p = model35_parameters();
  EXPECT_NE(invalid_argument_message({.nominal = p, .window = 2}).find("window"), std::string::npos);
  for (const double gamma : {0.0, -0.1, 1.0, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    const std::string message = invalid_argument_message({.nominal = p, .window = 20, .gamma = gamma});
    EXPECT_NE(message.find("gamma"), std::string::npos) << gamma;
    EXPECT_NE(message.find("0 < 2 gamma < 2"), std::string::npos) << message;
  }
  EXPECT_NE(invalid_argument_message({.nominal = p, .window = 20, .eps = 0.0}).find("eps"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message({.nominal = p, .window = 20, .sigma = -1.0}).find("sigma"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message({.nominal = {.omega0 = -1.0}, .window = 20}).find("omega0"),
            std::string::npos);
  const Adaline::Options options{.nominal = p, .window = 20};
  EXPECT_THROW(Adaline(options, AdalineWeights::Zero(3, 19)), std::invalid_argument);
  AdalineWeights bad = AdalineWeights::Zero(3, 20);
  bad(1, 7) = std::numeric_limits<double>::infinity();
  try {
    Adaline adaline(options, bad);
    ADD_FAILURE() << "non-finite weights accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("weights"), std::string::npos);
  }
}

// A ramp of alpha_P of 0.5" per period-long window against sigma 1" (the survey's anomaly flanks): the output
// follows it with the weights' centroid delay and the consistency test's ramp term (consistency_monitor.hpp,
// "Ramps") keeps the rows ok; its prediction variance is 1 + ||g||^2 with g = L^T h + kappa rho, checked against
// the explicit weight vector; the same ramp with a 1" harmonic at 7.85 w0, which the model lacks, is flagged.
TEST(Adaline, ARampOfAlphaPIsNotAMismatchButAHarmonicStillIs) {
  const std::uint64_t seed = test::test_seed(3107);
  ACCELID_SEED_TRACE(seed);
  const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
  const int k = 629;
  const double slope = 0.5 / (k * p.dt);
  const LinearSignal clean = linear_signal(p, 30000, 100.0, 30.0, 0.4);
  {
    // The explicit g: L^T h plus kappa times the ramp's component orthogonal to the rows.
    const AdalineWeights w = initial_weights(p, k, WeightInit::kLeastSquares);
    const Vector2 b = oscillation_basis(p).at(p.dt);
    const Vector3 h(1.0, b(0), b(1));
    Eigen::VectorXd tau(k);
    for (int j = 0; j < k; ++j) tau(j) = j - (k - 1);
    const Eigen::MatrixXd lt = w.transpose();
    const Eigen::VectorXd rho = tau - lt * lt.colPivHouseholderQr().solve(tau);
    const double kappa = (1.0 - h.dot(w * tau)) / rho.dot(tau);
    const Eigen::VectorXd g = lt * h + kappa * rho;
    const Adaline a({.nominal = p, .window = k, .sigma = 1.0});
    EXPECT_NEAR(a.prediction_variance_factor(), 1.0 + g.squaredNorm(), 1e-9);
    EXPECT_NEAR(g.dot(tau), 1.0, 1e-9);  // exact on a ramp
  }
  test::expect_ramp_passes_and_harmonic_is_flagged(
      [&] { return Adaline({.nominal = p, .window = k, .sigma = 1.0}); },
      [&](int n) { return clean.alpha[static_cast<std::size_t>(n)]; }, p.dt, p.omega0, slope,
      static_cast<int>(clean.alpha.size()), 1258, seed);
}

#ifdef EIGEN_RUNTIME_NO_MALLOC
TEST(Adaline, StepDoesNotAllocate) {
  const OscillatorParameters p = model35_parameters();
  const int k = 126;
  Adaline adaline({.nominal = p, .window = k, .sigma = 1.0});
  const LinearSignal s = linear_signal(p, 3 * k, 5.0, 300.0, 0.2);
  std::size_t ok = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  for (std::size_t n = 0; n < s.alpha.size(); ++n) {
    const double x = n % 97 == 50 ? std::numeric_limits<double>::quiet_NaN() : s.alpha[n];
    const Estimate plain = adaline.step(x);
    const Estimate adapted = adaline.step(x, s.truth[n], kAllNeurons);
    // A full update counts whether or not the consistency test alarms (stepping each sample twice is no
    // model the test accepts).
    const auto full = [](Status st) { return st == Status::kOk || st == Status::kModelMismatch; };
    ok += full(plain.status) + full(adapted.status);
  }
  adaline.reset();
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GT(ok, s.alpha.size());
  EXPECT_GT(adaline.window(), 0);
}

TEST(Adaline, AllocationGuardFires) {
  // Meta-test: the guard used above really aborts on an Eigen heap allocation in this build.
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(1000);
        v.setZero();
      },
      "");
}
#endif

}  // namespace
}  // namespace accelid
