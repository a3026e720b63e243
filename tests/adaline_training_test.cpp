#include "accelid/estimate/adaline/adaline_training.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "accelid/estimate/adaline/adaline.hpp"
#include "accelid/estimate/lsq/lsq_coefficients.hpp"
#include "accelid/evaluate/simulated_training.hpp"
#include "accelid/model/oscillation.hpp"
#include "accelid/simulate/scenario.hpp"
#include "accelid/simulate/simulator.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// docs/theory.md 3.5: K = 126 samples at dt = 1 s is 2 periods of the default element.
constexpr int kWindow = 126;
OscillatorParameters true_parameters() { return {.omega0 = 0.1, .xi = 0.005, .dt = 1.0}; }
/// The nominal parameters of a 5 %-wrong w0.
OscillatorParameters wrong_parameters() { return {.omega0 = 0.105, .xi = 0.005, .dt = 1.0}; }

void measured(const std::string& what) { std::printf("[ measured ] %s\n", what.c_str()); }
std::string num(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", x);
  return buffer;
}
std::string num(std::size_t x) { return std::to_string(x); }

/// How synthetic windows are drawn: alpha_P ~ U(-p_max, p_max), amplitude at the newest sample
/// ~ U(a_min, a_max), phase ~ U(0, 2 pi), white noise of std sigma on every sample.
struct WindowDraw {
  double p_max = 1000.0;
  double a_min = 500.0;
  double a_max = 1500.0;
  double sigma = 0.0;
};

/// `count` windows of the linear model of `truth` (lsq_coefficients.hpp: local time tau_j = (j - K + 1) dt,
/// amplitudes at the newest sample), with references (alpha_P, alpha_C, alpha_S).
TrainingSet synthetic_set(const OscillatorParameters& truth, std::size_t count, const WindowDraw& draw,
                          std::mt19937_64& rng) {
  const OscillationBasis basis = oscillation_basis(truth);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  TrainingSet set(kWindow);
  std::vector<double> window(kWindow);
  for (std::size_t q = 0; q < count; ++q) {
    const double p = draw.p_max * (2.0 * unit(rng) - 1.0);
    const double amplitude = draw.a_min + (draw.a_max - draw.a_min) * unit(rng);
    const double phase = 2.0 * 3.14159265358979323846 * unit(rng);
    const double c = amplitude * std::cos(phase);
    const double s = amplitude * std::sin(phase);
    for (int j = 0; j < kWindow; ++j) {
      const Vector2 b = basis.at((j - kWindow + 1) * truth.dt);
      window[static_cast<std::size_t>(j)] = p + c * b(0) + s * b(1) + draw.sigma * noise(rng);
    }
    set.add_window(window, Vector3(p, c, s));
  }
  return set;
}

double leakage(const AdalineWeights& weights) {
  return oscillation_leakage(weights.row(0), oscillation_basis(true_parameters()), true_parameters().dt);
}

std::string trainer_message(const TrainingOptions& options) {
  try {
    AdalineTrainer trainer(options);
  } catch (const std::invalid_argument& e) { return e.what(); }
  return {};
}

// docs/theory.md 3.5.1: noise-free windows lie in span(H); NLMS from zero converges to the minimum-norm solution
// of H^T l_i = e_i, which is row i of the LS pseudo-inverse.
TEST(AdalineTraining, NoiseFreeTrainingFromZeroConvergesToTheLeastSquaresRows) {
  const std::uint64_t seed = test::test_seed(511);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  // alpha_P and the oscillation of comparable size: NLMS converges along each direction of span(H) at a
  // rate proportional to that direction's share of x^T x, so a tiny alpha_P spread would slow the DC
  // direction (the test would need more than the 2e4 steps of docs/theory.md 3.5).
  const TrainingSet training = synthetic_set(true_parameters(), 200, {}, rng);
  const TrainingSet validation = synthetic_set(true_parameters(), 50, {}, rng);
  TrainingOptions options;
  options.gamma = 0.5;
  options.max_epochs = 100;  // 100 epochs x 200 windows = 2e4 updates, as in docs/theory.md 3.5
  options.patience = 100;
  options.sigma_dk = 1e-150;  // noise-free: the bound is ~0 and never stops training early
  AdalineWeights weights = initial_weights(true_parameters(), kWindow, WeightInit::kZero);
  const TrainingResult result = AdalineTrainer(options).train(weights, training, validation);
  const CoefficientMatrix lsq = lsq_coefficients(true_parameters(), kWindow).rows;
  const double deviation = (weights - AdalineWeights(lsq)).cwiseAbs().maxCoeff();
  measured("max |l - l_LS| = " + num(deviation) + " after " + num(result.updates) + " updates, reason " +
           std::string(to_string(result.reason)));
  EXPECT_EQ(result.status, Status::kOk);
  EXPECT_EQ(result.neurons, kAllNeurons);
  EXPECT_LE(result.updates, 20000u);
  // docs/theory.md 3.5.1 asks 1e-10 (it reached 1e-16): all three rows, entries of size ~1/K and ~2/K.
  EXPECT_LE((weights.row(0) - lsq.row(0)).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LE(deviation, 1e-10);
}

// docs/theory.md 3.5.2: started from the LS rows of a 5 %-wrong w0 and trained on the true element, the bias is
// removed while the noise gain hardly moves.
TEST(AdalineTraining, TrainingRemovesTheBiasOfAFivePercentFrequencyError) {
  const std::uint64_t seed = test::test_seed(512);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const TrainingSet training = synthetic_set(true_parameters(), 500, {}, rng);
  const TrainingSet validation = synthetic_set(true_parameters(), 100, {}, rng);
  TrainingOptions options;
  options.gamma = 0.5;
  options.max_epochs = 10;  // 5000 updates
  options.patience = 10;
  options.sigma_dk = 1e-150;
  AdalineWeights weights = initial_weights(wrong_parameters(), kWindow, WeightInit::kLeastSquares);
  const double before = leakage(weights);
  const TrainingResult result = AdalineTrainer(options).train(weights, training, validation);
  const double after = leakage(weights);
  const double ls_gain = lsq_coefficients(true_parameters(), kWindow).noise_gain();
  const double gain = weights.row(0).norm();
  measured("worst-case bias per unit amplitude " + num(before) + " -> " + num(after) + " (ratio " +
           num(before / after) + "), noise gain / LS - 1 = " + num(gain / ls_gain - 1.0) + ", " +
           num(result.updates) + " updates");
  EXPECT_GE(before, 0.03);  // docs/theory.md 3.4: about |eps| = 5 % per unit amplitude
  EXPECT_LE(after, before / 1000.0);
  EXPECT_NEAR(gain / ls_gain, 1.0, 0.01);
  // The DC gain stays 1: alpha_P itself is not scaled (every training window constrains l^T 1 = 1).
  EXPECT_NEAR(weights.row(0).sum(), 1.0, 1e-9);
}

// docs/theory.md 3.5.4: the paper's one-shot rule (22) cannot see a bias below ~0.6 sigma_DK, the validation
// rule can. The biased estimator here has a worst-case bias of 0.3 sigma_DK.
TEST(AdalineTraining, PaperRulePassesABiasedEstimatorThatTheValidationRuleRejects) {
  const std::uint64_t seed = test::test_seed(513);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const double sigma = 1.0;
  const AdalineWeights start = initial_weights(wrong_parameters(), kWindow, WeightInit::kLeastSquares);
  // Amplitude at the newest sample such that the worst-case bias over phase is 0.3 sigma.
  const double amplitude = 0.3 * sigma / leakage(start);
  const WindowDraw draw{.p_max = 5.0, .a_min = amplitude, .a_max = amplitude, .sigma = sigma};
  const TrainingSet training = synthetic_set(true_parameters(), 3000, draw, rng);
  const TrainingSet validation = synthetic_set(true_parameters(), 1000, draw, rng);
  const TrainingSet test_set = synthetic_set(true_parameters(), 2000, draw, rng);
  TrainingOptions options;
  options.gamma = 0.05;
  options.sigma_dk = sigma;
  options.neurons = kNeuronP;
  options.max_epochs = 20;
  options.patience = 3;

  // The test criterion, independent of training: MSE on fresh windows against the floor v of the weights.
  // An unbiased estimator has MSE = v chi^2_N / N: mean v, std v sqrt(2/N). 4 sigma of that spread:
  const double resolution = 4.0 * std::sqrt(2.0 / static_cast<double>(test_set.size()));
  const auto excess = [&](const AdalineWeights& w) {
    return mean_squared_error(w, test_set, kNeuronP) / noise_floor(w, kNeuronP, sigma, 0.0) - 1.0;
  };

  options.stopping = StoppingRule::kPaper;
  AdalineWeights paper = start;
  const TrainingResult paper_result = AdalineTrainer(options).train(paper, training, validation);

  options.stopping = StoppingRule::kValidation;
  AdalineWeights sound = start;
  std::vector<TrainingProgress> progress;
  const TrainingResult sound_result = AdalineTrainer(options).train(
      sound, training, validation, [&](const TrainingProgress& p) { progress.push_back(p); });

  measured("paper rule: " + num(paper_result.updates) + " updates, bias " + num(leakage(paper) * amplitude) +
           "\", test MSE / floor - 1 = " + num(excess(paper)));
  measured("validation rule: " + num(sound_result.updates) + " updates, " +
           std::string(to_string(sound_result.reason)) + ", bias " + num(leakage(sound) * amplitude) +
           "\", test MSE / floor - 1 = " + num(excess(sound)) + " (resolution " + num(resolution) + ")");

  // (22) passes at once: |error| <= 0.3 + noise of std sigma ||l_P|| = 0.09 stays under 0.577 sigma except
  // with probability ~1e-3 per window (3 sigma), so more than 5 updates has probability ~1e-15.
  EXPECT_EQ(paper_result.reason, StopReason::kPaperTolerance);
  EXPECT_LE(paper_result.updates, 5u);
  EXPECT_GE(leakage(paper) * amplitude, 0.25 * sigma);  // the bias is still there
  EXPECT_GT(excess(paper), resolution);  // and an independent test set sees it

  // The validation rule trains until the MSE reaches the floor of an unbiased estimator.
  EXPECT_EQ(sound_result.reason, StopReason::kReachedBound);
  EXPECT_EQ(sound_result.status, Status::kOk);
  EXPECT_LE(sound_result.validation_mse,
            sound_result.bound * (1.0 + 3.0 * std::sqrt(2.0 / static_cast<double>(validation.size()))));
  EXPECT_LT(excess(sound), resolution);
  EXPECT_LE(leakage(sound) * amplitude, 0.1 * sigma);
  // Progress came once per epoch, from epoch 0 (the start weights), with the bound of the weights.
  ASSERT_EQ(progress.size(), static_cast<std::size_t>(sound_result.epochs) + 1);
  for (std::size_t e = 0; e < progress.size(); ++e) {
    EXPECT_EQ(progress[e].epoch, static_cast<int>(e));
    EXPECT_GT(progress[e].bound, 0.0);
  }
  EXPECT_GT(progress.front().validation_mse, 3.0 * progress.front().bound);  // rejected at the start
}

TEST(AdalineTraining, SameSeedGivesTheSameWeights) {
  const std::uint64_t seed = test::test_seed(514);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const WindowDraw draw{.p_max = 5.0, .a_min = 5.0, .a_max = 10.0, .sigma = 1.0};
  const TrainingSet training = synthetic_set(true_parameters(), 300, draw, rng);
  const TrainingSet validation = synthetic_set(true_parameters(), 100, draw, rng);
  TrainingOptions options;
  options.gamma = 0.1;
  options.max_epochs = 3;
  options.min_relative_improvement = 0.0;
  const AdalineWeights start = initial_weights(wrong_parameters(), kWindow, WeightInit::kLeastSquares);
  const auto run = [&](std::uint64_t shuffle_seed) {
    options.seed = shuffle_seed;
    AdalineWeights w = start;
    AdalineTrainer(options).train(w, training, validation);
    return w;
  };
  const AdalineWeights first = run(7);
  EXPECT_EQ(run(7), first);  // bit for bit
  EXPECT_NE(run(8), first);  // the seed does change the visiting order
}

TEST(AdalineTraining, RejectsBadOptionsNamingTheParameter) {
  for (const double gamma : {0.0, -0.5, 1.0, 2.0, kNaN}) {
    TrainingOptions o;
    o.gamma = gamma;
    const std::string message = trainer_message(o);
    EXPECT_NE(message.find("gamma"), std::string::npos) << gamma;
    EXPECT_NE(message.find("0 < 2 gamma < 2"), std::string::npos) << message;
  }
  const auto field_named = [](TrainingOptions o, const char* field) {
    return trainer_message(o).find(field) != std::string::npos;
  };
  TrainingOptions o;
  EXPECT_EQ(trainer_message(o), "");
  o = {};
  o.eps = 0.0;
  EXPECT_TRUE(field_named(o, "eps"));
  o = {};
  o.max_epochs = 0;
  EXPECT_TRUE(field_named(o, "max_epochs"));
  o = {};
  o.sigma_dk = 0.0;
  EXPECT_TRUE(field_named(o, "sigma_dk"));
  o = {};
  o.patience = 0;
  EXPECT_TRUE(field_named(o, "patience"));
  o = {};
  o.min_relative_improvement = 1.0;
  EXPECT_TRUE(field_named(o, "min_relative_improvement"));
  o = {};
  o.reference_variance = -1.0;
  EXPECT_TRUE(field_named(o, "reference_variance"));
  o = {};
  o.neurons = 0u;
  EXPECT_TRUE(field_named(o, "neurons"));
  o.neurons = 8u;
  EXPECT_TRUE(field_named(o, "neurons"));
}

TEST(AdalineTraining, TrainRejectsInconsistentInputs) {
  std::mt19937_64 rng(1);
  const TrainingSet training = synthetic_set(true_parameters(), 10, {}, rng);
  const TrainingSet empty(kWindow);
  AdalineWeights weights = initial_weights(true_parameters(), kWindow, WeightInit::kZero);
  const AdalineTrainer trainer{TrainingOptions{}};
  EXPECT_THROW(trainer.train(weights, training, empty), std::invalid_argument);  // validation rule, no set
  EXPECT_THROW(trainer.train(weights, empty, training), std::invalid_argument);  // nothing to train on
  AdalineWeights narrow = AdalineWeights::Zero(3, kWindow - 1);
  EXPECT_THROW(trainer.train(narrow, training, training), std::invalid_argument);
  TrainingOptions paper;
  paper.stopping = StoppingRule::kPaper;
  EXPECT_NO_THROW(AdalineTrainer(paper).train(weights, training, empty));  // (22) needs no validation set
}

TEST(AdalineTraining, WindowsAreCutFromARecordWithStrideSkippingNaN) {
  constexpr int k = 10;
  std::vector<double> alpha(50), alpha_p(50), alpha_c(50);
  for (std::size_t i = 0; i < alpha.size(); ++i) {
    alpha[i] = static_cast<double>(i);
    alpha_p[i] = 1000.0 + static_cast<double>(i);
    alpha_c[i] = -static_cast<double>(i);
  }
  alpha[20] = kNaN;  // kills the window ending at 23 (samples 14..23) only
  alpha_p[37] = kNaN;  // no reference for the window ending at 37
  TrainingSet set(k);
  const std::size_t added = set.add_record({alpha, alpha_p, alpha_c, {}}, 7);  // ends 9, 16, 23, 30, 37, 44
  EXPECT_EQ(added, 4u);
  EXPECT_EQ(set.size(), 4u);
  EXPECT_EQ(set.skipped_windows(), 2u);
  EXPECT_EQ(set.neurons(), kNeuronP | kNeuronC);  // no alpha_s_true column
  const std::size_t ends[] = {9, 16, 30, 44};
  for (std::size_t n = 0; n < set.size(); ++n) {
    // Oldest first, and the references are the truth at the newest sample (types.hpp convention).
    for (int j = 0; j < k; ++j)
      EXPECT_EQ(set.input(n)(j), static_cast<double>(ends[n] - 9 + static_cast<std::size_t>(j)));
    EXPECT_EQ(set.reference(n)(0), alpha_p[ends[n]]);
    EXPECT_EQ(set.reference(n)(1), alpha_c[ends[n]]);
    EXPECT_TRUE(std::isnan(set.reference(n)(2)));
  }
  // Column lengths must agree; the message names the column.
  std::vector<double> short_column(49, 0.0);
  try {
    set.add_record({alpha, alpha_p, {}, short_column}, 1);
    ADD_FAILURE() << "length mismatch accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("alpha_s_true"), std::string::npos) << e.what();
  }
  EXPECT_THROW(set.add_record({alpha, alpha_p, {}, {}}, 0), std::invalid_argument);
  // A single window: wrong length throws, non-finite data is skipped and counted.
  EXPECT_THROW(set.add_window(std::vector<double>(k + 1, 0.0), Vector3::Zero()), std::invalid_argument);
  EXPECT_FALSE(set.add_window(std::vector<double>(k, kNaN), Vector3::Zero()));
  EXPECT_EQ(set.skipped_windows(), 3u);
}

TEST(AdalineTraining, WithoutAmplitudeReferencesOnlyTheAlphaPNeuronIsTrained) {
  const std::uint64_t seed = test::test_seed(515);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const TrainingSet full = synthetic_set(true_parameters(), 200, {}, rng);
  TrainingSet p_only(kWindow);
  for (std::size_t n = 0; n < full.size(); ++n) {
    const Eigen::VectorXd x = full.input(n);
    p_only.add_window({x.data(), static_cast<std::size_t>(x.size())},
                      Vector3(full.reference(n)(0), kNaN, kNaN));
  }
  EXPECT_EQ(p_only.neurons(), kNeuronP);
  auto [training, validation] = p_only.split_tail(0.25);
  EXPECT_EQ(training.size(), 150u);
  EXPECT_EQ(validation.size(), 50u);
  AdalineWeights weights = initial_weights(wrong_parameters(), kWindow, WeightInit::kLeastSquares);
  const AdalineWeights start = weights;
  TrainingOptions options;  // asks for all three neurons
  options.sigma_dk = 1e-150;
  options.max_epochs = 5;
  const TrainingResult result = AdalineTrainer(options).train(weights, training, validation);
  EXPECT_EQ(result.neurons, kNeuronP);
  EXPECT_EQ(weights.row(1), start.row(1));  // keeps its start weights exactly
  EXPECT_EQ(weights.row(2), start.row(2));
  EXPECT_LT(leakage(weights), leakage(start) / 100.0);
}

TEST(AdalineTraining, AppendAndSplitKeepWindowsAndReferences) {
  std::mt19937_64 rng(3);
  TrainingSet a = synthetic_set(true_parameters(), 5, {}, rng);
  const TrainingSet b = synthetic_set(true_parameters(), 3, {}, rng);
  a.append(b);
  ASSERT_EQ(a.size(), 8u);
  EXPECT_EQ(a.input(6), b.input(1));
  EXPECT_EQ(a.reference(7), b.reference(2));
  const auto [head, tail] = a.split_tail(0.5);
  EXPECT_EQ(head.size() + tail.size(), 8u);
  EXPECT_EQ(tail.input(tail.size() - 1), b.input(2));
  EXPECT_THROW(a.append(TrainingSet(kWindow + 1)), std::invalid_argument);
  EXPECT_THROW(a.split_tail(1.0), std::invalid_argument);
}

/// rms error of alpha_P of `weights` (and of the nominal LS rows) over `records` fresh simulated records.
struct Evaluation {
  double trained_rms = 0.0;
  double ls_rms = 0.0;
};
Evaluation evaluate_on_records(const Scenario& scenario, const AdalineWeights& weights,
                               std::uint64_t first_seed, int records) {
  const OscillatorParameters nominal = scenario.assumed_parameters();
  const int k = static_cast<int>(weights.cols());
  Adaline trained({.nominal = nominal, .window = k}, weights);
  Adaline nominal_ls({.nominal = nominal, .window = k});
  double trained_sq = 0.0;
  double ls_sq = 0.0;
  std::size_t n_ok = 0;
  for (int r = 0; r < records; ++r) {
    const SimulatedRecord record = simulate(scenario, first_seed + static_cast<std::uint64_t>(r));
    trained.reset();
    nominal_ls.reset();
    for (std::size_t i = 0; i < record.size(); ++i) {
      const Estimate a = trained.step(record.alpha[i]);
      const Estimate b = nominal_ls.step(record.alpha[i]);
      if (a.status != Status::kOk) continue;
      trained_sq += std::pow(a.alpha_p - record.alpha_p_true[i], 2);
      ls_sq += std::pow(b.alpha_p - record.alpha_p_true[i], 2);
      ++n_ok;
    }
  }
  return {std::sqrt(trained_sq / static_cast<double>(n_ok)), std::sqrt(ls_sq / static_cast<double>(n_ok))};
}

/// docs/theory.md 5.3 at 2 Hz (K = 252 is 2 periods) and 400 s, with the nominal w0 2 % low (docs/theory.md 5.4).
Scenario calibration_scenario() {
  Scenario scenario = default_scenario();
  scenario.dt = 0.5;
  scenario.duration = 400.0;
  scenario.assumed_omega0 = 0.098;
  return scenario;
}
constexpr int kSimulatedWindow = 252;

AdalineWeights train_on_simulation(const Scenario& scenario, std::uint64_t seed, double alpha_p_spread,
                                   TrainingResult* result) {
  const TrainingSet training = simulated_training_set(
      scenario, kSimulatedWindow, seed, {.records = 12, .stride = 10, .alpha_p_spread = alpha_p_spread});
  const TrainingSet validation = simulated_training_set(
      scenario, kSimulatedWindow, seed + 100, {.records = 4, .stride = 10, .alpha_p_spread = alpha_p_spread});
  TrainingOptions options;
  options.gamma = 0.2;
  options.sigma_dk = scenario.sigma;
  options.neurons = kNeuronP;
  options.max_epochs = 30;
  AdalineWeights weights =
      initial_weights(scenario.assumed_parameters(), kSimulatedWindow, WeightInit::kLeastSquares);
  *result = AdalineTrainer(options).train(weights, training, validation);
  return weights;
}

TEST(AdalineTraining, SimulatedTrainingSetHasTheSimulatorsTruthAtTheNewestSample) {
  Scenario scenario = calibration_scenario();
  scenario.duration = 100.0;
  const SimulatedTrainingOptions options{.records = 2, .stride = 7, .alpha_p_spread = 20.0};
  const TrainingSet set = simulated_training_set(scenario, kSimulatedWindow / 4, 42, options);
  const std::size_t per_record = (scenario.sample_count() - kSimulatedWindow / 4) / 7 + 1;
  ASSERT_EQ(set.size(), 2 * per_record);
  EXPECT_EQ(set.neurons(), kAllNeurons);
  EXPECT_EQ(set.skipped_windows(), 0u);
  // Reproduce record 0 with the same variation and compare a window and its references.
  std::mt19937_64 rng(42 ^ 0x5DEECE66DULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Scenario varied = scenario;
  varied.alpha_p += 20.0 * (2.0 * unit(rng) - 1.0);
  varied.phase = 2.0 * 3.14159265358979323846 * unit(rng);
  const SimulatedRecord record = simulate(varied, 42);
  const std::size_t newest = kSimulatedWindow / 4 - 1 + 7 * 3;  // window 3
  EXPECT_EQ(set.input(3)(kSimulatedWindow / 4 - 1), record.alpha[newest]);
  EXPECT_EQ(set.reference(3),
            Vector3(record.alpha_p_true[newest], record.alpha_c_true[newest], record.alpha_s_true[newest]));
  EXPECT_NE(set.reference(0)(0), set.reference(per_record)(0));  // alpha_P differs between the records
  EXPECT_THROW(simulated_training_set(scenario, 20, 1, {.records = 0}), std::invalid_argument);
}

// The full loop on the simulator: nominal w0 2 % low, noise 1". Training on simulated calibration records
// removes the mismatch bias on an independent record with an alpha_P the training never saw exactly.
TEST(AdalineTraining, TrainingOnSimulatedRecordsRemovesTheMismatchBias) {
  const std::uint64_t seed = test::test_seed(516);
  ACCELID_SEED_TRACE(seed);
  const Scenario scenario = calibration_scenario();
  TrainingResult result;
  const AdalineWeights weights = train_on_simulation(scenario, seed, 100.0, &result);
  Scenario unseen = scenario;
  unseen.alpha_p += 37.0;
  unseen.phase = 2.0;
  const Evaluation e = evaluate_on_records(unseen, weights, seed + 1000, 4);
  const double floor = scenario.sigma * weights.row(0).norm();
  measured("simulated: " + std::string(to_string(result.reason)) + " after " + std::to_string(result.epochs) +
           " epochs; alpha_P rms: nominal LS " + num(e.ls_rms) + "\", trained " + num(e.trained_rms) +
           "\", noise floor " + num(floor) + "\", DC gain - 1 = " + num(weights.row(0).sum() - 1.0));
  EXPECT_EQ(result.status, Status::kOk);
  // The mismatch bias of the nominal LS is ~ 2 % of the amplitude (docs/theory.md 3.4): arcseconds, not 0.06".
  EXPECT_GT(e.ls_rms, 50.0 * floor);
  // Trained: at the noise floor. Consecutive outputs share most of their window, so each record gives only
  // about (801 - 252) / 126 ~ 4 independent errors; over 4 records nu ~ 16, and an unbiased estimator
  // exceeds 2x the floor in rms (chi^2_nu > 4 nu) with probability < 1e-6.
  EXPECT_LT(e.trained_rms, 2.0 * floor);
  // With alpha_P varied in training the DC gain stays 1: Wiener shrinkage is sigma^2 ||l_P||^2 / spread^2.
  EXPECT_NEAR(weights.row(0).sum(), 1.0, 1e-3);
}

}  // namespace
}  // namespace accelid
