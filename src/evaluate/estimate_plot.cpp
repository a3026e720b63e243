#include "accelid/evaluate/estimate_plot.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "accelid/evaluate/report.hpp"
#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"
#include "accelid/types.hpp"
#include "gnuplot.hpp"

namespace accelid {
namespace {

using detail::gp_string;

constexpr const char* kStatusColours[kStatusCodeCount] = {"#2ca02c", "#a0a0a0", "#1f77b4", "#ff7f0e",
                                                          "#9467bd", "#d62728", "#8c564b"};

/// Finite values of `v` at rows whose status is `code` (all finite values when too few are).
std::vector<double> finite_values(const std::vector<double>& v, const std::vector<double>& status) {
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (std::isfinite(v[i]) && status[i] == 0.0) out.push_back(v[i]);
  if (out.size() < 2) {
    out.clear();
    for (const double x : v)
      if (std::isfinite(x)) out.push_back(x);
  }
  return out;
}

double quantile(std::vector<double>& v, double q) {
  const auto k = static_cast<std::size_t>(std::floor(q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

/// The band of value +- 2 std (empty when std is absent).
DecimatedBand band_of(const std::vector<double>& t, const std::vector<double>& value,
                      const std::vector<double>* std, double t0, double t1, std::size_t buckets) {
  if (std == nullptr) return {};
  std::vector<double> lo(value.size()), hi(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    lo[i] = value[i] - 2.0 * (*std)[i];
    hi[i] = value[i] + 2.0 * (*std)[i];
  }
  return decimate_band(t, lo, hi, t0, t1, buckets);
}

// gnuplot reads NaN as undefined: the line breaks there.
std::string number(double v) { return std::isfinite(v) ? format_number(v) : "NaN"; }

void write_series(const std::filesystem::path& path, const std::string& y_name, const DecimatedSeries& s) {
  std::string text = "t," + y_name + "\n";
  for (std::size_t i = 0; i < s.x.size(); ++i) text += number(s.x[i]) + "," + number(s.y[i]) + "\n";
  write_text_file(path, text);
}

void write_band(const std::filesystem::path& path, const DecimatedBand& b) {
  std::string text = "t,lo,hi\n";
  for (std::size_t i = 0; i < b.x.size(); ++i)
    text += number(b.x[i]) + "," + number(b.lo[i]) + "," + number(b.hi[i]) + "\n";
  write_text_file(path, text);
}

/// begin, end: the rows' times; half_width: what is drawn each side of the centre (at least half a pixel
/// column, so that one row is visible); lane = code.
void write_status(const std::filesystem::path& path, const EstimatePlotData& d, double pixel) {
  std::string text = "begin,end,code,word,centre,half_width,colour\n";
  for (const auto& s : d.status) {
    const double half = std::max(0.5 * (s.end - s.begin), 0.5 * pixel);
    unsigned colour = 0;
    std::sscanf(kStatusColours[s.code] + 1, "%x", &colour);
    text += number(s.begin) + "," + number(s.end) + "," + std::to_string(s.code) + "," +
        std::string(status_word(s.code)) + "," + number(0.5 * (s.begin + s.end)) + "," + number(half) + "," +
        std::to_string(colour) + "\n";
  }
  write_text_file(path, text);
}

std::string col(const char* name) { return std::string("(column(\"") + name + "\"))"; }

struct Panel {
  double weight = 1.0;
  std::string commands;  // set ... and plot ...
};

std::string xrange(const EstimatePlotData& d) {
  const double pad = d.t_end > d.t_begin ? 0.0 : 0.5;
  return "set xrange [" + number(d.t_begin - pad) + ":" + number(d.t_end + pad) + "]\n";
}

std::string line_panel(const std::string& ylabel, const std::string& line_file, const std::string& band_file,
                       bool band, const std::string& colour, const std::string& title) {
  // %.6g: xi and omega0 often vary in their fifth digit.
  std::string s = "set ylabel " + gp_string(ylabel) + "\nset yrange [*:*]\nset format y '%.6g'\nplot ";
  if (band) {
    s += gp_string(band_file) + " using " + col("t") + ":" + col("lo") + ":" + col("hi") +
        " with filledcurves fc rgb '" + colour +
        "' fs transparent solid 0.25 noborder title '+-2 std', \\\n     ";
  }
  s += gp_string(line_file) + " using 1:2 with lines lw 1.5 lc rgb '" + colour + "' title " +
      gp_string(title) + "\nset format y '% h'\n";
  return s;
}

}  // namespace

void EstimatePlotOptions::validate() const {
  if (gnuplot.empty()) throw std::invalid_argument("gnuplot = '' is out of range: must name a program");
  require_parameter(width >= 200 && width <= 10000, "width", width, "must be in [200, 10000] pixels");
  require_parameter(height == 0 || (height >= 150 && height <= 10000), "height", height,
                    "must be 0 (by the panels) or in [150, 10000] pixels");
}

EstimatePlotData estimate_plot_data(const EstimateTable& e, const PlotRecord* record,
                                    const EstimatePlotOptions& o) {
  o.validate();
  const std::vector<double>* t = e.find("t");
  const std::vector<double>* alpha_p = e.find("alpha_p");
  const std::vector<double>* status = e.find("status");
  if (t == nullptr || alpha_p == nullptr || status == nullptr) {
    throw std::invalid_argument("estimate_plot_data: the table needs the columns t, alpha_p and status");
  }
  if (e.rows() == 0) throw std::invalid_argument(e.source + ": no rows to plot");
  EstimatePlotData d;
  d.rows = e.rows();
  d.title = o.title.empty() ? std::filesystem::path(e.source).filename().string() : o.title;
  double t0 = INFINITY, t1 = -INFINITY;
  const auto span_of = [&](const std::vector<double>& v) {
    for (const double x : v) {
      if (!std::isfinite(x)) continue;
      t0 = std::min(t0, x);
      t1 = std::max(t1, x);
    }
  };
  span_of(*t);
  if (record != nullptr) span_of(record->t);
  if (!(t0 <= t1)) throw std::invalid_argument(e.source + ": column 't' has no finite time");
  d.t_begin = t0;
  d.t_end = t1;
  const auto buckets = static_cast<std::size_t>(o.width);
  // One pixel column in s (a one-row estimate: its x range is padded to 1 s, xrange()).
  const double pixel = (t1 > t0 ? t1 - t0 : 1.0) / static_cast<double>(o.width);

  if (record != nullptr) d.signal = decimate_min_max(record->t, record->alpha, t0, t1, buckets);
  if (record != nullptr && !record->alpha_p_true.empty()) {
    d.truth = decimate_min_max(record->t, record->alpha_p_true, t0, t1, buckets);
  } else if (const auto* truth = e.find("alpha_p_true")) {
    d.truth = decimate_min_max(*t, *truth, t0, t1, buckets);
  }
  d.alpha_p = decimate_min_max(*t, *alpha_p, t0, t1, buckets);
  d.alpha_p_band = band_of(*t, *alpha_p, e.find("alpha_p_std"), t0, t1, buckets);
  d.status = status_intervals(*t, *status, pixel);
  for (const double c : *status)
    if (c >= 0.0 && c < kStatusCodeCount) ++d.status_counts[static_cast<std::size_t>(c)];

  // The alpha_P axis: a Kalman filter's first rows (diffuse prior) or a wild warm-up would otherwise squeeze
  // the interesting part into one line; 0.5 % of the ok rows may fall outside.
  std::vector<double> values = finite_values(*alpha_p, *status);
  if (!values.empty()) {
    double lo = quantile(values, 0.005), hi = quantile(values, 0.995);
    for (const double v : d.truth.y) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    double spread = 0.0;
    if (const auto* s = e.find("alpha_p_std")) {
      std::vector<double> stds = finite_values(*s, *status);
      if (!stds.empty()) spread = 2.0 * quantile(stds, 0.5);
    }
    const double pad = std::max({0.1 * (hi - lo), 1.5 * spread, 1e-9 * std::max(std::abs(lo), 1.0)});
    d.alpha_p_lo = lo - pad;
    d.alpha_p_hi = hi + pad;
  }

  const auto optional_line = [&](const char* name, const char* std_name, DecimatedSeries& line,
                                 DecimatedBand& band) {
    const auto* v = e.find(name);
    if (v == nullptr) return false;
    line = decimate_min_max(*t, *v, t0, t1, buckets);
    band = band_of(*t, *v, e.find(std_name), t0, t1, buckets);
    return true;
  };
  d.has_omega0 = optional_line("omega0", "omega0_std", d.omega0, d.omega0_band);
  d.has_xi = optional_line("xi", "xi_std", d.xi, d.xi_band);
  d.has_accel = optional_line("accel", "accel_std", d.accel, d.accel_band);
  return d;
}

std::string estimate_plot_script(const EstimatePlotData& d, const std::string& figure,
                                 const EstimatePlotOptions& o) {
  const std::string u(angle_unit_label(o.units));
  std::vector<Panel> panels;
  if (!d.signal.x.empty()) {
    panels.push_back(
        {1.0,
         "set ylabel " + gp_string("angle (" + u + ")") +
             "\nset yrange [*:*]\nplot 'plot_signal.csv' using 1:2 with lines lw 1 lc rgb '#808080' "
             "title 'measured alpha*', \\\n     'plot_alpha_p.csv' using 1:2 with lines lw 1.5 lc "
             "rgb '#1f77b4' title 'alpha_P estimate'\n"});
  }
  {
    std::string s = "set ylabel " + gp_string("alpha_P (" + u + ")") + "\n";
    s += d.alpha_p_lo < d.alpha_p_hi
        ? "set yrange [" + number(d.alpha_p_lo) + ":" + number(d.alpha_p_hi) + "]\n"
        : std::string("set yrange [*:*]\n");
    s += "plot ";
    if (!d.alpha_p_band.x.empty()) {
      s += "'plot_alpha_p_band.csv' using " + col("t") + ":" + col("lo") + ":" + col("hi") +
          " with filledcurves fc rgb '#1f77b4' fs transparent solid 0.25 noborder title '+-2 alpha_p_std', "
          "\\\n     ";
    }
    s += "'plot_alpha_p.csv' using 1:2 with lines lw 1.5 lc rgb '#1f77b4' title 'alpha_P estimate'";
    if (!d.truth.x.empty())
      s += ", \\\n     'plot_truth.csv' using 1:2 with lines lw 1.5 dt 2 lc rgb '#000000' title "
           "'alpha_p_true'";
    panels.push_back({1.2, s + "\n"});
  }
  {
    std::string s =
        "set ylabel 'status'\nset yrange [-0.6:" + std::to_string(kStatusCodeCount) + "-0.4]\nset ytics (";
    for (int c = 0; c < kStatusCodeCount; ++c) {
      s += (c ? ", " : "") +
          gp_string(std::string(status_word(c)) + " " + std::to_string(d.status_counts[c])) + " " +
          std::to_string(c);
    }
    s += ")\nset grid noytics\nunset key\nplot 'plot_status.csv' using " + col("centre") + ":" + col("code") +
        ":" + col("half_width") + ":(0.38):" + col("colour") +
        " with boxxyerror fs solid 1.0 noborder lc rgb variable notitle\n"
        "set ytics autofreq\nset grid ytics\nset key top right opaque box\n";
    panels.push_back({0.9, s});
  }
  if (d.has_omega0) {
    panels.push_back({0.8,
                      line_panel("omega0 (rad/s)", "plot_omega0.csv", "plot_omega0_band.csv",
                                 !d.omega0_band.x.empty(), "#ff7f0e", "omega0")});
  }
  if (d.has_xi) {
    panels.push_back(
        {0.8,
         line_panel("xi (1/s)", "plot_xi.csv", "plot_xi_band.csv", !d.xi_band.x.empty(), "#2ca02c", "xi")});
  }
  if (d.has_accel) {
    panels.push_back({0.9,
                      line_panel("accel", "plot_accel.csv", "plot_accel_band.csv", !d.accel_band.x.empty(),
                                 "#9467bd", "accel")});
  }
  double total = 0.0;
  for (const auto& p : panels) total += p.weight;
  const int height = o.height > 0 ? o.height : static_cast<int>(std::lround(80.0 + 230.0 * total));
  const std::string extension = std::filesystem::path(figure).extension() == ".svg" ? "svg" : "png";

  std::ostringstream s;
  s << "# Generated by accelid " << ACCELID_VERSION << "; run `gnuplot plot.gp` in its directory.\n"
    << detail::kGnuplotPreamble
    << detail::gnuplot_terminal(extension, o.width, height)
    // accelid itself draws into a temporary file (gnuplot -e "accelid_output='...'") and renames it into place.
    << "if (!exists('accelid_output')) accelid_output = " << gp_string(figure)
    << "\nset output accelid_output\n"
    << xrange(d) << "set lmargin 19\nset rmargin 5\nset key top right opaque box\n"
    << "set multiplot title " << gp_string(d.title + " (" + std::to_string(d.rows) + " rows)") << "\n";
  // Panels stacked by weight below a title band; only the lowest one has the time label.
  const double top = 1.0 - 40.0 / height, bottom = 0.0;
  double y = top;
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const double h = (top - bottom) * panels[k].weight / total;
    y -= h;
    s << "set origin 0," << number(y) << "\nset size 1," << number(h) << "\n"
      << (k + 1 == panels.size() ? "set xlabel 'time (s)'\n" : "unset xlabel\n") << panels[k].commands;
  }
  s << "unset multiplot\nset output\n";
  return s.str();
}

FigureResult write_estimate_figure(const std::filesystem::path& directory,
                                   const std::filesystem::path& figure, const EstimatePlotData& d,
                                   const EstimatePlotOptions& o, const std::filesystem::path& draw_to) {
  o.validate();
  const std::string extension = figure.extension().string();
  if (extension != ".png" && extension != ".svg") {
    throw std::invalid_argument("figure '" + figure.string() + "': the name must end in .png or .svg");
  }
  std::filesystem::create_directories(directory);
  const std::filesystem::path target = std::filesystem::absolute(figure);
  const std::filesystem::path drawn = draw_to.empty() ? target : std::filesystem::absolute(draw_to);
  FigureResult out;
  const double pixel = (d.t_end > d.t_begin ? d.t_end - d.t_begin : 1.0) / static_cast<double>(o.width);
  write_series(directory / "plot_alpha_p.csv", "alpha_p", d.alpha_p);
  write_band(directory / "plot_alpha_p_band.csv", d.alpha_p_band);
  write_series(directory / "plot_signal.csv", "alpha", d.signal);
  write_series(directory / "plot_truth.csv", "alpha_p_true", d.truth);
  write_status(directory / "plot_status.csv", d, pixel);
  write_series(directory / "plot_omega0.csv", "omega0", d.omega0);
  write_band(directory / "plot_omega0_band.csv", d.omega0_band);
  write_series(directory / "plot_xi.csv", "xi", d.xi);
  write_band(directory / "plot_xi_band.csv", d.xi_band);
  write_series(directory / "plot_accel.csv", "accel", d.accel);
  write_band(directory / "plot_accel_band.csv", d.accel_band);
  write_text_file(directory / "plot.gp", estimate_plot_script(d, target.string(), o));
  out.data_files = {"plot_alpha_p.csv", "plot_alpha_p_band.csv", "plot_signal.csv",      "plot_truth.csv",
                    "plot_status.csv",  "plot_omega0.csv",       "plot_omega0_band.csv", "plot_xi.csv",
                    "plot_xi_band.csv", "plot_accel.csv",        "plot_accel_band.csv",  "plot.gp"};
  // A stale figure from an earlier run must not pass for this one.
  std::error_code ec;
  std::filesystem::remove(drawn, ec);
  std::vector<std::string> arguments;
  if (drawn != target) arguments = {"-e", "accelid_output = " + detail::gp_string(drawn.string())};
  detail::run_gnuplot(directory, "plot.gp", "gnuplot.log", {drawn.string()}, o.gnuplot, out, arguments);
  return out;
}

}  // namespace accelid
