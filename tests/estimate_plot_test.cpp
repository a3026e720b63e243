// tests/estimate_plot_test.cpp: what `accelid plot` hands to gnuplot (evaluate/estimate_plot.hpp): the min/max
// decimation keeps every bucket's extremes (spikes stay visible), the status intervals cover every row of
// their status and nothing else, and the estimate readers name what is wrong.
#include "accelid/evaluate/estimate_plot.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "accelid/io/binary_signal.hpp"
#include "accelid/io/csv_reader.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

std::size_t bucket(double x, double x0, double x1, std::size_t n) {
  const double b = std::floor((x - x0) * static_cast<double>(n) / (x1 - x0));
  return b <= 0.0 ? 0 : std::min(n - 1, static_cast<std::size_t>(b));
}

TEST(EstimatePlot, MinMaxDecimationKeepsEachBucketsExtremesInTimeOrder) {
  const std::uint64_t seed = test::test_seed(11);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_int_distribution<std::size_t> where(0, 99'999);
  const std::size_t n = 100'000, buckets = 700;
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = 0.1 * static_cast<double>(i);
    y[i] = 30.0 * std::sin(0.01 * static_cast<double>(i)) + noise(rng);
  }
  std::vector<std::size_t> spikes;
  for (int k = 0; k < 25; ++k) {  // one-sample spikes of either sign, far outside the signal
    std::size_t at = where(rng);
    while (at >= 40'000 && at < 40'500) at = where(rng);  // not inside the gap below
    spikes.push_back(at);
    y[spikes.back()] = (k % 2 ? 1.0 : -1.0) * 1e4 * (1.0 + k);
  }
  for (std::size_t i = 40'000; i < 40'500; ++i) y[i] = kNan;  // a gap of 500 rows, wider than a bucket
  const double x0 = x.front(), x1 = x.back();
  const DecimatedSeries d = decimate_min_max(x, y, x0, x1, buckets);
  ASSERT_EQ(d.x.size(), d.y.size());
  EXPECT_LE(d.x.size(), 2 * buckets) << "seed " << seed;

  // The reference: per bucket, the min and max of the finite values, computed here independently.
  std::vector<double> lo(buckets, INFINITY), hi(buckets, -INFINITY);
  std::vector<bool> has_rows(buckets, false);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b = bucket(x[i], x0, x1, buckets);
    has_rows[b] = true;
    if (!std::isfinite(y[i])) continue;
    lo[b] = std::min(lo[b], y[i]);
    hi[b] = std::max(hi[b], y[i]);
  }
  std::vector<double> got_lo(buckets, INFINITY), got_hi(buckets, -INFINITY);
  std::vector<bool> got_nan(buckets, false);
  for (std::size_t k = 0; k < d.x.size(); ++k) {
    if (k > 0) EXPECT_LE(d.x[k - 1], d.x[k]) << "points out of time order at " << k;
    // Every point is an input sample (same x, same y).
    const auto i = static_cast<std::size_t>(std::lround(d.x[k] / 0.1));
    ASSERT_LT(i, n);
    const std::size_t b = bucket(d.x[k], x0, x1, buckets);
    if (std::isnan(d.y[k])) {
      got_nan[b] = true;
      continue;
    }
    EXPECT_EQ(d.y[k], y[i]) << "point " << k << " is not the sample at x = " << d.x[k];
    got_lo[b] = std::min(got_lo[b], d.y[k]);
    got_hi[b] = std::max(got_hi[b], d.y[k]);
  }
  std::size_t nan_buckets = 0;
  for (std::size_t b = 0; b < buckets; ++b) {
    if (!has_rows[b]) continue;
    if (std::isfinite(lo[b])) {
      EXPECT_EQ(got_lo[b], lo[b]) << "bucket " << b;
      EXPECT_EQ(got_hi[b], hi[b]) << "bucket " << b;
    } else {
      EXPECT_TRUE(got_nan[b]) << "bucket " << b << " has only NaN rows: it must break the line";
      ++nan_buckets;
    }
  }
  EXPECT_GE(nan_buckets, 1u);  // 500 NaN rows span 3.5 buckets of 142.9 rows
  for (const std::size_t s : spikes) {
    EXPECT_NE(std::find(d.y.begin(), d.y.end(), y[s]), d.y.end()) << "spike at row " << s << " was dropped";
  }
}

TEST(EstimatePlot, ShortSeriesAreNotDecimated) {
  const std::vector<double> x{0, 1, 2, 3, 4}, y{1, kNan, 3, -7, 5};
  const DecimatedSeries d = decimate_min_max(x, y, 0.0, 4.0, 3);
  EXPECT_EQ(d.x, x);
  ASSERT_EQ(d.y.size(), y.size());
  EXPECT_TRUE(std::isnan(d.y[1]));
  EXPECT_EQ(d.y[3], -7.0);
}

TEST(EstimatePlot, BandDecimationEnclosesEveryRowOfItsBucket) {
  const std::size_t n = 50'000, buckets = 400;
  std::vector<double> x(n), lo(n), hi(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = static_cast<double>(i);
    const double centre = std::sin(0.002 * x[i]), half = 0.1 + (i == 31'337 ? 50.0 : 0.0);
    lo[i] = centre - half;
    hi[i] = centre + half;
  }
  const DecimatedBand d = decimate_band(x, lo, hi, 0.0, x.back(), buckets);
  ASSERT_EQ(d.x.size(), buckets);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b = bucket(x[i], 0.0, x.back(), buckets);
    EXPECT_LE(d.lo[b], lo[i]);
    EXPECT_GE(d.hi[b], hi[i]);
  }
  EXPECT_EQ(*std::max_element(d.hi.begin(), d.hi.end()), hi[31'337]);  // the one wide row shows
}

TEST(EstimatePlot, StatusIntervalsCoverEveryRowOfTheirStatusOnly) {
  const std::uint64_t seed = test::test_seed(5);
  ACCELID_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::discrete_distribution<int> pick({90, 2, 3, 3, 0.5, 0.5, 1});
  const std::size_t n = 8'000;
  std::vector<double> t(n), codes(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = 0.1 * static_cast<double>(i);
    codes[i] = pick(rng);
  }
  const double merge = 1.0;  // ten rows
  const auto intervals = status_intervals(t, codes, merge);
  for (std::size_t i = 0; i < n; ++i) {
    const auto covering = std::count_if(intervals.begin(), intervals.end(), [&](const StatusInterval& s) {
      return s.code == static_cast<int>(codes[i]) && s.begin <= t[i] && t[i] <= s.end;
    });
    ASSERT_EQ(covering, 1) << "row " << i << " (status " << codes[i] << ", seed " << seed << ")";
  }
  for (std::size_t k = 0; k < intervals.size(); ++k) {
    const auto& s = intervals[k];
    // The ends are rows of that status; intervals of one lane are more than `merge` apart.
    const auto first = static_cast<std::size_t>(std::lround(s.begin / 0.1)),
               last = static_cast<std::size_t>(std::lround(s.end / 0.1));
    EXPECT_EQ(codes[first], s.code);
    EXPECT_EQ(codes[last], s.code);
    if (k > 0 && intervals[k - 1].code == s.code) EXPECT_GT(s.begin - intervals[k - 1].end, merge);
    if (k > 0) EXPECT_LE(intervals[k - 1].code, s.code);
  }
}

TEST(EstimatePlot, OptionalPanelsFollowTheColumnsPresent) {
  // An adaptive estimate with the acceleration columns: omega0, xi and accel panels with +-2 std bands.
  std::istringstream in(
      "t,alpha_p,alpha_p_std,omega0,omega0_std,xi,xi_std,accel,accel_std,status\n"
      "0,1,0.5,0.1,0.01,0.005,0.001,9.8,0.2,ok\n0.1,2,0.5,0.11,0.01,0.006,0.001,9.9,0.2,outlier\n");
  const EstimatePlotData d = estimate_plot_data(read_estimate_csv(in, "a.csv"), nullptr);
  ASSERT_TRUE(d.has_omega0 && d.has_xi && d.has_accel);
  EXPECT_EQ(d.accel.y, (std::vector<double>{9.8, 9.9}));
  EXPECT_DOUBLE_EQ(d.accel_band.lo[1], 9.9 - 0.4);
  EXPECT_DOUBLE_EQ(d.omega0_band.hi[0], 0.1 + 0.02);
  EXPECT_EQ(d.alpha_p_band.x.size(), 2u);
  const std::string script = estimate_plot_script(d, "a.png");
  for (const char* file :
       {"'plot_omega0.csv'", "'plot_xi_band.csv'", "'plot_accel.csv'", "'plot_accel_band.csv'"}) {
    EXPECT_NE(script.find(file), std::string::npos) << file;
  }
  // A Kalman estimate has none of them, and without a record no signal panel.
  std::istringstream kalman("t,alpha_p,alpha_c,alpha_s,alpha_p_std,nis,status\n0,1,2,3,0.5,1,ok\n");
  const EstimatePlotData k = estimate_plot_data(read_estimate_csv(kalman, "k.csv"), nullptr);
  EXPECT_FALSE(k.has_omega0 || k.has_xi || k.has_accel);
  const std::string kscript = estimate_plot_script(k, "k.svg");
  EXPECT_EQ(kscript.find("plot_omega0"), std::string::npos);
  EXPECT_EQ(kscript.find("plot_signal"), std::string::npos);
  EXPECT_NE(kscript.find("set terminal svg"), std::string::npos);
}

TEST(EstimatePlot, StatusWordsIncludeModelMismatch) {
  for (int c = 0; c < kStatusCodeCount; ++c) EXPECT_EQ(status_code(status_word(c)), c);
  EXPECT_EQ(status_code("model_mismatch"), 6);
  for (int c = 0; c <= static_cast<int>(Status::kNumericalFailure); ++c) {
    EXPECT_EQ(status_word(c), to_string(static_cast<Status>(c)));
  }
  EXPECT_EQ(status_code("fine"), -1);
  EXPECT_EQ(status_word(7), "");
}

TEST(EstimatePlot, CsvReaderNamesAMissingAlphaPAndAnUnknownStatus) {
  std::istringstream no_alpha_p("t,alpha_c,status\n0,1,ok\n");
  try {
    read_estimate_csv(no_alpha_p, "e.csv");
    FAIL() << "no error";
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("e.csv:1: no column named 'alpha_p'"), std::string::npos)
        << e.what();
  }
  std::istringstream bad_status("t,alpha_p,status\n0,1,ok\n0.1,2,fine\n");
  try {
    read_estimate_csv(bad_status, "e.csv");
    FAIL() << "no error";
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("e.csv:3: column 'status': 'fine'"), std::string::npos) << e.what();
  }
  std::istringstream good(
      "t,alpha_p,alpha_p_std,status\n0,1,,warmup\n0.1,2,0.5,model_mismatch\n0.2,,0.5,gap\n");
  const EstimateTable table = read_estimate_csv(good, "e.csv");
  ASSERT_EQ(table.rows(), 3u);
  EXPECT_EQ(*table.find("status"), (std::vector<double>{1, 6, 2}));
  EXPECT_TRUE(std::isnan((*table.find("alpha_p"))[2]));
  const EstimatePlotData d = estimate_plot_data(table, nullptr);
  EXPECT_EQ(d.status_counts[1], 1u);
  EXPECT_EQ(d.status_counts[6], 1u);
  EXPECT_EQ(d.status_counts[2], 1u);
}

TEST(EstimatePlot, BinaryReaderRefusesStatusValuesThatAreNoCode) {
  const std::vector<std::string> names{"t", "alpha_p", "status"};
  const auto npy = [](const std::vector<double>& values) {
    std::string bytes = npy_header(values.size() / 3, 3);
    bytes.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(double));
    return bytes;
  };
  std::istringstream good(npy({0.0, 1.0, 0.0, 0.1, 2.0, 3.0}));
  const EstimateTable table = read_estimate_binary(good, "e.npy", BinaryLayout::kNpy, names);
  EXPECT_EQ(*table.find("status"), (std::vector<double>{0, 3}));
  std::istringstream bad(npy({0.0, 1.0, 0.0, 0.1, 2.0, 101.5}));
  try {
    read_estimate_binary(bad, "e.npy", BinaryLayout::kNpy, names);
    FAIL() << "no error";
  } catch (const BinaryFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("row 2: status 101.5 is not a status code"), std::string::npos)
        << e.what();
  }
  std::istringstream four(npy({0.0, 1.0, 0.0, 0.1, 2.0, 3.0}));
  EXPECT_THROW(read_estimate_binary(four, "e.npy", BinaryLayout::kNpy, {"t", "alpha_p", "nis", "status"}),
               BinaryFormatError);
}

}  // namespace
}  // namespace accelid
