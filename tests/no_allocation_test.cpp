// tests/no_allocation_test.cpp: no estimator allocates per sample (docs/performance.md), every one in one place
// and in every build type.
//
// Two guards, because no single one sees everything: a counting global operator new (this file replaces it, so
// it is live in Release, Debug and the sanitizer builds) sees std::vector, std::string, std::function, ...;
// Eigen's heap goes through its own aligned malloc, which only Eigen's guard sees (EIGEN_RUNTIME_NO_MALLOC,
// defined in Debug builds: set_is_malloc_allowed(false) makes an allocation abort). The per-sample calls run
// between the guards; results are stored in preallocated arrays and checked afterwards, because a failing
// gtest assertion allocates itself. The meta-tests at the end show that both guards fire.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/adaptive/adaptive_ekf.hpp"
#include "accelid/estimate/estimator.hpp"
#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/estimate/lsq/sliding_lsq.hpp"
#include "accelid/estimate/window_fit/window_fit.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

void* counted_allocation(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t size) { return counted_allocation(size); }
void* operator new[](std::size_t size) { return counted_allocation(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace accelid {
namespace {

/// Both guards on for the lifetime of the object; allocations() is what the counting operator new saw.
class NoAllocationScope {
 public:
  NoAllocationScope() {
    g_allocations = 0;
    g_counting = true;
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(false);
#endif
  }
  ~NoAllocationScope() { end(); }
  long end() {
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(true);
#endif
    g_counting = false;
    return g_allocations.load();
  }
};

/// The default scenario (noise, a release at 0.5 deg, 300 s) with outliers and with gaps: every 97th sample
/// (`sparse_gaps` false), or three gaps after the first 1000 samples (true: the ADALINE must first see a whole
/// window of measured samples). Every status path of every estimator is taken: warm-up, full windows, gaps,
/// outliers, the LSQ's QR path.
std::vector<double> record(bool sparse_gaps = false) {
  Scenario s = default_scenario();
  s.duration = 300.0;
  s.outlier_rate = 0.01;
  std::vector<double> alpha = simulate(s, test::test_seed(9001)).alpha;
  if (sparse_gaps) {
    for (const std::size_t i : {1000u, 1700u, 2500u}) alpha[i] = kNaN;
  } else {
    for (std::size_t i = 96; i < alpha.size(); i += 97) alpha[i] = kNaN;
  }
  return alpha;
}

/// Runs `step` over `alpha` twice (reset() in between) under both guards; returns the operator new count and
/// fills `statuses` with how often each Status came back (kOk and kModelMismatch are the same full update,
/// the second while the consistency test alarms: the checks below count them together).
template <typename Estimator>
long count_allocations(Estimator& estimator, const std::vector<double>& alpha,
                       std::array<int, kStatusCount>& statuses) {
  statuses = {};
  NoAllocationScope scope;
  for (int pass = 0; pass < 2; ++pass) {
    for (const double x : alpha) ++statuses[static_cast<int>(estimator.step(x).status)];
    estimator.reset();
  }
  return scope.end();
}

TEST(NoAllocation, KalmanFilterStepBothModelsAndTheRunBlockForm) {
  const OscillatorParameters p{};
  for (const StateModel model : {StateModel::kOde, StateModel::kPrecession}) {
    SCOPED_TRACE(to_string(model));
    KalmanFilter filter(p, {.model = model, .sigma = 1.0, .q_r = 1e-4, .q_osc = 1e-6, .gate_chi2 = 10.0});
    std::array<int, kStatusCount> statuses{};
    EXPECT_EQ(count_allocations(filter, record(), statuses), 0);
    EXPECT_GT((statuses[static_cast<int>(Status::kOk)] + statuses[static_cast<int>(Status::kModelMismatch)]),
              0);
    EXPECT_GT(statuses[static_cast<int>(Status::kGap)], 0);
    EXPECT_GT(statuses[static_cast<int>(Status::kOutlier)], 0);
    const std::vector<double> alpha = record();
    std::vector<Estimate> out(alpha.size());
    long run_allocations = 0;
    {
      NoAllocationScope scope;
      filter.run(alpha, out);
      run_allocations = scope.end();
    }
    EXPECT_EQ(run_allocations, 0);
  }
}

TEST(NoAllocation, KalmanFilterTimedStep) {
  // step(alpha, dt) computes Phi(dt) and Q(dt) per sample (closed form and series): still nothing allocated.
  const OscillatorParameters p{};
  for (const PhiChoice phi : {PhiChoice{}, PhiChoice{.method = PhiMethod::kSeries, .series_terms = 6}}) {
    KalmanFilter filter(p, {.phi = phi, .sigma = 1.0, .q_r = 1e-4, .gate_chi2 = 10.0});
    const std::vector<double> alpha = record();
    std::vector<Estimate> out(alpha.size());
    long allocations = 0;
    {
      NoAllocationScope scope;
      for (std::size_t i = 0; i < alpha.size(); ++i)
        out[i] = filter.step(alpha[i], p.dt * (1.0 + 0.03 * static_cast<double>(i % 7) / 7.0));
      allocations = scope.end();
    }
    EXPECT_EQ(allocations, 0);
    EXPECT_GT(filter.sample_count(), 0);
  }
}

TEST(NoAllocation, SlidingLsqDirectRecursiveAndTheGapPath) {
  const OscillatorParameters p{};
  for (const LsqForm form : {LsqForm::kDirect, LsqForm::kRecursive}) {
    SCOPED_TRACE(form == LsqForm::kDirect ? "direct" : "recursive");
    SlidingLsq lsq(p, {.window = 629, .form = form, .sigma = 1.0});
    std::array<int, kStatusCount> statuses{};
    EXPECT_EQ(count_allocations(lsq, record(), statuses), 0);
    EXPECT_GT(statuses[static_cast<int>(Status::kWarmup)], 0);
    EXPECT_GT(statuses[static_cast<int>(Status::kGap)], 0);  // a window with dropouts: the masked QR
    EXPECT_GT((statuses[static_cast<int>(Status::kOk)] + statuses[static_cast<int>(Status::kModelMismatch)]) +
                  statuses[static_cast<int>(Status::kGap)],
              1000);
  }
}

TEST(NoAllocation, AdalineInferenceOnlineAdaptationAndTheTrainingUpdate) {
  const OscillatorParameters p{};
  Adaline adaline({.nominal = p, .window = 629, .sigma = 1.0});
  const std::vector<double> alpha = record(/*sparse_gaps=*/true);
  std::array<int, kStatusCount> statuses{};
  EXPECT_EQ(count_allocations(adaline, alpha, statuses), 0);
  EXPECT_GT((statuses[static_cast<int>(Status::kOk)] + statuses[static_cast<int>(Status::kModelMismatch)]),
            0);
  EXPECT_GT(statuses[static_cast<int>(Status::kGap)], 0);
  // Online adaptation: step with a reference (eq. (21) on every sample with a full measured window).
  const Vector3 reference(100.0, 0.0, 0.0);
  long adaptation_allocations = 0;
  {
    NoAllocationScope scope;
    for (const double x : alpha) (void)adaline.step(x, reference, kAllNeurons);
    adaptation_allocations = scope.end();
  }
  EXPECT_EQ(adaptation_allocations, 0);
  EXPECT_GT(adaline.adaptation_count(), 0);
  // The training inner loop: outputs, x^T x and one Widrow-Hoff update of all neurons on a window.
  AdalineWeights weights = initial_weights(p, 629, WeightInit::kLeastSquares);
  const Eigen::Map<const Eigen::VectorXd> x(alpha.data(), 629);
  long training_allocations = 0;
  {
    NoAllocationScope scope;
    for (int n = 0; n < 50; ++n) {
      const Vector3 error = reference - weights * x;
      widrow_hoff_update(weights, x, x.squaredNorm(), error, kAllNeurons, 1e-3, 1e-9);
    }
    training_allocations = scope.end();
  }
  EXPECT_EQ(training_allocations, 0);
}

TEST(NoAllocation, AdaptiveEkfStepStartUpIncluded) {
  Scenario s = default_scenario();
  s.assumed_omega0 = 1.05 * s.omega0;
  AdaptiveEkf ekf(s.assumed_parameters());
  std::array<int, kStatusCount> statuses{};
  EXPECT_EQ(count_allocations(ekf, record(), statuses), 0);
  EXPECT_GT((statuses[static_cast<int>(Status::kOk)] + statuses[static_cast<int>(Status::kModelMismatch)]),
            0);
}

TEST(NoAllocation, AdaptiveEkfTimedStep) {
  // step(alpha, dt) builds a propagator and Q for the step on the stack: still nothing allocated.
  const Scenario s = default_scenario();
  const OscillatorParameters p = s.assumed_parameters();
  AdaptiveEkf ekf(p);
  // 600 s: the start-up's deferred work (the default step budget) done, then the running filter.
  Scenario longer = s;
  longer.duration = 600.0;
  const std::vector<double> alpha = simulate(longer, test::test_seed(9001)).alpha;
  std::vector<Estimate> out(alpha.size());
  long allocations = 0;
  {
    NoAllocationScope scope;
    for (std::size_t i = 0; i < alpha.size(); ++i)
      out[i] = ekf.step(alpha[i], p.dt * (1.0 + 0.03 * static_cast<double>(i % 7) / 7.0));
    allocations = scope.end();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(ekf.started());
}

TEST(NoAllocation, AdaptiveTrackingThroughADetectedChangeAndTheWholeMemory) {
  // The finite memory's path: a 10" step that the detector signals, then the restarted memory; and the
  // growing memory (--memory whole).
  Scenario s = default_scenario();
  s.alpha_p_step = 10.0;
  s.step_width = 0.01;
  s.duration = 400.0;
  const SimulatedRecord r = simulate(s, 5);
  for (const bool whole : {false, true}) {
    AdaptiveEkf::Options o;
    o.memory_whole = whole;
    AdaptiveEkf ekf(s.assumed_parameters(), o);
    std::array<int, kStatusCount> statuses{};
    EXPECT_EQ(count_allocations(ekf, r.alpha, statuses), 0) << "whole " << whole;
    EXPECT_GT((statuses[static_cast<int>(Status::kOk)] + statuses[static_cast<int>(Status::kModelMismatch)]),
              0);
    if (whole) continue;
    for (const double x : r.alpha) ekf.step(x);
    EXPECT_GE(ekf.changes_detected(), 1);  // the detector's path was taken
  }
}

TEST(NoAllocation, AdaptiveStartupCheckAndReacquisition) {
  // The start-up check's refits (a leading stretch the model does not explain: the element held still for
  // 40 s, then released) and a re-acquisition after a sustained mismatch (w0 jumps by 8 %).
  Scenario s = default_scenario();
  s.duration = 900.0;
  s.omega0_step = 0.08;
  s.omega0_step_time = 450.0;
  const SimulatedRecord r = simulate(s, 5);
  std::vector<double> alpha(400, s.alpha_p);
  alpha.insert(alpha.end(), r.alpha.begin(), r.alpha.end());
  AdaptiveEkf ekf(s.assumed_parameters());
  std::array<int, kStatusCount> statuses{};
  EXPECT_EQ(count_allocations(ekf, alpha, statuses), 0);
  for (const double x : alpha) ekf.step(x);
  EXPECT_GE(ekf.reacquisitions(), 1);  // the re-acquisition's path was taken
}

TEST(NoAllocation, WindowFitWarmupAcquisitionGapsAndOutliers) {
  // The acquisition (frequency search, converged fit) runs inside the guarded loop, twice (reset()).
  WindowFit fit(default_scenario().assumed_parameters(), {});
  std::array<int, kStatusCount> statuses{};
  EXPECT_EQ(count_allocations(fit, record(), statuses), 0);
  EXPECT_GT(statuses[static_cast<int>(Status::kWarmup)], 0);
  EXPECT_GT((statuses[static_cast<int>(Status::kOk)] + statuses[static_cast<int>(Status::kModelMismatch)]),
            0);
  EXPECT_GT(statuses[static_cast<int>(Status::kGap)], 0);
  EXPECT_GT(statuses[static_cast<int>(Status::kOutlier)], 0);
  EXPECT_EQ(fit.acquisitions(), 0);  // reset() after the second pass
}

TEST(NoAllocation, TheEstimatorInterfaceAddsNone) {
  // The command line and the evaluation call every method through Estimator (one virtual call).
  const OscillatorParameters p{};
  std::vector<std::unique_ptr<Estimator>> estimators;
  estimators.push_back(make_estimator<KalmanFilter>("kalman", p, KalmanFilter::Options{.sigma = 1.0}));
  estimators.push_back(make_estimator<SlidingLsq>("lsq", p, SlidingLsq::Options{.window = 629}));
  estimators.push_back(make_estimator<Adaline>("adaline", Adaline::Options{.nominal = p, .window = 629}));
  estimators.push_back(make_estimator<AdaptiveEkf>("adaptive", p, AdaptiveEkf::Options{}));
  const std::vector<double> alpha = record(/*sparse_gaps=*/true);
  for (auto& estimator : estimators) {
    SCOPED_TRACE(std::string(estimator->name()));
    std::array<int, kStatusCount> statuses{};
    EXPECT_EQ(count_allocations(*estimator, alpha, statuses), 0);
    EXPECT_GT((statuses[static_cast<int>(Status::kOk)] + statuses[static_cast<int>(Status::kModelMismatch)]),
              0);
  }
}

// ---- the guards themselves ----------------------------------------------------------------------------------

TEST(NoAllocation, TheCountingOperatorNewSeesAnAllocation) {
  long seen = 0;
  {
    NoAllocationScope scope;
    auto* v = new std::vector<double>(16);
    seen = scope.end();
    delete v;
  }
  EXPECT_GE(seen, 1);
}

#ifdef EIGEN_RUNTIME_NO_MALLOC
TEST(NoAllocationDeathTest, EigensGuardAbortsOnAnEigenHeapAllocation) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(1000);
        v.setOnes();
        std::printf("%g\n", v.sum());
      },
      "");
}
#endif

}  // namespace
}  // namespace accelid
