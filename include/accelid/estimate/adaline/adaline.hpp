// accelid/estimate/adaline/adaline.hpp: the paper's ADALINE, a tapped delay line feeding three linear neurons.
//
// Purpose. The third method of the paper (docs/theory.md 1 and 3.5, eqs. (19)-(21)): a delay line holds the latest
// K samples x_n = (alpha*_{n-K+1}, ..., alpha*_n)^T (oldest first) and three linear neurons with weight rows
// l_P, l_C, l_S (a 3 x K matrix L) output
//     Z_hat_n = (alpha_P_hat, alpha_C_hat, alpha_S_hat)^T = L x_n                              (19)-(20)
// with alpha_C, alpha_S the amplitudes "at the current time" (types.hpp). With L equal to the least-squares
// rows of lsq_coefficients.hpp the ADALINE is the paper's constant-coefficient LS estimator; training
// (adaline_training.hpp) moves L so that it fits the real w0, xi and dt of the instrument, which differ from
// the nominal ones by a few percent and otherwise leave a bias of about |dw/w| A (docs/theory.md 3.4).
//
// Real-time guarantees. Construction allocates everything (a doubled ring buffer of 2K samples, so the
// window is always one contiguous span, and the 3 x K weights). `step` is O(K) (three contiguous dot
// products), noexcept, and never allocates; the optional online adaptation adds one O(K) update. The
// running x^T x is updated in O(1) per sample and recomputed from the window every K samples, so rounding
// drift stays bounded.
//
// Online adaptation (when a reference stream is available, e.g. a calibration column): after the output
// is formed, each selected neuron i is corrected by the normalised LMS rule of eq. (21),
//     l_i <- l_i + 2 gamma (ref_i - l_i^T x_n) x_n / (eps + x_n^T x_n),                          (21)
// using the a-priori error; the returned estimate is the a-priori one.
//
// Gaps. A non-finite sample is replaced in the delay line by the one-step prediction of the last estimate,
// alpha_P_hat + alpha_C_hat b_C(dt) + alpha_S_hat b_S(dt) with the nominal basis (model/oscillation.hpp),
// so the output continues (status kGap on that sample). Without a previous estimate (warm-up) the window
// must refill with K real samples first. Online adaptation is suspended while the window holds an imputed
// sample, so the neurons are never trained on their own predictions.
//
// Consistency test (consistency_monitor.hpp, docs/consistency.md). After an output from a window of measured
// samples, the next sample is predicted with the nominal basis, y_hat = alpha_P + alpha_C b_C(dt) +
// alpha_S b_S(dt) + kappa rho^T x = g^T x, g = L^T h + kappa rho, h = (1, b_C(dt), b_S(dt)), where the ramp
// term (consistency_monitor.hpp, "Ramps": rho the component of the window's times orthogonal to the rows of L,
// rho^T x from the line's first moment, O(1)) keeps a ramp of alpha_P, which the output follows with the
// weights' centroid delay, from reading as a misfit. The new sample's noise is independent of the window's,
// so for white noise and weights that are unbiased for the element
//     var(y - y_hat) = sigma^2 (1 + ||g||^2),   (y - y_hat)^2 / var ~ chi^2(1)
// (recomputed, O(K), after each online update of L). Consecutive errors are correlated by O(1/K) only (one
// sample's weight); the window test treats them as independent (docs/consistency.md measures the resulting
// false-alarm rate). Reported as `nis`; while the test alarms, rows that would be kOk are kModelMismatch.
// Needs sigma. Weights trained for an element whose w0 differs from the nominal one keep their alpha_P
// unbiased, but the nominal prediction of the next sample then errs by about A |dw| dt.
//
// Stability. Inference is a finite impulse response and always stable. The update (21) is the normalised
// LMS rule with step mu = 2 gamma, stable in the mean square for 0 < mu < 2, i.e. 0 < gamma < 1; eps > 0
// keeps it defined for an all-zero window. K >= 3 (three unknowns), and the LS start weights need a window
// in which alpha_P is separable from the oscillation (rank 3, docs/theory.md 3.3).
//
// References. The paper, "Algorithmic methods of high-precision determination of linear accelerations",
// eqs. (19)-(21) (docs/theory.md 1, 3.5). B. Widrow, S. D. Stearns, "Adaptive Signal Processing", Prentice-Hall
// 1985, ch. 6 (the LMS algorithm) ; S. Haykin, "Adaptive Filter Theory", 4th ed., Prentice-Hall 2002,
// sec. 6.1-6.3 (normalised LMS as the minimum-norm correction, stability for 0 < mu < 2).
#pragma once

#include <Eigen/Core>
#include <cassert>
#include <span>
#include <string_view>

#include "accelid/estimate/consistency_monitor.hpp"
#include "accelid/estimate/lsq/window_noise_variance.hpp"
#include "accelid/model/oscillation.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"

namespace accelid {

/// Bits selecting neurons (outputs) of the ADALINE; combine with `|`.
inline constexpr unsigned kNeuronP = 1u << 0;  ///< the alpha_P neuron (row 0)
inline constexpr unsigned kNeuronC = 1u << 1;  ///< the alpha_C neuron (row 1)
inline constexpr unsigned kNeuronS = 1u << 2;  ///< the alpha_S neuron (row 2)
inline constexpr unsigned kAllNeurons = kNeuronP | kNeuronC | kNeuronS;
/// The bit of neuron i (0: alpha_P, 1: alpha_C, 2: alpha_S).
constexpr unsigned neuron_bit(int i) noexcept { return 1u << i; }
/// True when `neurons` selects neuron i.
constexpr bool has_neuron(unsigned neurons, int i) noexcept { return (neurons & neuron_bit(i)) != 0u; }
/// The neurons whose entry of `reference` (alpha_P, alpha_C, alpha_S) is finite.
unsigned neurons_with_reference(const Vector3& reference) noexcept;
/// Names of the neurons' outputs, in row order (the weights file and the Python API use them).
inline constexpr const char* kNeuronNames[3] = {"alpha_p", "alpha_c", "alpha_s"};

/// The 3 x K weights, one row per neuron (l_P, l_C, l_S); column K-1 multiplies the newest sample, as in
/// lsq_coefficients.hpp (a CoefficientMatrix assigns to it directly). Row-major so that each neuron's
/// weights are contiguous: inference is three contiguous dot products and an update touches one row.
using AdalineWeights = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;

/// How the weights start before any training.
enum class WeightInit {
  kLeastSquares,  ///< the LS rows for the nominal parameters (the paper's constant coefficients)
  kZero  ///< all zero (training from scratch converges to the minimum-norm LS rows, docs/theory.md 3.5)
};

std::string_view to_string(WeightInit init) noexcept;
/// Parses "lsq" or "zero"; throws std::invalid_argument naming `what` and the accepted words.
WeightInit parse_weight_init(std::string_view text, std::string_view what = "init");

/// Start weights for a window of `window` samples. kLeastSquares throws std::invalid_argument (naming
/// "window") if the nominal LS problem is rank-deficient, i.e. the window cannot separate alpha_P.
AdalineWeights initial_weights(const OscillatorParameters& nominal, int window, WeightInit init);

/// One Widrow-Hoff update, eq. (21), of the neurons selected by `neurons`:
///     l_i += 2 gamma error_i x / (eps + x_norm2),   i in neurons,
/// where error = reference - L x is the a-priori error (computed by the caller, which usually needs the
/// outputs anyway) and x_norm2 = x^T x. Entries of `error` outside `neurons` are not read. Allocation-free.
void widrow_hoff_update(AdalineWeights& weights, const Eigen::Ref<const Eigen::VectorXd>& x, double x_norm2,
                        const Vector3& error, unsigned neurons, double gamma, double eps) noexcept;

/// gamma of eq. (21) is valid when 0 < 2 gamma < 2; throws std::invalid_argument naming `name` otherwise.
void require_widrow_hoff_gain(double gamma, std::string_view name = "gamma");

/// The ADALINE estimator: delay line + three linear neurons (+ optional online adaptation).
class Adaline {
 public:
  struct Options {
    /// Nominal parameters of the element and the sampling: the LS start weights and the gap prediction
    /// use them; validated (parameters.hpp).
    OscillatorParameters nominal{};
    /// K, the delay-line length, samples; >= 3 (1257 = 2 periods of the default element at 10 Hz).
    int window = 1257;
    /// Start weights when the constructor is not given any.
    WeightInit init = WeightInit::kLeastSquares;
    /// Online adaptation gain gamma of eq. (21), step mu = 2 gamma; 0 < 2 gamma < 2. Small, because an
    /// online reference is usually noisy: the steady-state misadjustment of NLMS is about mu / (2 - mu).
    double gamma = 0.01;
    /// Regularisation of x^T x in eq. (21), signal units^2; > 0. Negligible against any real window.
    double eps = 1e-9;
    /// Angle-sensor white-noise std sigma_DK, signal units; > 0 to report alpha_p_std = sigma ||l_P||
    /// (exact for white noise and an unbiased estimator), NaN to leave alpha_p_std empty.
    double sigma = kNaN;

    /// Consistency test: share of clean rows flagged; 0 = off, else in (0, 0.5). Needs sigma.
    double alarm_rate = 1e-4;
    /// Consistency test window W, samples; 0 = one nominal period (<= 100), else >= 1.
    int consistency_window = 0;
    /// Noise model of the consistency test and the std (noise_model.hpp): white, ar1 or auto (AR(1) while the
    /// innovations' correlation is significant); the std is alpha_P's variance under it (window_noise_variance.hpp).
    NoiseModelKind noise_model = NoiseModelKind::kWhite;
    /// Throws std::invalid_argument naming the field and its valid range.
    void validate() const;
  };

  /// Start weights from `options.init`. Throws std::invalid_argument on a bad option.
  explicit Adaline(const Options& options);
  /// Start from given weights (e.g. loaded from a weights file): 3 x options.window, all finite; throws
  /// std::invalid_argument naming "weights" otherwise.
  Adaline(const Options& options, const AdalineWeights& weights);
  /// The shape of the other estimators, (parameters, options[, weights]): `nominal` replaces
  /// options.nominal.
  Adaline(const OscillatorParameters& nominal, const Options& options)
      : Adaline(with_nominal(nominal, options)) {}
  Adaline(const OscillatorParameters& nominal, const Options& options, const AdalineWeights& weights)
      : Adaline(with_nominal(nominal, options), weights) {}

  /// Consumes one sample (signal units; NaN/Inf = gap) and returns (alpha_P, alpha_C, alpha_S) at that
  /// sample: kWarmup (NaN) until the line holds K samples, kGap on an imputed sample, otherwise kOk.
  Estimate step(double alpha) noexcept;
  /// As step(alpha), then adapts the neurons in `neurons` whose reference entry is finite by eq. (21),
  /// using `options.gamma`. Skipped (weights unchanged) unless the returned status is kOk and the whole
  /// window holds measured samples. Returns the a-priori estimate.
  Estimate step(double alpha, const Vector3& reference, unsigned neurons) noexcept;
  /// Online adaptation where the reference is known (`accelid estimate --adapt`): step(alpha) when no entry
  /// of `reference` is finite, else step(alpha, reference, neurons_with_reference(reference)).
  Estimate step_with_reference(double alpha, const Vector3& reference) noexcept {
    const unsigned neurons = neurons_with_reference(reference);
    return neurons == 0u ? step(alpha) : step(alpha, reference, neurons);
  }
  /// Empty delay line and the weights given at construction (online adaptation is undone).
  void reset() noexcept;
  /// Block form: out[i] = step(alpha[i]). Requires out.size() == alpha.size() (asserted).
  void run(std::span<const double> alpha, std::span<Estimate> out) noexcept {
    assert(alpha.size() == out.size() && "Adaline::run: output span must match the input span");
    for (std::size_t i = 0; i < alpha.size(); ++i) out[i] = step(alpha[i]);
  }

  const AdalineWeights& weights() const noexcept { return weights_; }
  const Options& options() const noexcept { return options_; }
  int window() const noexcept { return options_.window; }
  /// The delay line, oldest sample first (imputed values at gaps, zeros before the line is full).
  Eigen::Map<const Eigen::VectorXd> delay_line() const noexcept {
    return Eigen::Map<const Eigen::VectorXd>(line_.data() + head_, options_.window);
  }
  /// Number of online updates applied since construction or reset().
  long adaptation_count() const noexcept { return adaptations_; }
  /// The consistency test.
  const ConsistencyMonitor& monitor() const noexcept { return monitor_; }
  /// var(y - y_hat) / sigma^2 = 1 + ||L^T h + kappa rho||^2 of the one-step prediction error (header).
  double prediction_variance_factor() const noexcept { return prediction_factor_; }

 private:
  static Options with_nominal(const OscillatorParameters& nominal, Options options) {
    options.nominal = nominal;
    return options;
  }
  Estimate step_unchecked(double alpha) noexcept;
  // The consistency test of an output (`predicted`: the prediction of this sample made one step earlier).
  Estimate checked(Estimate out, double alpha, double predicted) noexcept;
  void update_prediction_factor() noexcept;
  void push(double sample) noexcept;
  double predicted_next_sample() const noexcept;
  // The factor on alpha_p_std from the noise model (window_noise_variance.hpp; 1 while white).
  double noise_std_factor(const Estimate& out) noexcept;

  Options options_;
  AdalineWeights initial_weights_;
  AdalineWeights weights_;
  Eigen::VectorXd line_;  // 2K: every sample is written at i and i + K (doubled ring buffer)
  Vector2 next_basis_;  // (b_C(dt), b_S(dt)) of the nominal basis, for the gap prediction
  int head_ = 0;  // position of the oldest sample of the window in [0, K)
  int known_run_ = 0;  // consecutive samples with a known value (measured or imputed), <= K
  int measured_run_ = 0;  // consecutive measured samples, <= K
  int since_recompute_ = 0;  // samples since x^T x was recomputed from the window
  double norm2_ = 0.0;  // running x^T x of the window
  double noise_gain_ = 0.0;  // ||l_P||, kept current under adaptation
  Vector3 last_ = Vector3::Constant(kNaN);  // last valid (alpha_P, alpha_C, alpha_S)
  bool have_last_ = false;
  long adaptations_ = 0;
  ConsistencyMonitor monitor_;
  RampPrediction
      ramp_;  // the prediction's ramp term for the current weights (consistency_monitor.hpp, "Ramps")
  WindowMoment moment_;  // the delay line's first moment, slid while the consistency test is on
  double prediction_factor_ = 1.0;
  double predicted_next_ = kNaN;  // prediction of the next sample from a measured window, NaN: none
  // The exact alpha_P variance under the identified AR(1) noise, of the weights at construction.
  WindowNoiseVariance window_noise_;
};

}  // namespace accelid
