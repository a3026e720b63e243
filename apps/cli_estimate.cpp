// accelid estimate: streams a CSV (t, alpha) through one estimator and writes one row per input row.
#include <sys/stat.h>

#include <fstream>
#include <iostream>
#include <array>
#include <cmath>
#include <cstring>
#include <optional>

#include "cli_common.hpp"
#include "estimate_pipeline.hpp"
#include "option_owners.hpp"
#include "accelid/estimate/adaline.hpp"
#include "accelid/estimate/adaptive_ekf.hpp"
#include "accelid/estimate/adaptive_smoother.hpp"
#include "accelid/estimate/kalman_filter.hpp"
#include "accelid/io/weights_json.hpp"
#include "accelid/estimate/lsq_analysis.hpp"
#include "accelid/estimate/sliding_lsq.hpp"

namespace accelid::cli {
namespace {

struct EstimateFlags {
  std::string method = "kalman";
  std::string input = "-";
  std::string output = "-";
  std::optional<double> omega0, xi, dt;
  double sigma_arcsec_default = 1.0;
  std::optional<double> sigma;
  std::string equilibrium = "stable";
  std::string units = "arcsec";
  std::string time_col = "t", signal_col = "alpha";
  bool follow = false;
  std::string input_format = "auto", output_format = "auto";  // estimate_io.hpp
  // kalman
  std::string model = "ode", phi = "closed";
  double q_r = 0.0, q_osc = 0.0, gate = 0.0, r0 = 0.0;
  std::optional<double> a_max, sigma_r0;
  bool diffuse = false;
  // lsq
  std::optional<int> window;
  std::optional<double> window_s, window_periods;
  std::string form = "direct", gaps = "recompute";
  // adaptive
  bool smooth = false;
  double alpha_p_walk = 0.0, outlier_gate = 5.0;
  // adaline
  std::string weights;
  bool adapt = false;
  double gamma = 0.01;
  std::string reference_cols = "alpha_p_true,alpha_c_true,alpha_s_true";
};

std::array<std::string, 3> split_reference_columns(const std::string& text) {
  std::array<std::string, 3> out{};
  std::size_t i = 0, start = 0;
  while (i < 3) {
    const auto comma = text.find(',', start);
    out[i++] = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

OscillatorParameters parameters_from(const EstimateFlags& f, double dt) {
  if (!f.omega0 || !f.xi) {
    throw CliError(kExitUsage, "--method " + f.method + " needs --omega0 and --xi (the element's w0, rad/s, and xi, 1/s)");
  }
  OscillatorParameters p{.omega0 = *f.omega0, .xi = *f.xi, .dt = dt,
                         .equilibrium = parse_equilibrium(f.equilibrium, "--equilibrium"),
                         .units = parse_angle_unit(f.units, "--units")};
  p.validate();
  return p;
}

double sigma_in_units(const EstimateFlags& f, const OscillatorParameters& p) {
  return f.sigma ? *f.sigma : f.sigma_arcsec_default * radians_per_unit(AngleUnit::kArcsec) / radians_per_unit(p.units);
}

int lsq_window(const EstimateFlags& f, const OscillatorParameters& p) {
  const int given = (f.window ? 1 : 0) + (f.window_s ? 1 : 0) + (f.window_periods ? 1 : 0);
  if (given > 1) throw CliError(kExitUsage, "give only one of --window, --window-s, --window-periods");
  if (f.window_s) return lsq_window_from_seconds(p, *f.window_s);
  if (f.window_periods) return lsq_window_from_periods(p, *f.window_periods);
  if (f.window) return *f.window;
  return lsq_window_from_periods(p, 2.0);  // MODEL.md 4.2: a 2-period window
}

AdaptiveEkf::Options adaptive_options(const EstimateFlags& f) {
  AdaptiveEkf::Options o;
  o.noise_std = f.sigma ? *f.sigma : 0.0;  // 0: the robust std of the start-up fit's residuals
  o.alpha_p_walk = f.alpha_p_walk;
  o.outlier_gate = f.outlier_gate;
  return o;
}

EstimatorFactory make_factory(const EstimateFlags& f, std::vector<std::string>& extra_columns) {
  if (f.method == "kalman") {
    return [f](double dt) -> std::unique_ptr<Estimator> {
      const OscillatorParameters p = parameters_from(f, dt);
      KalmanFilter::Options o;
      o.model = parse_state_model(f.model, "--model");
      o.phi = parse_phi_choice(f.phi, "--phi");
      o.sigma = sigma_in_units(f, p);
      o.q_r = f.q_r;
      o.q_osc = f.q_osc;
      o.gate_chi2 = f.gate;
      o.r0 = f.r0;
      if (f.a_max) o.a_max = *f.a_max;
      if (f.sigma_r0) o.sigma_r0 = *f.sigma_r0;
      o.diffuse = f.diffuse;
      return make_estimator<KalmanFilter>("kalman", p, o);
    };
  }
  if (f.method == "lsq") {
    extra_columns = {"alpha_c_abs", "alpha_s_abs"};
    return [f](double dt) -> std::unique_ptr<Estimator> {
      const OscillatorParameters p = parameters_from(f, dt);
      SlidingLsq::Options o;
      o.window = lsq_window(f, p);
      if (f.form != "direct" && f.form != "recursive")
        throw CliError(kExitUsage, "--form '" + f.form + "': use direct or recursive");
      o.form = f.form == "direct" ? LsqForm::kDirect : LsqForm::kRecursive;
      if (f.gaps != "recompute" && f.gaps != "flag")
        throw CliError(kExitUsage, "--gaps '" + f.gaps + "': use recompute or flag");
      o.gaps = f.gaps == "recompute" ? LsqGapPolicy::kRecompute : LsqGapPolicy::kFlag;
      o.sigma = sigma_in_units(f, p);
      auto estimator = make_estimator<SlidingLsq>("lsq", p, o);
      const auto& lsq = static_cast<EstimatorAdapter<SlidingLsq>&>(*estimator).get();
      if (lsq.rank() < 3) {
        throw CliError(kExitUsage, "--window " + std::to_string(o.window) +
                                       " cannot separate alpha_P from the oscillation (rank " +
                                       std::to_string(lsq.rank()) + " < 3): use a longer window");
      }
      if (lsq.shorter_than_period()) {
        std::cerr << "accelid: warning: the window (" << o.window << " samples, "
                  << lsq_window_periods(p, o.window) << " periods) is shorter than one period; the noise gain is "
                  << lsq_inflation(lsq.coefficients()) << "x that of a whole-period window\n";
      }
      return estimator;
    };
  }
  if (f.method == "adaptive") {
    return [f](double dt) -> std::unique_ptr<Estimator> {
      const OscillatorParameters p = parameters_from(f, dt);
      return make_estimator<AdaptiveEkf>("adaptive", p, adaptive_options(f));
    };
  }
  if (f.method == "adaline") {
    if (f.weights.empty()) throw CliError(kExitUsage, "--method adaline needs --weights FILE (made by `accelid train`)");
    return [f](double dt) -> std::unique_ptr<Estimator> {
      require_readable_file(f.weights);
      // --window, if given, must match the file's K (a file made for another window is refused, naming it).
      const AdalineWeightsFile file = load_weights_json(f.weights, WeightsExpectation{.window = f.window.value_or(0), .dt = dt});
      Adaline::Options o;
      o.nominal = file.nominal;
      o.window = file.window();
      o.gamma = f.gamma;
      o.sigma = f.sigma ? *f.sigma : file.training.sigma_dk;
      if (f.units != to_string(file.nominal.units)) {
        throw CliError(kExitUsage, "--units " + f.units + " differs from the weights file's units (" +
                                       std::string(to_string(file.nominal.units)) + ")");
      }
      return make_estimator<Adaline>("adaline", o, file.weights);
    };
  }
  throw CliError(kExitUsage, "--method '" + f.method + "': use kalman, lsq, adaline or adaptive");
}

// The library names its fields (q_r = -1 ...); the user typed flags (--q-r). A window given in seconds or
// periods is named by the flag that gave it.
[[noreturn]] void rethrow_with_flag_names(const EstimateFlags& f, const std::invalid_argument& e) {
  std::string message = with_flag_names(e.what(), kEstimateFieldFlags);
  if (message.rfind("--window = ", 0) == 0 && (f.window_s || f.window_periods)) {
    message = (f.window_s ? "--window-s " + format_number(*f.window_s) : "--window-periods " + format_number(*f.window_periods)) +
              " gives " + message.substr(2);
  }
  throw std::invalid_argument(message);
}

void run_estimate(const EstimateFlags& f) {
  refuse_output_over_input(f.output, {f.input, f.weights});
  // A regular file is read to its end and the run stops there: --follow would suggest it waits for more.
  struct stat st {};
  if (f.follow && f.input != "-" && ::stat(f.input.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    throw CliError(kExitUsage, "--follow with a regular file ('" + f.input + "'): a file is read to its end, not "
                               "followed; to follow a growing file use `tail -f " + f.input +
                               " | accelid estimate --follow ... -`");
  }
  std::vector<std::string> extra_columns;
  EstimatorFactory factory = [&f, inner = make_factory(f, extra_columns)](double dt) {
    try {
      return inner(dt);
    } catch (const std::invalid_argument& e) {
      rethrow_with_flag_names(f, e);
    }
  };
  PipelineOptions options;
  options.columns.time = f.time_col;
  options.columns.signal = f.signal_col;
  options.dt = f.dt;
  options.follow = f.follow;
  options.input_format = parse_table_format(f.input_format, f.input, "--input-format");
  options.output_format = parse_table_format(f.output_format, f.output, "--output-format");
  if (f.adapt && options.input_format != TableFormat::kCsv) {
    throw CliError(kExitUsage, "--adapt reads reference columns, which only a CSV input has");
  }
  options.extra_columns = extra_columns;
  if (f.method == "lsq") {
    options.extra = [](const Estimator& e, double t, const Estimate& out, double* values) {
      const auto& lsq = static_cast<const EstimatorAdapter<SlidingLsq>&>(e).get();
      const Vector2 abs = amplitudes_at_absolute_origin(lsq.basis(), t, Vector2(out.alpha_c, out.alpha_s));
      values[0] = abs[0];
      values[1] = abs[1];
    };
  }
  if (f.method == "adaptive") options.adaptive_columns = true;
  if (f.smooth) {
    if (f.method != "adaptive") throw CliError(kExitUsage, "--smooth is for --method adaptive");
    run_batch_pipeline(f.input, f.output, [&f](const std::vector<double>& alpha, double dt) {
      try {
        const OscillatorParameters p = parameters_from(f, dt);
        return AdaptiveSmoother(p, adaptive_options(f)).smooth(alpha);
      } catch (const std::invalid_argument& e) {
        rethrow_with_flag_names(f, e);
      }
    }, options);
    return;
  }
  if (f.method == "adaline" && f.adapt) {
    options.columns.reference = split_reference_columns(f.reference_cols);
    options.step = [](Estimator& e, const SignalSample& sample) {
      auto& adaline = static_cast<EstimatorAdapter<Adaline>&>(e).get();
      unsigned neurons = 0;
      for (unsigned i = 0; i < 3; ++i)
        if (std::isfinite(sample.reference[i])) neurons |= 1u << i;
      const Vector3 reference(sample.reference[0], sample.reference[1], sample.reference[2]);
      return neurons == 0 ? adaline.step(sample.alpha) : adaline.step(sample.alpha, reference, neurons);
    };
  }
  run_pipeline(f.input, f.output, factory, options);
}

}  // namespace

void add_estimate_command(CLI::App& app) {
  auto f = std::make_shared<EstimateFlags>();
  CLI::App* cmd = app.add_subcommand("estimate", "Estimate alpha_P, alpha_C, alpha_S sample by sample from a CSV");
  cmd->add_option("--method", f->method, "kalman | lsq | adaline | adaptive")->capture_default_str()
      ->check(CLI::IsMember({"kalman", "lsq", "adaline", "adaptive"}));
  cmd->add_option("input", f->input, "Input CSV ('-' = stdin)")->capture_default_str();
  cmd->add_option("-o,--output", f->output, "Output CSV ('-' = stdout)")->capture_default_str();
  cmd->add_option("--omega0", f->omega0, "w0 of the element, rad/s");
  cmd->add_option("--xi", f->xi, "Damping xi, 1/s");
  cmd->add_option("--dt", f->dt, "Sampling interval, s (default: the first time step)");
  cmd->add_option("--sigma", f->sigma, "Sensor noise std, signal units (default: 1 arcsec)");
  cmd->add_option("--equilibrium", f->equilibrium, "stable | unstable")->capture_default_str()
      ->check(CLI::IsMember({"stable", "unstable"}));
  cmd->add_option("--units", f->units, "Units of the signal: rad | deg | arcsec")->capture_default_str()
      ->check(CLI::IsMember({"rad", "deg", "arcsec"}));
  cmd->add_option("--time-col", f->time_col, "Name of the time column")->capture_default_str();
  cmd->add_option("--signal-col", f->signal_col, "Name of the signal column")->capture_default_str();
  cmd->add_flag("--follow", f->follow, "Flush every output row at once (live streams)");
  cmd->add_option("--input-format", f->input_format,
                  "csv | f64 (raw float64 samples, needs --dt) | npy ((N,) samples or (N, 2) t, alpha) | auto "
                  "(by extension)")
      ->capture_default_str()->check(CLI::IsMember({"auto", "csv", "f64", "npy"}));
  cmd->add_option("--output-format", f->output_format,
                  "csv | f64 | npy (the CSV columns as float64, status as its code) | auto (by extension)")
      ->capture_default_str()->check(CLI::IsMember({"auto", "csv", "f64", "npy"}));
  auto* kalman = cmd->add_option_group("kalman", "--method kalman");
  kalman->add_option("--model", f->model, "State model: ode (approach 2) | precession (approach 1)")
      ->capture_default_str()->check(CLI::IsMember({"ode", "precession"}));
  kalman->add_option("--phi", f->phi, "Transition matrix: closed | series:N")->capture_default_str();
  kalman->add_option("--q-r", f->q_r, "Random-walk variance of alpha_P per step, signal units^2")->capture_default_str();
  kalman->add_option("--q-osc", f->q_osc, "Random-walk variance of the oscillation per step, signal units^2")
      ->capture_default_str();
  kalman->add_option("--gate", f->gate, "Innovation gate on NIS (chi-square, 1 dof); 0 = off")->capture_default_str();
  kalman->add_option("--r0", f->r0, "Prior alpha_P, signal units")->capture_default_str();
  kalman->add_option("--a-max", f->a_max, "Largest expected amplitude, signal units (default 0.5 deg)");
  kalman->add_option("--sigma-r0", f->sigma_r0, "Prior std of alpha_P, signal units (default: a_max)");
  kalman->add_flag("--diffuse", f->diffuse, "Diffuse prior (the filter equals batch least squares)");
  auto* lsq = cmd->add_option_group("lsq", "--method lsq");
  lsq->add_option("--window", f->window, "Window K, samples (default: 2 periods)");
  lsq->add_option("--window-s", f->window_s, "Window, seconds");
  lsq->add_option("--window-periods", f->window_periods, "Window, damped periods");
  lsq->add_option("--form", f->form, "direct | recursive")->capture_default_str();
  lsq->add_option("--gaps", f->gaps, "Windows with gaps: recompute (from the samples present) | flag")
      ->capture_default_str();
  auto* adaptive = cmd->add_option_group("adaptive", "--method adaptive (--omega0/--xi are first guesses)");
  adaptive->add_flag("--smooth", f->smooth, "Fixed-interval (RTS) smoothing of the whole record");
  adaptive->add_option("--alpha-p-walk", f->alpha_p_walk, "Random walk of alpha_P, signal units/sqrt(s); 0 = constant")
      ->capture_default_str();
  adaptive->add_option("--outlier-gate", f->outlier_gate, "Reject innovations beyond this many sqrt(S)")
      ->capture_default_str();
  auto* adaline = cmd->add_option_group("adaline", "--method adaline");
  adaline->add_option("--weights", f->weights, "Weights JSON from `accelid train`");
  adaline->add_flag("--adapt", f->adapt, "Adapt the weights online from reference columns where they are present");
  adaline->add_option("--gamma", f->gamma, "Online adaptation gain (0 < 2 gamma < 2)")->capture_default_str();
  adaline->add_option("--reference-cols", f->reference_cols, "Reference columns for --adapt (alpha_P,alpha_C,alpha_S)")
      ->capture_default_str();
  cmd->callback([f, cmd] {
    refuse_foreign_options(*cmd, f->method, kEstimateOptionOwners);
    run_estimate(*f);
  });
}

}  // namespace accelid::cli
