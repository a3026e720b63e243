#include "accelid/pipeline/estimate_pipeline.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "accelid/io/csv_reader.hpp"
#include "accelid/io/csv_writer.hpp"

namespace accelid {
namespace {

// A last line without a line end is read as a row (a hand-written file often lacks the final newline), but
// a file cut off in the middle of a number cannot be told from a complete one: say so, naming the line.
void warn_if_unterminated(const SampleSource& reader, RunChecks* checks) {
  if (checks != nullptr && reader.last_line_unterminated()) {
    checks->notice(reader.source() + ":" + std::to_string(reader.line()) +
                   ": the last line has no line end; it was read as a complete row (if the file was cut off, "
                   "its last number may be incomplete)");
  }
}

// Zero data rows is an error, unless a stop (SIGINT) ended the input before the first one arrived.
void require_rows(const SampleSource& reader, std::size_t rows) {
  if (rows == 0 && !reader.stopped())
    throw CsvError(reader.source(), reader.line(), "no data rows after the header");
}

/// The accel, accel_std cells; counts the rows whose alpha_P is outside the model's range (written empty).
class AccelColumns {
 public:
  explicit AccelColumns(const PipelineOptions& options) : model_(options.accel) {}
  void add(EstimateRowSink& writer, const Estimate& e, std::size_t line) {
    if (!model_) return;
    const AccelEstimate a = model_->convert(e.alpha_p, e.alpha_p_std);
    if (!a.in_range && out_of_range_++ == 0) first_line_ = line;
    writer.add(a.accel);
    writer.add(a.accel_std);
  }
  /// Never silently wrong: an empty accel cell of a row that had an alpha_P is reported.
  void warn(const std::string& source, RunChecks* checks) const {
    if (out_of_range_ == 0 || checks == nullptr) return;
    std::ostringstream text;
    text << source << ": " << out_of_range_ << " row(s), the first at line/row " << first_line_
         << ", have an alpha_P outside the " << to_string(model_->kind)
         << " acceleration model's range (pendulum: |alpha_P - bias| >= 90 deg); their accel is empty";
    checks->notice(text.str());
  }

 private:
  const std::optional<AccelerationModel>& model_;
  std::size_t out_of_range_ = 0, first_line_ = 0;
};

/// One output row; `extra` holds room for the estimator's extra outputs.
/// `stamp_column` >= 0: the t column is that extra output (--stamp centroid).
void write_estimate_row(EstimateRowSink& writer, const Estimator& estimator, double t, const Estimate& e,
                        std::vector<double>& extra, AccelColumns& accel, std::size_t line,
                        int stamp_column = -1) {
  if (!extra.empty()) estimator.extra_outputs(t, e, extra);
  writer.add(stamp_column >= 0 ? extra[static_cast<std::size_t>(stamp_column)] : t);
  for (const double v : {e.alpha_p, e.alpha_c, e.alpha_s, e.alpha_p_std, e.nis}) writer.add(v);
  if (estimator.identifies_parameters())
    for (const double v : {e.omega0, e.omega0_std, e.xi, e.xi_std}) writer.add(v);
  for (double v : extra) writer.add(v);
  accel.add(writer, e, line);
  writer.add(e.status);
  writer.end_row();
}

/// --stamp centroid: the index of the estimator's t_ref output (-1 without the option);
/// std::invalid_argument for a method that has none.
int centroid_column(const PipelineOptions& options, const Estimator& estimator) {
  if (!options.stamp_centroid) return -1;
  const auto names = estimator.extra_output_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "t_ref") return static_cast<int>(i);
  }
  throw std::invalid_argument("--stamp centroid: --method " + std::string(estimator.name()) +
                              " has no t_ref column (a window method: lsq)");
}

std::string percent(double fraction) { return format_significant(100.0 * fraction, 3) + " %"; }

/// The once-only warnings about the time stamps: jitter beyond the strict rule's 1e-3, and a grid interval that
/// drifts away from the nominal dt the grid-bound methods were built with.
class TimeStampWarnings {
 public:
  TimeStampWarnings(const PipelineOptions& options, std::string method)
      : checks_(options.checks), nominal_times_(options.nominal_times), method_(std::move(method)) {}
  /// After each row (`line` of the input) once the nominal dt is known.
  void observe(const SampleSource& reader, std::size_t line, bool timed) {
    if (checks_ == nullptr) return;
    const SampleClock& clock = reader.clock();
    const TimeJitterStats& stats = clock.stats();
    if (!jitter_warned_ && stats.beyond_strict > 0 && clock.dt()) {
      jitter_warned_ = true;
      std::ostringstream text;
      text << reader.source() << ": time stamps jitter: by line " << line << " the steps deviate from whole "
           << "multiples of dt = " << *clock.dt() << " s by up to " << percent(stats.max_deviation)
           << " of it (rms " << percent(stats.rms()) << " over " << stats.steps << " steps; accepted within "
           << "--time-jitter " << clock.jitter() << "); "
           << (timed ? method_ +
                       " uses the actual sample times (lsq, adaline and adaptive --smooth run on the nominal "
                       "grid)"
                     : method_ + " runs on the nominal grid (dt = " + format(*clock.dt()) + " s" +
                       (nominal_times_ ? ", as --sample-times nominal asks" : "") +
                       "); kalman and adaptive can use the actual sample times");
      checks_->warn("time-jitter", text.str());
    }
    // The grid interval is the mean of 64 steps, so its own noise is about rms / 64: warn beyond 6 of that (and
    // beyond 1e-3, tested first: this runs on every row and rms() takes a square root).
    if (!drift_warned_ && clock.settled() && stats.max_drift > 1e-3 &&
        stats.max_drift > 6.0 * stats.rms() / static_cast<double>(kClockWindow)) {
      drift_warned_ = true;
      std::ostringstream text;
      text << reader.source() << ":" << line << ": the sampling interval drifts: " << clock.grid_dt()
           << " s over the last " << kClockWindow << " stamps, "
           << percent(clock.grid_dt() / *clock.dt() - 1.0) << " from the nominal dt = " << *clock.dt()
           << " s; "
           << (timed ? method_ + " follows it (actual sample times)" : method_ + " runs on the nominal grid")
           << "; a method on the nominal grid sees it as a w0 error of that size";
      checks_->warn("time-drift", text.str());
    }
  }

 private:
  static std::string format(double v) { return format_significant(v, 6); }
  RunChecks* checks_;
  bool nominal_times_;
  std::string method_;
  bool jitter_warned_ = false, drift_warned_ = false;
};

}  // namespace

void run_batch_pipeline(SampleSource& reader, const EstimatorFactory& factory, const RowSinkFactory& output,
                        const PipelineOptions& options) {
  reader.clock().set_jitter(options.time_jitter);
  TimeStampWarnings time_warnings(options, "the smoother");
  std::vector<double> alpha, times;
  std::vector<std::size_t> row_index, lines;  // grid index and input line of each input row
  SignalSample sample;
  // A stop (SIGINT) ends the input; the rows read so far are smoothed and written.
  while (reader.next(sample)) {
    alpha.insert(alpha.end(), sample.missing_before, kNaN);
    row_index.push_back(alpha.size());
    alpha.push_back(sample.alpha);
    times.push_back(sample.t);
    lines.push_back(reader.line());
  }
  time_warnings.observe(reader, reader.line(), false);  // the whole record's statistics
  warn_if_unterminated(reader, options.checks);
  if (options.checks != nullptr && !reader.layout_description().empty())
    options.checks->note("input: " + reader.layout_description());
  require_rows(reader, times.size());
  if (times.empty()) return;
  if (!reader.dt())
    throw std::invalid_argument(reader.source() +
                                ": a single data row does not give the sampling interval: give --dt");
  if (options.prefix) {
    for (std::size_t n = 1; n <= alpha.size(); ++n)
      if (options.prefix(std::span<const double>(alpha.data(), n), *reader.dt(), n == alpha.size())) break;
  }
  const std::unique_ptr<Estimator> estimator = factory(*reader.dt());
  (void)centroid_column(options, *estimator);  // --stamp centroid needs a t_ref: refused here
  const std::vector<Estimate> estimates = estimator->smooth(alpha);
  const std::unique_ptr<EstimateRowSink> sink = output(estimate_columns(options, *estimator));
  EstimateRowSink& writer = *sink;
  std::vector<double> extra(estimator->extra_output_names().size());
  AccelColumns accel(options);
  for (std::size_t i = 0; i < times.size(); ++i) {
    write_estimate_row(writer, *estimator, times[i], estimates[row_index[i]], extra, accel, lines[i]);
    if (options.checks != nullptr) options.checks->observe(alpha[row_index[i]], estimates[row_index[i]]);
  }
  writer.finish();
  accel.warn(reader.source(), options.checks);
}

std::vector<std::string> estimate_columns(const PipelineOptions& options, const Estimator& estimator) {
  return estimate_columns(
      MethodOutputs{.parameters = estimator.identifies_parameters(), .extra = estimator.extra_output_names()},
      options.accel.has_value());
}

void run_pipeline(SampleSource& reader, const EstimatorFactory& factory, const RowSinkFactory& output,
                  const PipelineOptions& options) {
  reader.clock().set_jitter(options.time_jitter);

  // The estimator needs dt: take it from --dt, or from the first rows' time stamps (the first step, or with
  // --time-jitter > 0 their mean over up to 64 steps: sample_clock.hpp).
  std::vector<SignalSample> pending;
  SignalSample sample;
  while (!reader.clock().settled() && reader.next(sample)) pending.push_back(sample);
  if (!reader.dt()) {
    require_rows(reader, pending.size());
    if (reader.stopped()) return;  // stopped before the second row: nothing can be estimated without dt
    throw std::invalid_argument(reader.source() +
                                ": a single data row does not give the sampling interval: give --dt");
  }
  const double nominal_dt = *reader.dt();
  if (options.prefix) {
    std::vector<double> seen;
    for (const auto& s : pending) {
      seen.insert(seen.end(), s.missing_before, kNaN);
      seen.push_back(s.alpha);
    }
    bool done = !seen.empty() && options.prefix(seen, nominal_dt, false);
    while (!done && reader.next(sample)) {
      pending.push_back(sample);
      seen.insert(seen.end(), sample.missing_before, kNaN);
      seen.push_back(sample.alpha);
      done = options.prefix(seen, nominal_dt, false);
    }
    if (!done && !seen.empty()) options.prefix(seen, nominal_dt, true);
  }
  std::unique_ptr<Estimator> estimator = factory(nominal_dt);
  const bool timed = estimator->uses_sample_times() && !options.nominal_times;
  TimeStampWarnings time_warnings(options, std::string(estimator->name()));

  const std::unique_ptr<EstimateRowSink> sink = output(estimate_columns(options, *estimator));
  EstimateRowSink& writer = *sink;
  std::vector<double> extra(estimator->extra_output_names().size());
  AccelColumns accel(options);
  const int stamp_column = centroid_column(options, *estimator);
  auto process = [&](const SignalSample& s) {
    // The actual step, split evenly over the missing samples before this row; the nominal step when it agrees.
    const double h = timed ? timed_interval(s.step, s.missing_before, nominal_dt) : kNaN;
    const bool off_grid = !std::isnan(h);
    for (std::size_t m = 0; m < s.missing_before; ++m)
      (void)(off_grid ? estimator->step(kNaN, h) : estimator->step(kNaN));
    // A method that learns from a reference (the ADALINE) runs on the nominal grid: no timed step there.
    const Estimate e = options.reference_input
        ? estimator->step_with_reference(s.alpha, Vector3(s.reference[0], s.reference[1], s.reference[2]))
        : (off_grid ? estimator->step(s.alpha, h) : estimator->step(s.alpha));
    write_estimate_row(writer, *estimator, s.t, e, extra, accel, reader.line(), stamp_column);
    if (options.checks != nullptr) options.checks->observe(s.alpha, e);
    if (options.checks != nullptr && !extra.empty())
      options.checks->observe_extra(s.t, estimator->extra_output_names(), extra);
    if (const ConsistencyMonitor* monitor = estimator->consistency_monitor(); options.checks != nullptr &&
        monitor != nullptr && e.status == Status::kModelMismatch && monitor->whiteness_alarm())
      options.checks->observe_correlated(monitor->whiteness().autocorrelation(0));
    time_warnings.observe(reader, reader.line(), timed);
  };
  for (const auto& s : pending) process(s);
  std::size_t rows = pending.size();
  // A stop (SIGINT) ends the input: every row read before it still gets its output row.
  while (reader.next(sample)) {
    process(sample);
    ++rows;
  }
  require_rows(reader, rows);  // before the output is put in place: a failed run leaves no header-only file
  if (options.checks != nullptr && !reader.layout_description().empty())
    options.checks->note("input: " + reader.layout_description());
  writer.finish();
  accel.warn(reader.source(), options.checks);
  warn_if_unterminated(reader, options.checks);
}

}  // namespace accelid
