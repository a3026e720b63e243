// The survey's signal processing: the polynomial differentiator and the low-pass filters.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "accelid/gravity/differentiator.hpp"
#include "accelid/gravity/survey_filter.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

/// p(t) = sum c_k t^k and its derivatives.
struct Poly {
  std::vector<double> c;
  double at(double t, int d) const {
    double sum = 0.0;
    for (std::size_t k = static_cast<std::size_t>(d); k < c.size(); ++k) {
      double f = 1.0;
      for (int j = 0; j < d; ++j) f *= static_cast<double>(k - static_cast<std::size_t>(j));
      sum += c[k] * f * std::pow(t, static_cast<double>(k) - d);
    }
    return sum;
  }
};

std::vector<double> times(std::size_t n, double dt, double jitter, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = 100.0 + static_cast<double>(i) * dt + u(rng) * dt;
  return t;
}

TEST(Differentiator, ExactOnPolynomialsUpToItsDegreeAtEverySampleIncludingTheEnds) {
  for (int degree : {2, 3, 4, 6}) {
    for (double jitter : {0.0, 0.3}) {
      const DifferentiatorOptions o{.degree = degree, .half_width = degree + 2};
      const std::vector<double> t = times(60, 0.5, jitter, 3);
      Poly p{{}};
      for (int k = 0; k <= degree; ++k) p.c.push_back(std::pow(-0.7, k) / (k + 1.0));
      std::vector<double> x;
      for (double ti : t) x.push_back(p.at(ti - 110.0, 0));
      const TrackDerivatives d = differentiate(t, x, o);
      for (std::size_t i = 0; i < t.size(); ++i) {
        const double tau = t[i] - 110.0;
        // Rounding: the fit sums ~|x| sized terms; scale by the largest derivative magnitude nearby.
        const double scale = 1.0 + std::abs(p.at(tau, 0)) + std::abs(p.at(tau, 1)) + std::abs(p.at(tau, 2));
        EXPECT_NEAR(d.first[i], p.at(tau, 1), 1e-9 * scale) << "degree " << degree << " i " << i;
        EXPECT_NEAR(d.second[i], p.at(tau, 2), 1e-8 * scale) << "degree " << degree << " i " << i;
      }
    }
  }
}

TEST(Differentiator, NotExactBeyondItsDegree) {
  // The order is what it claims. A centred window at a uniform step is also exact on t^(p+1) for an even p
  // (odd powers cancel at the centre, as for Savitzky-Golay), so the centre sees t^(p+2), the end t^(p+1).
  const DifferentiatorOptions o{.degree = 4, .half_width = 6};
  const std::vector<double> t = times(40, 1.0, 0.0, 1);
  for (int power : {5, 6}) {
    std::vector<double> x;
    for (double ti : t) x.push_back(std::pow(ti - 120.0, power));
    const TrackDerivatives d = differentiate(t, x, o);
    const std::size_t i = power == 5 ? 0 : 20;
    const double exact = power * (power - 1.0) * std::pow(t[i] - 120.0, power - 2);
    EXPECT_GE(std::abs(d.second[i] - exact), 1.0) << power;
    EXPECT_LE(std::abs(d.second[i] - exact), 1e6) << power;
  }
}

TEST(Differentiator, NoiseGainMatchesMonteCarlo) {
  const std::uint64_t seed = test::test_seed(5);
  ACCELID_SEED_TRACE(seed);
  const DifferentiatorOptions o{};
  const double dt = 0.5, sigma = 0.01;
  const std::size_t n = 30000;
  std::vector<double> t(n), x(n);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  for (std::size_t i = 0; i < n; ++i) t[i] = static_cast<double>(i) * dt, x[i] = noise(rng);
  const TrackDerivatives d = differentiate(t, x, o);
  // Every (2m+1)-th output uses disjoint samples: independent draws of the derivative's noise.
  const std::size_t width = 2 * static_cast<std::size_t>(o.half_width) + 1;
  double s1 = 0.0, s2 = 0.0;
  std::size_t count = 0;
  for (std::size_t i = width; i + width < n; i += width)
    s1 += d.first[i] * d.first[i], s2 += d.second[i] * d.second[i], ++count;
  const double std1 = std::sqrt(s1 / count), std2 = std::sqrt(s2 / count);
  const double expected1 = sigma * first_derivative_noise_gain(o) / dt;
  const double expected2 = sigma * second_derivative_noise_gain(o) / (dt * dt);
  // Relative standard error of an rms from `count` normal draws: 1 / sqrt(2 count).
  const double tolerance = test::kZ / std::sqrt(2.0 * static_cast<double>(count));
  EXPECT_LE(std::abs(std1 / expected1 - 1.0), tolerance) << count << " draws";
  EXPECT_LE(std::abs(std2 / expected2 - 1.0), tolerance) << count << " draws";
}

TEST(Differentiator, RejectsBadOptions) {
  EXPECT_THROW((DifferentiatorOptions{.degree = 1, .half_width = 3}.validate()), std::invalid_argument);
  EXPECT_THROW((DifferentiatorOptions{.degree = 4, .half_width = 1}.validate()), std::invalid_argument);
  const std::vector<double> t{0, 1, 2}, x{0, 1, 4};
  EXPECT_THROW(differentiate(t, x), std::invalid_argument);
}

double response(const std::vector<double>& taps, double dt, double f, double& imaginary) {
  const long half = static_cast<long>(taps.size() - 1) / 2;
  double re = 0.0, im = 0.0;
  for (long k = -half; k <= half; ++k) {
    const double w = taps[static_cast<std::size_t>(k + half)], phase = 2.0 * std::numbers::pi * f * k * dt;
    re += w * std::cos(phase), im -= w * std::sin(phase);
  }
  imaginary = im;
  return re;
}

TEST(SurveyFilter, DcGainOneSymmetricAndZeroPhase) {
  for (const char* spec : {"blackman:240", "gaussian:120", "blackman:7", "none"}) {
    const SurveyFilter f = parse_survey_filter(spec);
    const double dt = 0.1;
    const std::vector<double> w = filter_taps(f, dt);
    ASSERT_EQ(w.size() % 2, 1u) << spec;
    double sum = 0.0;
    for (double v : w) sum += v;
    EXPECT_NEAR(sum, 1.0, 1e-13) << spec;
    for (std::size_t k = 0; k < w.size(); ++k) EXPECT_EQ(w[k], w[w.size() - 1 - k]) << spec;
    for (double freq : {0.0, 0.001, 0.003, 0.01, 0.3}) {
      double im = 0.0;
      const double re = response(w, dt, freq, im);
      EXPECT_LE(std::abs(im), 1e-13) << spec << " f " << freq;
      if (freq == 0.0) EXPECT_NEAR(re, 1.0, 1e-13);
    }
    // A sinusoid comes out in phase, scaled by the real response.
    const double freq = 0.002;
    std::vector<double> x(40000);
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::cos(2.0 * std::numbers::pi * freq * i * dt + 0.3);
    const FilteredSeries y = filter_zero_phase(w, x);
    double im = 0.0;
    const double gain = response(w, dt, freq, im);
    for (std::size_t i = w.size(); i + w.size() < x.size(); i += 997) {
      ASSERT_TRUE(y.complete[i]);
      EXPECT_NEAR(y.value[i], gain * x[i], 1e-12) << spec;
    }
  }
}

TEST(SurveyFilter, LengthAndCutoff) {
  const SurveyFilter f = parse_survey_filter("blackman:240");
  const std::vector<double> w = filter_taps(f, 1.0);
  EXPECT_EQ(w.size(), 241u);
  const double fc = filter_cutoff_hz(w, 1.0, 0.5);
  double im = 0.0;
  EXPECT_NEAR(response(w, 1.0, fc, im), 0.5, 1e-9);
  // A Blackman window of length L has its -6 dB point near 1.8 / L... between 1/L and 3/L in any case.
  EXPECT_GE(fc, 1.0 / 240.0);
  EXPECT_LE(fc, 3.0 / 240.0);
  EXPECT_TRUE(std::isnan(filter_cutoff_hz(std::vector<double>{1.0}, 1.0, 0.5)));
}

/// The Blackman FIR's response in closed form: its taps are a0 + a1 cos(k b) + a2 cos(2 k b), b = 2 pi / (n-1),
/// k = -M..M, so sum_k w_k cos(k theta) is a sum of Dirichlet kernels D(x) = sin((M + 1/2) x) / sin(x / 2)
/// at theta, theta +- b, theta +- 2b (cos(k b) cos(k theta) = (cos(k(theta + b)) + cos(k(theta - b))) / 2).
double blackman_closed_form(std::size_t n, double dt, double f) {
  const double m = 0.5 * static_cast<double>(n - 1), b = 2.0 * std::numbers::pi / static_cast<double>(n - 1);
  const auto dirichlet = [m](double x) {
    const double s = std::sin(0.5 * x);
    return std::abs(s) < 1e-300 ? 2.0 * m + 1.0 : std::sin((m + 0.5) * x) / s;
  };
  const auto h = [&](double theta) {
    return 0.42 * dirichlet(theta) + 0.25 * (dirichlet(theta + b) + dirichlet(theta - b)) +
        0.04 * (dirichlet(theta + 2.0 * b) + dirichlet(theta - 2.0 * b));
  };
  return h(2.0 * std::numbers::pi * f * dt) / h(0.0);
}

TEST(SurveyFilter, BlackmanResponseAndCutoffMatchTheClosedForm) {
  for (const auto& [spec, dt] :
       {std::pair{"blackman:240", 0.1}, std::pair{"blackman:480", 0.1}, std::pair{"blackman:120", 1.0}}) {
    const std::vector<double> w = filter_taps(parse_survey_filter(spec), dt);
    // Its -6 dB point: bisection on the closed form (one crossing: the main lobe falls monotonically and the
    // side lobes are below -58 dB), against filter_cutoff_hz's on the taps.
    double lo = 0.0, hi = 0.5 / dt;
    for (int j = 0; j < 80; ++j) {
      const double mid = 0.5 * (lo + hi);
      (blackman_closed_form(w.size(), dt, mid) > 0.5 ? lo : hi) = mid;
    }
    const double closed = 0.5 * (lo + hi), length = static_cast<double>(w.size() - 1) * dt;
    EXPECT_NEAR(filter_cutoff_hz(w, dt, 0.5), closed, 1e-9 * closed) << spec;
    // docs/gravity.md's 1.15 / L: the continuous window's -6 dB point, 1.1494 / L (the closed form as n grows);
    // at n >= 121 taps the discrete one is within 1e-6 of it.
    EXPECT_NEAR(closed * length, 1.1494, 1e-4) << spec;
    // The zero-phase filter applied to a sinusoid multiplies it by the closed-form response.
    for (double f : {0.3 * closed, closed, 2.0 * closed}) {
      std::vector<double> x(3 * w.size());
      for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::cos(2.0 * std::numbers::pi * f * dt * i);
      const FilteredSeries y = filter_zero_phase(w, x);
      const std::size_t i = x.size() / 2;
      EXPECT_NEAR(y.value[i], blackman_closed_form(w.size(), dt, f) * x[i], 1e-12) << spec << " at " << f;
    }
  }
}

TEST(SurveyFilter, CutoffInSeriesWithATabulatedResponseIsThatOfTheConvolution) {
  // Two filters in series: |H_a H_b| is the response of the convolved taps (both symmetric, real H), so the
  // cutoff of a with b's |H| tabulated equals the cutoff of a * b, up to the table's linear interpolation
  // (error ~ df^2 max|H''| / 8, below 1e-7 of |H| on 20001 points).
  const double dt = 1.0;
  const std::vector<double> a = filter_taps(parse_survey_filter("blackman:240"), dt);
  const std::vector<double> b = filter_taps(parse_survey_filter("blackman:100"), dt);
  std::vector<double> ab(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) ab[i + j] += a[i] * b[j];
  std::vector<double> f, mag;
  for (int k = 0; k <= 20000; ++k) {
    f.push_back(0.5 / dt * k / 20000.0);
    double im = 0.0;
    mag.push_back(std::abs(response(b, dt, f.back(), im)));
  }
  const double series = filter_cutoff_hz(a, dt, 0.5, f, mag), direct = filter_cutoff_hz(ab, dt, 0.5);
  EXPECT_NEAR(series, direct, 1e-6 * direct);
  EXPECT_LT(series, filter_cutoff_hz(a, dt, 0.5));  // the estimator narrows the pass band
  // A flat response leaves the filter's own cutoff.
  const std::vector<double> flat_f{0.001, 0.5}, flat_m{1.0, 1.0};
  EXPECT_DOUBLE_EQ(filter_cutoff_hz(a, dt, 0.5, flat_f, flat_m), filter_cutoff_hz(a, dt, 0.5));
  const std::vector<double> back{0.5, 0.001};
  EXPECT_THROW((void)filter_cutoff_hz(a, dt, 0.5, back, flat_m), std::invalid_argument);
}

TEST(SurveyFilter, CausalFormIsTheZeroPhaseOutputDelayedByHalfTheLength) {
  const std::vector<double> w = filter_taps(parse_survey_filter("gaussian:30"), 1.0);
  CausalFir fir(w);
  EXPECT_EQ(fir.delay_samples(), (w.size() - 1) / 2);
  std::vector<double> x(200);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.05 * i) + 0.01 * i;
  const FilteredSeries zero = filter_zero_phase(w, x);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double y = fir.push(x[i]);
    if (i + 1 < w.size()) {
      EXPECT_TRUE(std::isnan(y));
    } else {
      EXPECT_NEAR(y, zero.value[i - fir.delay_samples()], 1e-12);
    }
  }
}

TEST(SurveyFilter, GapsAreLeftOutAndFlagged) {
  const std::vector<double> w = filter_taps(parse_survey_filter("blackman:10"), 1.0);
  std::vector<double> x(50, 2.0);
  x[25] = std::nan("");
  const FilteredSeries y = filter_zero_phase(w, x);
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_NEAR(y.value[i], 2.0, 1e-14);
    const bool near_gap = i >= 21 && i <= 29, near_edge = i < 4 || i > 45;
    EXPECT_EQ(y.complete[i] != 0, !near_gap && !near_edge) << i;
  }
}

TEST(SurveyFilter, ParseErrorsNameTheFlag) {
  for (const char* bad :
       {"blackman", "blackman:", "blackman:-3", "boxcar:10", "gaussian:abc", "blackman:inf"}) {
    try {
      parse_survey_filter(bad);
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--filter"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(to_string(parse_survey_filter("gaussian:120")), "gaussian:120");
}

}  // namespace
}  // namespace accelid
