#include "accelid/evaluate/calibration_training.hpp"

#include <algorithm>
#include <cmath>
#include <span>

#include "accelid/io/csv_reader.hpp"
#include "accelid/io/signal_reader.hpp"

namespace accelid {

CalibrationRecord read_calibration_record(std::istream& in, const std::string& source,
                                          const std::string& time_column, const std::string& signal_column,
                                          std::optional<double> dt) {
  SignalColumns columns;
  columns.time = time_column;
  columns.signal = signal_column;
  columns.reference = {"alpha_p_true", "alpha_c_true", "alpha_s_true"};
  SignalReader reader(in, source, columns, dt);
  CalibrationRecord record;
  SignalSample sample;
  bool first = true;
  while (reader.next(sample)) {
    if (first && !reader.has_reference(0)) {
      throw CsvError(source, 1, "no column named 'alpha_p_true': a calibration record needs the reference");
    }
    first = false;
    for (std::size_t m = 0; m < sample.missing_before; ++m) {
      for (auto* v : {&record.alpha, &record.p, &record.c, &record.s}) v->push_back(kNaN);
    }
    record.alpha.push_back(sample.alpha);
    record.p.push_back(sample.reference[0]);
    record.c.push_back(sample.reference[1]);
    record.s.push_back(sample.reference[2]);
  }
  if (!reader.dt()) throw CsvError(source, 2, "a calibration record needs at least two rows");
  record.has_c = reader.has_reference(1);
  record.has_s = reader.has_reference(2);
  record.dt = *reader.dt();
  return record;
}

std::size_t drop_windows_with_reference_change(std::vector<double>& p, int window, std::size_t stride) {
  const auto k = static_cast<std::size_t>(window);
  std::size_t last_change = 0;  // index of the latest sample that differs from the one before
  std::vector<std::size_t> marked;
  for (std::size_t e = 0; e < p.size(); ++e) {
    if (e > 0 && std::isfinite(p[e]) && std::isfinite(p[e - 1]) &&
        std::abs(p[e] - p[e - 1]) > 1e-12 * std::max({1.0, std::abs(p[e]), std::abs(p[e - 1])})) {
      last_change = e;
    }
    if (e + 1 < k || (e + 1 - k) % stride != 0) continue;
    if (last_change > e + 1 - k && std::isfinite(p[e])) marked.push_back(e);
  }
  for (std::size_t e : marked) p[e] = kNaN;
  return marked.size();
}

CalibrationTrainingSet calibration_training_set(CalibrationRecord& record, int window, std::size_t stride) {
  CalibrationTrainingSet out{TrainingSet(window), 0};
  out.reference_changes = drop_windows_with_reference_change(record.p, window, stride);
  const RecordColumns columns{record.alpha, record.p,
                              record.has_c ? std::span<const double>(record.c) : std::span<const double>{},
                              record.has_s ? std::span<const double>(record.s) : std::span<const double>{}};
  out.set.add_record(columns, stride);
  return out;
}

}  // namespace accelid
