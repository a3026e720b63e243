#include "accelid/gravity/survey_filter.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "accelid/io/csv_writer.hpp"

namespace accelid {

void SurveyFilter::validate() const {
  if (kind != Kind::kNone && !(length_s > 0.0 && std::isfinite(length_s))) {
    throw std::invalid_argument("filter length: must be a finite number of seconds > 0 (got " +
                                format_number(length_s) + ")");
  }
}

SurveyFilter parse_survey_filter(std::string_view text, std::string_view what) {
  const auto fail = [&] {
    return std::invalid_argument(std::string(what) + " '" + std::string(text) +
                                 "': expected blackman:S, gaussian:S (S = length in seconds > 0) or none");
  };
  if (text == "none") return {.kind = SurveyFilter::Kind::kNone, .length_s = 0.0};
  const auto colon = text.find(':');
  if (colon == std::string_view::npos) throw fail();
  const std::string_view name = text.substr(0, colon), number = text.substr(colon + 1);
  SurveyFilter f;
  if (name == "blackman") {
    f.kind = SurveyFilter::Kind::kBlackman;
  } else if (name == "gaussian") {
    f.kind = SurveyFilter::Kind::kGaussian;
  } else {
    throw fail();
  }
  const auto [end, error] = std::from_chars(number.data(), number.data() + number.size(), f.length_s);
  if (error != std::errc() || end != number.data() + number.size() || !(f.length_s > 0.0) ||
      !std::isfinite(f.length_s)) {
    throw fail();
  }
  return f;
}

std::string to_string(const SurveyFilter& filter) {
  switch (filter.kind) {
    case SurveyFilter::Kind::kNone: return "none";
    case SurveyFilter::Kind::kBlackman: return "blackman:" + format_number(filter.length_s);
    case SurveyFilter::Kind::kGaussian: return "gaussian:" + format_number(filter.length_s);
  }
  return "none";
}

std::vector<double> filter_taps(const SurveyFilter& filter, double dt) {
  filter.validate();
  if (!(dt > 0.0)) throw std::invalid_argument("filter_taps: dt must be > 0");
  if (filter.kind == SurveyFilter::Kind::kNone) return {1.0};
  const long half = std::lround(filter.length_s / (2.0 * dt));
  if (half < 1) return {1.0};
  const std::size_t n = static_cast<std::size_t>(2 * half + 1);
  std::vector<double> w(n);
  const double pi = std::numbers::pi;
  for (std::size_t j = 0; j < n; ++j) {
    const double k = static_cast<double>(static_cast<long>(j) - half);
    if (filter.kind == SurveyFilter::Kind::kBlackman) {
      const double x = k / static_cast<double>(2 * half);  // -1/2 .. 1/2
      w[j] = 0.42 + 0.5 * std::cos(2.0 * pi * x) + 0.08 * std::cos(4.0 * pi * x);
    } else {
      const double s = filter.length_s / 6.0;
      const double tau = k * dt;
      w[j] = std::exp(-tau * tau / (2.0 * s * s));
    }
  }
  // The Blackman window's ends are 0 (to rounding): keep them exactly 0 and symmetric.
  if (filter.kind == SurveyFilter::Kind::kBlackman) w.front() = w.back() = 0.0;
  double sum = 0.0;
  for (double v : w) sum += v;
  for (double& v : w) v /= sum;
  for (std::size_t j = 0; j < n / 2; ++j) w[n - 1 - j] = w[j];
  return w;
}

namespace {

double magnitude(std::span<const double> taps, double dt, double f) {
  const std::size_t half = (taps.size() - 1) / 2;
  // Symmetric taps: H(f) = w_0 + 2 sum_k w_k cos(2 pi f k dt), real.
  double h = taps[half];
  for (std::size_t k = 1; k <= half; ++k) {
    h += 2.0 * taps[half + k] * std::cos(2.0 * std::numbers::pi * f * static_cast<double>(k) * dt);
  }
  return std::abs(h);
}

}  // namespace

namespace {

/// The lowest f in (0, Nyquist] where gain(f) <= level: a grid of 4000 steps, then bisection.
template <class Gain>
double first_crossing(double nyquist, double level, const Gain& gain) {
  const int steps = 4000;
  double previous = 0.0;
  for (int i = 1; i <= steps; ++i) {
    const double f = nyquist * i / steps;
    if (gain(f) <= level) {
      double lo = previous, hi = f;
      for (int j = 0; j < 60; ++j) {
        const double mid = 0.5 * (lo + hi);
        (gain(mid) > level ? lo : hi) = mid;
      }
      return 0.5 * (lo + hi);
    }
    previous = f;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

double filter_cutoff_hz(std::span<const double> taps, double dt, double level) {
  return first_crossing(0.5 / dt, level, [&](double f) { return magnitude(taps, dt, f); });
}

double filter_cutoff_hz(std::span<const double> taps, double dt, double level,
                        std::span<const double> frequency, std::span<const double> magnitude_table) {
  if (frequency.empty() || frequency.size() != magnitude_table.size()) {
    throw std::invalid_argument("response table: frequency and magnitude must have the same length (>= 1)");
  }
  for (std::size_t i = 0; i < frequency.size(); ++i) {
    if (!std::isfinite(frequency[i]) || !(magnitude_table[i] >= 0.0) || !std::isfinite(magnitude_table[i]) ||
        (i > 0 && !(frequency[i] > frequency[i - 1]))) {
      throw std::invalid_argument("response table row " + std::to_string(i) +
                                  ": frequency must increase and magnitude be finite and >= 0");
    }
  }
  const auto other = [&](double f) {
    if (f <= frequency.front()) return magnitude_table.front();
    if (f >= frequency.back()) return magnitude_table.back();
    const auto it = std::upper_bound(frequency.begin(), frequency.end(), f);
    const std::size_t j = static_cast<std::size_t>(it - frequency.begin()) - 1;
    const double w = (f - frequency[j]) / (frequency[j + 1] - frequency[j]);
    return magnitude_table[j] + w * (magnitude_table[j + 1] - magnitude_table[j]);
  };
  return first_crossing(0.5 / dt, level, [&](double f) { return magnitude(taps, dt, f) * other(f); });
}

FilteredSeries filter_zero_phase(std::span<const double> taps, std::span<const double> x) {
  const std::size_t n = x.size();
  const long half = static_cast<long>((taps.size() - 1) / 2);
  FilteredSeries out{std::vector<double>(n, std::numeric_limits<double>::quiet_NaN()),
                     std::vector<char>(n, 0)};
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0, weight = 0.0;
    bool complete = true;
    for (long k = -half; k <= half; ++k) {
      const long j = static_cast<long>(i) + k;
      const double w = taps[static_cast<std::size_t>(k + half)];
      if (j < 0 || j >= static_cast<long>(n) || std::isnan(x[static_cast<std::size_t>(j)])) {
        if (w > 0.0) complete = false;
        continue;
      }
      sum += w * x[static_cast<std::size_t>(j)];
      weight += w;
    }
    out.complete[i] = complete ? 1 : 0;
    if (weight >= 0.5) out.value[i] = sum / weight;
  }
  return out;
}

CausalFir::CausalFir(std::vector<double> taps) : taps_(std::move(taps)), ring_(taps_.size(), 0.0) {
  if (taps_.empty() || taps_.size() % 2 == 0) throw std::invalid_argument("CausalFir: an odd number of taps");
}

double CausalFir::push(double x) noexcept {
  ring_[next_] = x;
  next_ = (next_ + 1) % ring_.size();
  if (filled_ < ring_.size()) ++filled_;
  if (filled_ < ring_.size()) return std::numeric_limits<double>::quiet_NaN();
  // ring_[next_] is the oldest sample: tap 0 multiplies it.
  double sum = 0.0;
  for (std::size_t k = 0; k < taps_.size(); ++k) sum += taps_[k] * ring_[(next_ + k) % ring_.size()];
  return sum;  // NaN while a gap is in the window
}

void CausalFir::reset() noexcept {
  next_ = filled_ = 0;
  for (double& v : ring_) v = 0.0;
}

}  // namespace accelid
