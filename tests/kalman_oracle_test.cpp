// tests/kalman_oracle_test.cpp: the hand-tuned KalmanFilter::step (internal coordinates, one triangle of P,
// 2-vector rows, products that skip the structural zeros and ones) against a plain dense textbook Kalman
// filter written here in the model's own coordinates from the header's equations:
//     x- = Phi x,  P- = Phi P Phi^T + Q,  y = z - C x-,  S = C P- C^T + L,  K = P- C^T / S,
//     x = x- + K y,  P = (I - K C) P- (I - K C)^T + K L K^T,
// started at the first finite sample from the prior of the header ((16)-(17)) and updated with it.
// The oracle takes Phi, Q and C from the filter's accessors (their correctness is transition_test's), so what
// is tested here is the step itself: same estimates, std, NIS and covariance to rounding, for both state models
// and equilibria, with process noise, gaps and the innovation gate. For kPrecession the oracle runs, like the
// library, in the coordinates x_int = T x, T = [[1,1,0],[0,0,1],[0,1,0]] (the header's "Numerics"): with
// C = [1 1 0] taken literally the textbook filter itself loses digits to cancellation in the first samples,
// and an oracle must be more accurate than what it checks.
//
// Tolerance. Both filters are exponentially stable recursions, so rounding differences do not accumulate:
// each step adds O(eps) relative error that the next steps contract. The two differ only in the order of
// operations, a few dozen roundings per step, relative to the largest quantity in play (the prior std of
// 1800", or |alpha_P|). The bound 1e-11 of that scale is ~5e4 eps; the printed worst case shows the margin.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

struct DenseKalman {
  Matrix3 phi, q;
  RowVector3 c;
  double l = 0.0, gate = 0.0;
  Vector3 x = Vector3::Zero();
  Matrix3 p = Matrix3::Zero();
  bool initialised = false;
  double s_condition =
      1.0;  // (|C| |P-| |C|^T + L) / S: how much rounding in P- the innovation variance amplifies

  Matrix3 t = Matrix3::Identity(), t_inv = Matrix3::Identity();  // x_int = t x

  explicit DenseKalman(const KalmanFilter& f) {
    const KalmanFilter::Options& o = f.options();
    if (o.model == StateModel::kPrecession) {
      t << 1, 1, 0, 0, 0, 1, 0, 1, 0;
      t_inv << 1, 0, -1, 0, 0, 1, 0, 1, 0;
    }
    phi = t * f.transition() * t_inv;
    q = t * f.process_noise() * t.transpose();
    c = f.measurement() * t_inv;
    l = o.sigma * o.sigma;
    gate = o.gate_chi2;
  }
  Vector3 model_state() const { return t_inv * x; }
  Matrix3 model_covariance() const { return t_inv * p * t_inv.transpose(); }

  void initialise(double z, const KalmanFilter::Options& o, double omega0) {
    Vector3 x0;
    Matrix3 p0;
    if (o.model == StateModel::kOde) {
      x0 << z, 0.0, o.r0;
      p0 = Vector3(o.a_max * o.a_max, omega0 * omega0 * o.a_max * o.a_max, o.sigma_r0 * o.sigma_r0)
               .asDiagonal();
    } else {
      x0 << z - o.r0, o.r0, 0.0;
      p0 = Vector3(o.a_max * o.a_max, o.sigma_r0 * o.sigma_r0, o.a_max * o.a_max).asDiagonal();
    }
    x = t * x0;
    p = t * p0 * t.transpose();
    initialised = true;
  }

  // Returns NIS (NaN at a gap) and whether the sample was used.
  std::pair<double, bool> update(double z) {
    const double s = (c * p * c.transpose())(0, 0) + l;
    s_condition = ((c.cwiseAbs() * p.cwiseAbs() * c.cwiseAbs().transpose())(0, 0) + l) / s;
    const double y = z - (c * x)(0, 0);
    const double nis = y * y / s;
    if (gate > 0.0 && nis > gate) return {nis, false};
    const Vector3 k = p * c.transpose() / s;
    const Matrix3 a = Matrix3::Identity() - k * c;
    x += k * y;
    p = a * p * a.transpose() + k * l * k.transpose();
    return {nis, true};
  }

  void predict() {
    x = phi * x;
    p = phi * p * phi.transpose() + q;
  }
};

struct Case {
  StateModel model;
  Equilibrium equilibrium;
  double q_r, q_osc, gate;
};

std::string describe(const Case& c) {
  return std::string(to_string(c.model)) + " " + std::string(to_string(c.equilibrium)) +
      " q_r=" + std::to_string(c.q_r) + " q_osc=" + std::to_string(c.q_osc) +
      " gate=" + std::to_string(c.gate);
}

TEST(KalmanOracle, HandTunedStepEqualsTheDenseTextbookFilter) {
  const std::uint64_t seed = test::test_seed(20);
  ACCELID_SEED_TRACE(seed);
  const Case cases[] = {
      {StateModel::kOde, Equilibrium::kStable, 0.0, 0.0, 0.0},
      {StateModel::kOde, Equilibrium::kStable, 1e-4, 1e-3, 29.7},
      {StateModel::kOde, Equilibrium::kUnstable, 1e-4, 0.0, 0.0},
      {StateModel::kPrecession, Equilibrium::kStable, 0.0, 0.0, 0.0},
      {StateModel::kPrecession, Equilibrium::kStable, 1e-4, 1e-3, 29.7},
      {StateModel::kPrecession, Equilibrium::kUnstable, 1e-4, 0.0, 0.0},
  };
  double worst = 0.0;
  for (const Case& cs : cases) {
    SCOPED_TRACE(describe(cs));
    const bool unstable = cs.equilibrium == Equilibrium::kUnstable;
    const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1, .equilibrium = cs.equilibrium};
    KalmanFilter::Options o;
    o.model = cs.model;
    o.sigma = 1.0;
    o.q_r = cs.q_r;
    o.q_osc = cs.q_osc;
    o.gate_chi2 = cs.gate;
    o.noise_model =
        NoiseModelKind::kWhite;  // the textbook filter has white noise; the model has its own tests
    o.r0 = 90.0;
    KalmanFilter filter(p, o);
    DenseKalman oracle(filter);
    const KalmanFilter::Options& used = filter.options();

    // A damped swing about 100" (a slow growth from 10" near the unstable equilibrium, kept short so it stays
    // far from overflow), 1" noise, a gap every 97th sample, a 40" outlier every 211th.
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    const int n = unstable ? 600 : 3000;
    const double scale = std::max(100.0, used.a_max);
    int gaps = 0, rejected = 0;
    for (int i = 0; i < n; ++i) {
      const double t = i * p.dt;
      const double swing =
          unstable ? 10.0 * std::cosh(0.095 * t) : 1800.0 * std::exp(-p.xi * t) * std::cos(0.1 * t);
      double z = 100.0 + swing + noise(rng);
      if (i % 211 == 150) z += 40.0;
      if (i % 97 == 50) z = kNaN;

      const Estimate e = filter.step(z);
      double nis = kNaN;
      bool used_sample = false;
      if (!oracle.initialised) {
        if (std::isfinite(z)) {
          oracle.initialise(z, used, p.omega0);
          std::tie(nis, used_sample) = oracle.update(z);
        }
      } else {
        oracle.predict();
        if (std::isfinite(z)) std::tie(nis, used_sample) = oracle.update(z);
      }
      if (!oracle.initialised) continue;

      if (!std::isfinite(z)) {
        ASSERT_EQ(e.status, Status::kGap) << "sample " << i;
        ++gaps;
      } else if (!used_sample) {
        ASSERT_EQ(e.status, Status::kOutlier) << "sample " << i;
        ++rejected;
      } else {
        ASSERT_NE(e.status, Status::kOutlier) << "sample " << i;
        ASSERT_NE(e.status, Status::kGap) << "sample " << i;
      }
      // R is the last internal coordinate in both models.
      const double d_alpha_p = std::abs(e.alpha_p - oracle.x(2)) / scale;
      const double d_std = std::abs(e.alpha_p_std - std::sqrt(oracle.p(2, 2))) / scale;
      const double d_cov =
          (filter.covariance() - oracle.model_covariance()).cwiseAbs().maxCoeff() / (scale * scale);
      const double d_state = (filter.state() - oracle.model_state()).cwiseAbs().maxCoeff() / scale;
      worst = std::max({worst, d_alpha_p, d_std, d_cov, d_state});
      ASSERT_LE(d_alpha_p, 1e-11) << "sample " << i;
      ASSERT_LE(d_std, 1e-11) << "sample " << i;
      ASSERT_LE(d_cov, 1e-11) << "sample " << i;
      ASSERT_LE(d_state, 1e-11) << "sample " << i;
      if (std::isfinite(z)) {
        // The textbook S = C P- C^T + L cancels where C = [1 1 0] meets a large prior (the reason the library
        // works in other coordinates), so the oracle's own NIS is only good to s_condition roundings.
        ASSERT_LE(std::abs(e.nis - nis), 1e-11 * std::max(1.0, nis) * oracle.s_condition) << "sample " << i;
      }
    }
    EXPECT_GE(gaps, n / 97);  // the gap path was taken ...
    if (cs.gate > 0.0) EXPECT_GE(rejected, n / 211 / 2);  // ... and, with a gate, the rejection path
  }
  std::printf("worst relative difference from the dense textbook filter: %.3g (bound 1e-11)\n", worst);
}

// The timed step, step(z, h): the same dense textbook filter with the per-step Phi(h) = e^{A h} (transition.hpp's
// closed form or series at h) and Q(h) = Q h / dt (the header's "Time steps"), on steps that jitter by 5 % of dt
// (std) and with gaps, for both state models and both Phi methods. Same tolerance as above.
TEST(KalmanOracle, TimedStepEqualsTheDenseTextbookFilterWithThePerStepPhi) {
  const std::uint64_t seed = test::test_seed(21);
  ACCELID_SEED_TRACE(seed);
  struct TimedCase {
    StateModel model;
    PhiChoice phi;
    double q_r, q_osc;
  };
  const TimedCase cases[] = {
      {StateModel::kOde, {}, 0.0, 0.0},
      {StateModel::kOde, {}, 1e-4, 1e-3},
      {StateModel::kPrecession, {}, 1e-4, 1e-3},
      {StateModel::kOde, {.method = PhiMethod::kSeries, .series_terms = 4}, 1e-4, 0.0},
  };
  double worst = 0.0;
  for (const TimedCase& cs : cases) {
    SCOPED_TRACE(std::string(to_string(cs.model)) +
                 (cs.phi.method == PhiMethod::kSeries ? " series" : " closed"));
    const OscillatorParameters p{.omega0 = 0.1, .xi = 0.005, .dt = 0.1};
    KalmanFilter::Options o;
    o.model = cs.model;
    o.phi = cs.phi;
    o.sigma = 1.0;
    o.q_r = cs.q_r;
    o.q_osc = cs.q_osc;
    o.r0 = 90.0;
    KalmanFilter filter(p, o);
    DenseKalman oracle(filter);
    const Matrix3 q_nominal = oracle.q;
    const KalmanFilter::Options& used = filter.options();
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    const double scale = std::max(100.0, used.a_max);
    double t = 0.0;
    for (int i = 0; i < 3000; ++i) {
      const double h = p.dt * (1.0 + 0.05 * std::clamp(normal(rng), -4.0, 4.0));
      if (i > 0) t += h;
      double z = 100.0 + 1800.0 * std::exp(-p.xi * t) * std::cos(0.1 * t) + normal(rng);
      if (i % 97 == 50) z = kNaN;
      const Estimate e = i == 0 ? filter.step(z) : filter.step(z, h);
      if (!oracle.initialised) {
        if (std::isfinite(z)) {
          oracle.initialise(z, used, p.omega0);
          (void)oracle.update(z);
        }
      } else {
        OscillatorParameters ph = p;
        ph.dt = h;
        const Matrix3 phi_model = cs.phi.method == PhiMethod::kSeries
            ? transition_series(cs.model, ph, cs.phi.series_terms)
            : transition_closed_form(cs.model, ph);
        oracle.phi = oracle.t * phi_model * oracle.t_inv;
        oracle.q = q_nominal * (h / p.dt);
        oracle.predict();
        if (std::isfinite(z)) (void)oracle.update(z);
      }
      if (!oracle.initialised) continue;
      ASSERT_EQ(e.status == Status::kGap, !std::isfinite(z)) << "sample " << i;
      const double d_state = (filter.state() - oracle.model_state()).cwiseAbs().maxCoeff() / scale;
      const double d_cov =
          (filter.covariance() - oracle.model_covariance()).cwiseAbs().maxCoeff() / (scale * scale);
      worst = std::max({worst, d_state, d_cov});
      ASSERT_LE(d_state, 1e-11) << "sample " << i;
      ASSERT_LE(d_cov, 1e-11) << "sample " << i;
    }
    // A timed step of exactly the nominal dt is the nominal step, bit for bit.
    KalmanFilter a(p, o), b(p, o);
    for (int i = 0; i < 50; ++i) {
      const double z = 100.0 + 1800.0 * std::cos(0.01 * i) + normal(rng);
      ASSERT_EQ(a.step(z).alpha_p, b.step(z, p.dt).alpha_p) << "sample " << i;
    }
  }
  std::printf("timed step: worst relative difference from the dense textbook filter: %.3g (bound 1e-11)\n",
              worst);
}

}  // namespace
}  // namespace accelid
