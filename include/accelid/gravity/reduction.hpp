// accelid/gravity/reduction.hpp: from the element's specific force along a survey line to gravity and its
// free-air anomaly (docs/gravity.md has the conventions and every formula).
//
// Inputs: the estimate's times t_i, its `accel` f_i (the specific force along the sensitive axis, up, m/s2:
// a meter at rest reads +g), its accel_std and whether its row is ok; a navigation track (t, lat, lon, h and
// optionally v_north, v_east). Per estimate row:
//   time       the estimate's row at t is the specific force at t - D (D: the estimator's delay, its time
//              reference: an LSQ's alpha_P refers to its window's centroid t_ref = t - D); the row is reduced
//              at t - D, so that the anomaly lines up with the track without a hand-given lag;
//   nav        the track is differentiated on its own time base (differentiator.hpp: h'', and v_N = (M+h) phi',
//              v_E = (N+h) cos(phi) lambda' when the velocities are not given), then interpolated linearly to
//              t_i - D + lag (the lag is added to the estimate's time stamps to give the navigation's: a track
//              whose clock runs 2 s ahead has lag 2); only the part of the track the differentiator fits
//              centred counts (from its (m+1)-th sample to its (m+1)-th last);
//   raw        g_i = f_i - h''_i + E_i + T_i   (E: eotvos.hpp; T: the tide, tide.hpp, or 0)
//   gravity    F[g]_i                         (F: the survey filter, zero-phase, survey_filter.hpp)
//   anomaly    F[g - gamma0 + FA]_i           (gamma0, FA: normal_gravity.hpp)
//   anomaly_std  sqrt(sum_k w_k^2 accel_std_{i+k}^2): the estimate's own uncertainty through the filter,
//              taken as uncorrelated from row to row (navigation errors are not included).
// Only rows that are ok and inside the track enter the filter. Status per row: the estimate's own when not ok;
// `no_nav` outside the track; `edge` where the filter window was not complete; else `ok`.
// The lag can be found from the data (estimate_nav_lag): the lag that maximises the correlation of f with h''
// (both contain the platform's vertical acceleration), as DGP's time synchronisation does.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "accelid/gravity/differentiator.hpp"
#include "accelid/gravity/survey_filter.hpp"
#include "accelid/gravity/tide.hpp"

namespace accelid {

struct NavTrack {
  std::vector<double> t, lat, lon, h;  ///< s, degrees (geodetic, east longitude), m (ellipsoidal)
  std::vector<double> v_north, v_east;  ///< m/s; empty: differentiated from lat, lon
  /// Throws std::invalid_argument naming the problem and the sample index: sizes, fewer samples than the
  /// differentiator needs, time not strictly increasing, NaN, |lat| > 90.
  void validate(const DifferentiatorOptions& diff) const;
};

/// The track's derivatives on its own time base.
struct NavKinematics {
  std::vector<double> v_north, v_east, vert_accel;  ///< m/s, m/s, m/s2 (h'')
  std::vector<double> lon_unwrapped;  ///< degrees, continuous across +-180
  std::size_t first_centred = 0, last_centred = 0;  ///< the samples differentiated by a centred fit
};
NavKinematics nav_kinematics(const NavTrack& nav, const DifferentiatorOptions& diff = {});

struct GravityOptions {
  SurveyFilter filter{};
  DifferentiatorOptions differentiator{};
  TideModel tide = TideModel::kNone;
  double t0_unix = 0.0;  ///< UTC (Unix seconds) of t = 0, for the tide
  double nav_lag = 0.0;  ///< s: the navigation is read at t - estimator_delay + nav_lag
  /// s, finite: the estimate's row at t is the specific force at t - estimator_delay (t - t_ref for an LSQ
  /// estimate; an estimator's step delay from `accelid response` otherwise). The navigation and the tide are
  /// read there, and GravityResult::time holds it.
  double estimator_delay = 0.0;
  void validate() const;
};

/// The lag (s) in [-max_lag, max_lag] maximising the correlation of `accel` (ok rows) with h'' of the track
/// interpolated at t + lag, on a grid of the estimate's median step refined by a parabola through the peak.
/// Throws std::invalid_argument when the track and the estimate do not overlap at any lag of the range.
double estimate_nav_lag(const NavTrack& nav, const NavKinematics& kin, std::span<const double> t,
                        std::span<const double> accel, std::span<const char> ok, double max_lag);

enum class GravityStatus : std::uint8_t { kOk, kEstimate, kNoNav, kEdge };

struct GravityResult {
  // One entry per estimate row; SI units (m/s2), degrees, metres. `time`: t - estimator_delay.
  std::vector<double> time, lat, lon, h, accel, vert_accel, eotvos, normal_gravity, free_air, tide, gravity,
      anomaly, anomaly_std;
  std::vector<GravityStatus> status;
  double dt = 0.0;  ///< the estimate's median step, s
  double median_speed = 0.0;  ///< m/s, over the rows inside the track
  double filter_length = 0.0;  ///< s (0 for none)
  double half_wavelength = 0.0;  ///< m: filter_length x median_speed / 2
  double cutoff_hz = 0.0;  ///< the filter's -6 dB frequency (NaN for none)
  std::size_t taps = 1;
};

/// The reduction above. `accel`, `accel_std` in m/s2 (accel_std may be empty); `ok` per row. `t` strictly
/// increasing (at least 2 rows). Throws std::invalid_argument on bad sizes or options.
GravityResult reduce_gravity(std::span<const double> t, std::span<const double> accel,
                             std::span<const double> accel_std, std::span<const char> ok, const NavTrack& nav,
                             const GravityOptions& options);

/// The median horizontal speed (m/s) over the samples the differentiator fits centred: the speed that turns
/// a filter length into a half-wavelength resolution before any estimate is read.
double track_median_speed(const NavKinematics& kin);

/// The Blackman filter whose half-wavelength resolution at `speed` (m/s) is `resolution_m`:
/// length = 2 resolution / speed, to 1 ms (the survey convention, filter length x speed / 2).
SurveyFilter filter_for_resolution(double resolution_m, double speed);

/// One row of the reduction (GravityResult's columns at one estimate row), for streaming.
struct GravityRow {
  std::size_t index = 0;  ///< the estimate row, from 0
  double time = 0.0;  ///< t - estimator_delay, s
  double lat = 0.0, lon = 0.0, h = 0.0, accel = 0.0, vert_accel = 0.0, eotvos = 0.0, normal_gravity = 0.0,
         free_air = 0.0, tide = 0.0, gravity = 0.0, anomaly = 0.0, anomaly_std = 0.0;
  GravityStatus status = GravityStatus::kOk;
};

/// The reduction of live data (`accelid gravity --follow`): push() one estimate row at a time; a row is
/// returned once the filter's window after it is complete, i.e. (n-1)/2 rows = delay() seconds after it was
/// pushed (the zero-phase filter run causally: each output depends only on rows pushed before it). At the
/// end, finish() returns the rows still waiting, their windows cut at the end (`edge`). Row for row the
/// values equal reduce_gravity()'s on the same rows when the step is `dt` throughout (the file's median).
/// The taps are fixed at construction from `dt` (the input's step); the navigation is read whole (it has to
/// cover the rows pushed). No allocation per row after construction.
class GravityFollower {
 public:
  /// Throws std::invalid_argument on bad options, a bad track or dt <= 0.
  GravityFollower(const NavTrack& nav, const GravityOptions& options, double dt);
  /// t strictly increasing (std::invalid_argument otherwise, naming the row); accel, accel_std in m/s2
  /// (accel_std NaN when unknown).
  std::optional<GravityRow> push(double t, double accel, double accel_std, bool ok);
  std::vector<GravityRow> finish();
  double delay() const noexcept { return static_cast<double>(half_) * dt_; }  ///< s
  std::size_t taps() const noexcept { return taps_.size(); }
  double cutoff_hz() const noexcept { return cutoff_hz_; }  ///< the filter's -6 dB frequency (NaN: none)
  double median_speed() const noexcept { return median_speed_; }  ///< the track's (track_median_speed)
  double filter_length() const noexcept { return static_cast<double>(taps_.size() - 1) * dt_; }  ///< s

 private:
  struct Pending {
    GravityRow row;
    double raw, reduced, variance;
  };
  GravityRow emit(std::size_t e) const;

  NavTrack nav_;
  NavKinematics kin_;
  GravityOptions options_;
  double dt_;
  std::vector<double> taps_, squared_;
  double sum_squared_ = 0.0;
  std::size_t half_ = 0;
  std::vector<Pending> ring_;  // the last n rows, row k at k % n
  std::size_t count_ = 0;  // rows pushed
  double last_t_ = 0.0;
  std::size_t nav_j_ = 0;  // the interpolator's place
  double cutoff_hz_ = 0.0, median_speed_ = 0.0;
};

}  // namespace accelid
