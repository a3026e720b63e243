#include "accelid/evaluate/figures.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cmath>
#include <numbers>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "accelid/evaluate/report.hpp"
#include "accelid/io/csv_writer.hpp"
#include "gnuplot.hpp"

extern char** environ;

namespace accelid {
namespace {

using detail::gp_string;

// Lock-free, so that a signal handler may read it (running_figure_process()).
std::atomic<int> g_figure_process{0};
static_assert(std::atomic<int>::is_always_lock_free);

/// Runs `argv` in `directory` with stdout and stderr to `log` (in that directory) and waits for it: the exit
/// status as waitpid gives it, or -1 when it could not be started.
int spawn_and_wait(const std::filesystem::path& directory, const std::string& log,
                   const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attributes;
  if (posix_spawn_file_actions_init(&actions) != 0) return -1;
  if (posix_spawnattr_init(&attributes) != 0) {
    posix_spawn_file_actions_destroy(&actions);
    return -1;
  }
  // Absolute: the file actions run in order, the open after the chdir.
  std::error_code ec;
  const std::string log_path = std::filesystem::absolute(directory / log, ec).string();
  posix_spawn_file_actions_addchdir_np(&actions, directory.c_str());
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0666);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  // The child starts with the usual signals whatever the caller ignores or blocks (SIGPIPE, SIGINT).
  sigset_t defaults, none;
  sigemptyset(&defaults);
  for (const int sig : {SIGPIPE, SIGINT, SIGTERM, SIGHUP}) sigaddset(&defaults, sig);
  sigemptyset(&none);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setsigmask(&attributes, &none);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
  pid_t pid = 0;
  const int error = posix_spawnp(&pid, args[0], &actions, &attributes, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  if (error != 0) return -1;
  g_figure_process.store(static_cast<int>(pid));
  int status = 0;
  pid_t waited = 0;
  do { waited = ::waitpid(pid, &status, 0); } while (waited < 0 && errno == EINTR);
  g_figure_process.store(0);
  return waited == pid ? status : -1;
}
using detail::shell_quote;

constexpr const char* kFigureNames[] = {"signal", "error", "rmse"};

std::string gp_column(const std::string& name) { return "(column(\"" + name + "\"))"; }

/// One colour per method, the same in every figure.
std::string method_colour(Method m) {
  switch (m) {
    case Method::kKalman: return "lc rgb '#1f77b4'";
    case Method::kLsq: return "lc rgb '#d62728'";
    case Method::kAdaline: return "lc rgb '#2ca02c'";
    case Method::kAdaptive: return "lc rgb '#ff7f0e'";
    case Method::kWindowFit: return "lc rgb '#9467bd'";
  }
  return "";
}

/// Time curves are thinned to about kCurvePoints points per line: a figure 1000 pixels wide shows no more,
/// and gnuplot's time and the SVG size grow with every point. The CSV keeps every sample.
constexpr std::size_t kCurvePoints = 2000;

std::string every(const MonteCarloResult& r) {
  const std::size_t stride = std::max<std::size_t>(1, (r.t.size() + kCurvePoints - 1) / kCurvePoints);
  return stride == 1 ? std::string() : " every " + std::to_string(stride);
}

struct Terminal {
  std::string extension;
  std::string command;  // gnuplot commands selecting the terminal
};

std::vector<Terminal> terminals(const FigureOptions& o, double height_factor) {
  std::vector<Terminal> out;
  const int height = static_cast<int>(std::lround(o.height * height_factor));
  if (o.png) out.push_back({"png", detail::gnuplot_terminal("png", o.width, height)});
  if (o.svg) out.push_back({"svg", detail::gnuplot_terminal("svg", o.width, height)});
  return out;
}

const char* const kPreamble = detail::kGnuplotPreamble;

std::string unit(const MonteCarloResult& r) { return std::string(angle_unit_label(r.scenario.units)); }

/// y range [lo, hi] of run 0's estimates (and the truth) in the second half of the span, padded.
std::string estimate_range(const MonteCarloResult& r) {
  double lo = INFINITY, hi = -INFINITY;
  const double middle = 0.5 * (r.span_begin + r.span_end);
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.t[i] < middle || r.t[i] > r.span_end) continue;
    const auto take = [&](double v) {
      if (!std::isfinite(v)) return;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    };
    take(r.run0_alpha_p_true[i]);
    for (const auto& m : r.methods) take(m.run0_alpha_p[i]);
  }
  if (!(lo <= hi)) return "set yrange [*:*]\n";
  const double crlb = std::isfinite(r.crlb.known) ? r.crlb.known : 0.0;
  const double pad = std::max({0.25 * (hi - lo), 3.0 * crlb, 1e-9 * std::max(std::abs(lo), 1.0)});
  return "set yrange [" + format_number(lo - pad) + ":" + format_number(hi + pad) + "]\n";
}

/// Symmetric error range: the CRLB band and the largest method RMSE must both be visible.
std::string error_range(const MonteCarloResult& r) {
  double y = std::isfinite(r.crlb.known) ? 4.0 * r.crlb.known : 0.0;
  for (const auto& m : r.methods) {
    if (std::isfinite(m.alpha_p.rmse())) y = std::max(y, 3.0 * m.alpha_p.rmse());
  }
  if (!(y > 0.0)) return "set yrange [*:*]\n";
  return "set yrange [" + format_number(-y) + ":" + format_number(y) + "]\n";
}

std::string signal_plot(const MonteCarloResult& r, const std::string& data, const std::string& title) {
  const std::string u = unit(r);
  std::ostringstream s;
  s << "set multiplot layout 2,1 title " << gp_string(title) << "\n";
  const std::string e = every(r);
  s << "set xlabel 'time (s)'\nset ylabel " << gp_string("angle (" + u + ")") << "\n";
  s << "plot " << data << e << " using " << gp_column("t") << ":" << gp_column("alpha")
    << " with lines lw 1 lc rgb '#a0a0a0' title 'measured alpha* (run 0)', \\\n     ''" << e << " using "
    << gp_column("t") << ":" << gp_column("alpha_p_true")
    << " with lines lw 2 lc rgb '#000000' title 'true alpha_P'\n";
  s << "set xlabel 'time (s)'\nset ylabel " << gp_string("alpha_P (" + u + ")") << "\n" << estimate_range(r);
  s << "plot ";
  for (const auto& m : r.methods) {
    const std::string n(to_string(m.method));
    s << data << e << " using " << gp_column("t") << ":" << gp_column(n + "_alpha_p") << " with lines lw 1.5 "
      << method_colour(m.method) << " title " << gp_string(n) << ", \\\n     ";
  }
  s << "''" << e << " using " << gp_column("t") << ":" << gp_column("alpha_p_true")
    << " with lines lw 2 dt 2 lc rgb '#000000' title 'truth'\n";
  s << "unset multiplot\n";
  return s.str();
}

std::string error_plot(const MonteCarloResult& r, const std::string& data, const std::string& title) {
  const std::string u = unit(r);
  std::ostringstream s;
  s << "set title " << gp_string(title) << "\nset xlabel 'time (s)'\nset ylabel "
    << gp_string("alpha_P error, run 0 (" + u + ")") << "\n"
    << error_range(r);
  s << "plot ";
  std::string source = data + every(r);
  if (std::isfinite(r.crlb.known)) {
    const std::string c = format_number(r.crlb.known);
    s << source << " using " << gp_column("t") << ":(-" << c << "):(" << c
      << ") with filledcurves fc rgb '#c8d8f0' fs solid 0.7 noborder title "
      << gp_string("+-CRLB (w0, xi known) = " + format_metric(r.crlb.known) + " " + u) << ", \\\n     ";
    source = "''" + every(r);
  }
  for (std::size_t k = 0; k < r.methods.size(); ++k) {
    const std::string n(to_string(r.methods[k].method));
    s << source << " using " << gp_column("t") << ":" << gp_column(n + "_error") << " with lines lw 1.2 "
      << method_colour(r.methods[k].method) << " title " << gp_string(n)
      << (k + 1 < r.methods.size() ? ", \\\n     " : "\n");
    source = "''" + every(r);
  }
  return s.str();
}

std::string bound_lines(const CramerRaoBounds& c, const std::string& u) {
  std::string out;
  if (std::isfinite(c.known) && c.known > 0.0) {
    out += ", \\\n     " + format_number(c.known) + " with lines dt 2 lw 1.5 lc rgb '#000000' title " +
        gp_string("CRLB, w0 and xi known (" + format_metric(c.known) + " " + u + ")");
  }
  if (std::isfinite(c.unknown) && c.unknown > 0.0) {
    out += ", \\\n     " + format_number(c.unknown) + " with lines dt 3 lw 1.5 lc rgb '#606060' title " +
        gp_string("CRLB, w0 and xi unknown (" + format_metric(c.unknown) + " " + u + ")");
  }
  return out;
}

std::string rmse_plot(const MonteCarloResult& r, const std::string& data, const std::string& title) {
  const std::string u = unit(r);
  std::ostringstream s;
  s << "set title " << gp_string(title) << "\nset xlabel 'time (s)'\nset ylabel "
    << gp_string("alpha_P RMSE over " + std::to_string(r.options.runs) + " runs (" + u + ")")
    << "\nset logscale y\nset format y '%g'\n";
  s << "plot ";
  std::string source = data + every(r);
  for (std::size_t k = 0; k < r.methods.size(); ++k) {
    const std::string n(to_string(r.methods[k].method));
    s << (k == 0 ? "" : ", \\\n     ") << source << " using " << gp_column("t") << ":"
      << gp_column(n + "_rmse") << " with lines lw 1.5 " << method_colour(r.methods[k].method) << " title "
      << gp_string(n);
    source = "''" + every(r);
  }
  s << bound_lines(r.crlb, u) << "\n";
  return s.str();
}

/// Writes each figure for each terminal: reset, preamble, terminal, output, plot.
std::string assemble(const FigureOptions& o, const std::vector<std::pair<std::string, std::string>>& figures,
                     const std::vector<double>& height_factors) {
  std::ostringstream script;
  script << "# Generated by accelid " << ACCELID_VERSION << "; run `gnuplot <this file>` in its directory.\n";
  for (std::size_t k = 0; k < figures.size(); ++k) {
    for (const auto& terminal : terminals(o, height_factors[k])) {
      script << kPreamble << terminal.command << "set output "
             << gp_string(figures[k].first + "." + terminal.extension) << "\n"
             << figures[k].second << "set output\n\n";
    }
  }
  return script.str();
}

std::vector<std::string> expected_files(const FigureOptions& o, const std::vector<std::string>& stems) {
  std::vector<std::string> out;
  for (const auto& stem : stems) {
    if (o.png) out.push_back(stem + ".png");
    if (o.svg) out.push_back(stem + ".svg");
  }
  return out;
}

void render(const std::filesystem::path& directory, const std::string& script, const std::string& log,
            const std::vector<std::string>& files, const FigureOptions& o, FigureResult& result) {
  detail::run_gnuplot(directory, script, log, files, o.gnuplot, result);
}

/// Keeps file-name prefixes to [A-Za-z0-9._-], so a scenario file path cannot escape the directory.
std::string safe_prefix(const std::string& prefix) {
  std::string out = prefix;
  for (char& c : out) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
        c == '_' || c == '-';
    if (!ok) c = '_';
  }
  return out;
}

}  // namespace

namespace detail {

std::string shell_quote(const std::string& text) {
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

std::string gp_string(const std::string& text) {
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'')
      out += "''";
    else
      out += c;
  }
  return out + "'";
}

std::string gnuplot_terminal(const std::string& extension, int width, int height) {
  const std::string size = std::to_string(width) + "," + std::to_string(height);
  if (extension == "svg")
    return "set terminal svg noenhanced size " + size + " font 'sans,10' background '#ffffff'\n";
  // pngcairo draws anti-aliased lines; the libgd `png` terminal is the fallback of minimal gnuplot builds.
  return "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n  set terminal pngcairo noenhanced size " + size +
      " font ',10'\n} else {\n  set terminal png noenhanced size " + size + "\n}\n";
}

const char* const kGnuplotPreamble =
    "reset\n"
    "set datafile separator comma\n"
    "set datafile columnheaders\n"
    "set grid\n"
    "set key top right opaque box\n";

void run_gnuplot(const std::filesystem::path& directory, const std::string& script, const std::string& log,
                 const std::vector<std::string>& files, const std::string& gnuplot, FigureResult& result,
                 const std::vector<std::string>& arguments) {
  if (!program_available(gnuplot)) {
    result.message = "gnuplot ('" + gnuplot +
        "') was not found, so no figures were drawn; the data and the " + "script are in " +
        directory.string() + " (install gnuplot-nox, then run `gnuplot " + script + "` there)";
    return;
  }
  // A program named by a path is taken from the caller's directory, not from `directory` gnuplot runs in.
  std::error_code path_error;
  std::vector<std::string> argv{gnuplot.find('/') == std::string::npos
                                    ? gnuplot
                                    : std::filesystem::absolute(gnuplot, path_error).string()};
  argv.insert(argv.end(), arguments.begin(), arguments.end());
  argv.push_back(script);
  const int status = spawn_and_wait(directory, log, argv);
  const bool ok = status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  for (const auto& f : files) {
    std::error_code ec;
    if (std::filesystem::file_size(directory / f, ec) > 0 && !ec) result.figures.push_back(f);
  }
  result.rendered = ok && result.figures.size() == files.size();
  if (!result.rendered) {
    result.message = "gnuplot failed on " + (directory / script).string() + " (see " +
        (directory / log).string() + "); the data are still written";
  }
}

}  // namespace detail

void FigureOptions::validate() const {
  if (gnuplot.empty()) throw std::invalid_argument("gnuplot = '' is out of range: must name a program");
  require_parameter(width >= 200 && width <= 10000, "width", width, "must be in [200, 10000] pixels");
  require_parameter(height >= 150 && height <= 10000, "height", height, "must be in [150, 10000] pixels");
}

int running_figure_process() noexcept { return g_figure_process.load(); }

bool program_available(const std::string& program) {
  const std::string command = "command -v " + shell_quote(program) + " >/dev/null 2>&1";
  const int status = std::system(command.c_str());
  return status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

std::string evaluation_gnuplot_script(const MonteCarloResult& r, const std::string& curves_csv,
                                      const std::string& prefix, const FigureOptions& o) {
  const std::string data = gp_string(curves_csv);
  const std::string where = "scenario " + r.scenario.name + ", " + std::to_string(r.options.runs) +
      " runs, seed " + std::to_string(r.options.base_seed);
  return assemble(
      o,
      {{prefix + "signal", signal_plot(r, data, "Signal and alpha_P estimates (run 0; " + where + ")")},
       {prefix + "error", error_plot(r, data, "alpha_P error of run 0 (" + where + ")")},
       {prefix + "rmse", rmse_plot(r, data, "alpha_P RMSE against time (" + where + ")")}},
      {1.4, 1.0, 1.0});
}

std::string sweep_gnuplot_script(const SweepResult& sweep, const std::string& sweep_csv,
                                 const std::string& prefix, const FigureOptions& o) {
  const std::string u = sweep.points.empty()
      ? "arcsec"
      : std::string(angle_unit_label(sweep.points.front().result.scenario.units));
  std::ostringstream s;
  s << "set title " << gp_string("alpha_P RMSE against " + sweep.spec.key) << "\nset xlabel "
    << gp_string(sweep_axis_label(sweep.spec.key)) << "\nset ylabel " << gp_string("alpha_P RMSE (" + u + ")")
    << "\nset logscale y\nset format y '%g'\nset key outside right\n";
  s << "plot " << gp_string(sweep_csv) << " using " << gp_column("axis") << ":" << gp_column("crlb_known")
    << " with lines dt 2 lw 1.5 lc rgb '#000000' title 'CRLB, w0 and xi known'";
  if (!sweep.points.empty()) {
    for (const auto& m : sweep.points.front().result.methods) {
      const std::string n(to_string(m.method));
      s << ", \\\n     '' using " << gp_column("axis") << ":" << gp_column(n + "_rmse")
        << " with linespoints lw 1.5 pt 7 ps 0.8 " << method_colour(m.method) << " title " << gp_string(n);
    }
  }
  s << "\n";
  return assemble(o, {{prefix + "sweep", s.str()}}, {1.0});
}

std::vector<std::string> evaluation_figure_files(const std::string& prefix, const FigureOptions& options) {
  const std::string p = safe_prefix(prefix);
  std::vector<std::string> stems;
  for (const char* name : kFigureNames) stems.push_back(p + name);
  std::vector<std::string> out{p + "curves.csv", p + "figures.gp", p + "gnuplot.log"};
  for (auto& f : expected_files(options, stems)) out.push_back(std::move(f));
  return out;
}

std::vector<std::string> sweep_figure_files(const std::string& prefix, const FigureOptions& options) {
  const std::string p = safe_prefix(prefix);
  std::vector<std::string> out{p + "sweep.csv", p + "sweep.gp", p + "sweep_gnuplot.log"};
  for (auto& f : expected_files(options, {p + "sweep"})) out.push_back(std::move(f));
  return out;
}

FigureResult write_evaluation_figures(const std::filesystem::path& directory, const std::string& prefix,
                                      const MonteCarloResult& result, const FigureOptions& options) {
  options.validate();
  if (result.t.empty())
    throw std::invalid_argument("figures: the result has no curves (keep_curves = false)");
  std::filesystem::create_directories(directory);
  const std::string p = safe_prefix(prefix);
  FigureResult out;
  const std::string csv = p + "curves.csv", script = p + "figures.gp";
  write_curves_csv(directory / csv, result);
  write_text_file(directory / script, evaluation_gnuplot_script(result, csv, p, options));
  out.data_files = {csv, script};
  std::vector<std::string> stems;
  for (const char* name : kFigureNames) stems.push_back(p + name);
  render(directory, script, p + "gnuplot.log", expected_files(options, stems), options, out);
  return out;
}

FigureResult write_sweep_figures(const std::filesystem::path& directory, const std::string& prefix,
                                 const SweepResult& sweep, const FigureOptions& options) {
  options.validate();
  std::filesystem::create_directories(directory);
  const std::string p = safe_prefix(prefix);
  FigureResult out;
  const std::string csv = p + "sweep.csv", script = p + "sweep.gp";
  write_sweep_csv(directory / csv, sweep);
  write_text_file(directory / script, sweep_gnuplot_script(sweep, csv, p, options));
  out.data_files = {csv, script};
  render(directory, script, p + "sweep_gnuplot.log", expected_files(options, {p + "sweep"}), options, out);
  return out;
}

std::string response_gnuplot_script(const EstimatorResponse& r, const std::string& frequency_csv,
                                    const std::string& title, const std::string& prefix,
                                    const FigureOptions& o) {
  const std::string d = gp_string(frequency_csv), f = gp_column("frequency");
  std::ostringstream s;
  s << "set multiplot layout 3,1 title " << gp_string(title) << "\nset logscale x\nset format x '%g'\n"
    << "set key inside top right box opaque\nset xlabel 'frequency (Hz)'\n";
  s << "set ylabel 'magnitude (dB)'\nset yrange [-40:6]\n";
  s << "plot " << d << " using " << f << ":" << gp_column("magnitude_db")
    << " with lines lw 2 lc rgb '#0060ad' title '|H|', \\\n     -3.0103 with lines dt 2 lc rgb '#808080' "
       "title '-3 dB', \\\n     -6.0206 with lines dt 3 lc rgb '#808080' title '-6 dB'\n";
  s << "set ylabel 'phase (deg)'\nset yrange [*:*]\n";
  s << "plot " << d << " using " << f << ":" << gp_column("phase_deg")
    << " with lines lw 2 lc rgb '#dd181f' title 'phase'\n";
  s << "set ylabel 'group delay (s)'\n";
  if (std::isfinite(r.step_delay) && r.step_delay > 0.0)
    s << "set yrange [" << format_number(-0.5 * r.step_delay) << ":" << format_number(3.0 * r.step_delay)
      << "]\n";
  s << "plot " << d << " using " << f << ":" << gp_column("group_delay")
    << " with lines lw 2 lc rgb '#00a000' title 'group delay'";
  if (std::isfinite(r.step_delay))
    s << ", \\\n     " << format_number(r.step_delay)
      << " with lines dt 2 lc rgb '#000000' title 'step delay'";
  s << "\nunset multiplot\n";
  return assemble(o, {{prefix + "response", s.str()}}, {1.6});
}

std::vector<std::string> response_figure_files(const std::string& prefix, const FigureOptions& options) {
  const std::string p = safe_prefix(prefix);
  std::vector<std::string> out{p + "response.csv", p + "response.gp", p + "response_gnuplot.log"};
  for (auto& f : expected_files(options, {p + "response"})) out.push_back(std::move(f));
  return out;
}

FigureResult write_response_figures(const std::filesystem::path& directory, const std::string& prefix,
                                    const EstimatorResponse& response, const std::string& title,
                                    const FigureOptions& options) {
  options.validate();
  std::filesystem::create_directories(directory);
  const std::string p = safe_prefix(prefix);
  FigureResult out;
  const std::string csv = p + "response.csv", script = p + "response.gp";
  {
    std::ostringstream data;
    data.precision(10);
    data << "frequency,magnitude,magnitude_db,phase_deg,group_delay\n";
    for (const FrequencyPoint& q : response.frequency) {
      data << q.frequency << "," << q.magnitude << "," << 20.0 * std::log10(q.magnitude) << ","
           << q.phase * 180.0 / std::numbers::pi << "," << q.group_delay << "\n";
    }
    write_text_file(directory / csv, data.str());
  }
  write_text_file(directory / script, response_gnuplot_script(response, csv, title, p, options));
  out.data_files = {csv, script};
  render(directory, script, p + "response_gnuplot.log", expected_files(options, {p + "response"}), options,
         out);
  return out;
}

}  // namespace accelid
