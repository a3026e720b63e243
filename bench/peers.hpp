// bench/peers.hpp: the Kalman peers of the performance table, each wrapped to "one sample in, alpha_P out"
// on the same KalmanProblem (bench/kalman_problem.hpp): cv::KalmanFilter (when OpenCV is found, i.e.
// ACCELID_HAVE_OPENCV is defined) and the generic EKF of bench/generic_ekf_peer.hpp. Benchmark-only code.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>

#include "generic_ekf_peer.hpp"
#include "kalman_problem.hpp"

#ifdef ACCELID_HAVE_OPENCV
#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>
#endif

namespace accelid::bench {

/// The generic EKF (virtual models, dense products, short-form covariance update) on the problem.
class GenericEkfPeer {
 public:
  explicit GenericEkfPeer(const KalmanProblem& problem)
      : problem_(problem), system_(problem.phi, problem.q), measurement_(problem.c, problem.r) {
    reset();
  }
  /// Back to the problem's start (the state after the first sample).
  void reset() { filter_.init(problem_.x0, problem_.p0); }
  /// One predict + update; returns the estimate of R (alpha_P).
  double step(double alpha) {
    filter_.predict(system_, generic_ekf::LinearSystem::Control::Zero());
    return filter_.update(measurement_, generic_ekf::LinearMeasurement::Measurement(alpha))(2);
  }

 private:
  KalmanProblem problem_;
  generic_ekf::LinearSystem system_;
  generic_ekf::LinearMeasurement measurement_;
  generic_ekf::ExtendedKalmanFilter<double, 3> filter_;
};

#ifdef ACCELID_HAVE_OPENCV
/// cv::KalmanFilter in double precision, predict() + correct() per sample, as its documentation shows.
class OpenCvKalmanPeer {
 public:
  explicit OpenCvKalmanPeer(const KalmanProblem& problem)
      : problem_(problem), filter_(3, 1, 0, CV_64F), z_(1, 1, CV_64F) {
    for (int i = 0; i < 3; ++i) {
      filter_.measurementMatrix.at<double>(0, i) = problem.c(i);
      for (int j = 0; j < 3; ++j) {
        filter_.transitionMatrix.at<double>(i, j) = problem.phi(i, j);
        filter_.processNoiseCov.at<double>(i, j) = problem.q(i, j);
      }
    }
    filter_.measurementNoiseCov.at<double>(0, 0) = problem.r;
    reset();
  }
  /// Back to the problem's start (the state after the first sample).
  void reset() {
    for (int i = 0; i < 3; ++i) {
      filter_.statePost.at<double>(i) = problem_.x0(i);
      for (int j = 0; j < 3; ++j) filter_.errorCovPost.at<double>(i, j) = problem_.p0(i, j);
    }
  }
  double step(double alpha) {
    filter_.predict();
    z_.at<double>(0) = alpha;
    return filter_.correct(z_).at<double>(2);
  }

 private:
  KalmanProblem problem_;
  cv::KalmanFilter filter_;
  cv::Mat z_;
};
#endif

/// Runs `peer` and our filter (bench::kalman_options(kOde)) side by side over one pass of input[1..] (input[0]
/// made the peer's start, ode_kalman_problem) and returns the largest |alpha_P difference|: the proof that the
/// peer solves the same problem. The peer is reset afterwards.
template <typename Peer>
double max_alpha_p_difference(Peer& peer, std::span<const double> input) {
  KalmanFilter ours(OscillatorParameters{}, kalman_options(StateModel::kOde));
  (void)ours.step(input[0]);
  double worst = 0.0;
  for (std::size_t i = 1; i < input.size(); ++i) {
    const double theirs = peer.step(input[i]);
    worst = std::max(worst, std::abs(theirs - ours.step(input[i]).alpha_p));
  }
  peer.reset();
  return worst;
}

/// The timed loop of a peer: pass after pass over input[1..], restarted at each pass as our filter is.
template <typename Peer>
void run_peer(benchmark::State& state, Peer& peer, std::span<const double> input) {
  std::size_t i = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(peer.step(input[i]));
    if (++i == input.size()) {
      i = 1;
      peer.reset();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

}  // namespace accelid::bench
