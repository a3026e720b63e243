// bench/kalman_problem.hpp: the one Kalman problem that our filter and the peers (OpenCV, the generic EKF)
// all run, taken from a KalmanFilter built with bench::kalman_options(kOde), so that no matrix is typed twice.
#pragma once

#include <span>

#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/model/parameters.hpp"
#include "accelid/types.hpp"
#include "bench_util.hpp"

namespace accelid::bench {

/// x_{n+1} = Phi x_n + w (cov Q), z_n = C x_n + v (var r); the start (x0, P0) is our filter's state after it
/// consumed the first sample, so a peer continues from exactly where ours stands.
struct KalmanProblem {
  Matrix3 phi;
  Matrix3 q;
  RowVector3 c;
  double r = 1.0;
  Vector3 x0;
  Matrix3 p0;
};

/// The ode model (state [alpha, alpha', R], C = [1 0 0]) of the default element, after `first_sample`.
inline KalmanProblem ode_kalman_problem(double first_sample) {
  KalmanFilter filter(OscillatorParameters{}, kalman_options(StateModel::kOde));
  (void)filter.step(first_sample);
  return {.phi = filter.transition(),
          .q = filter.process_noise(),
          .c = filter.measurement(),
          .r = filter.options().sigma * filter.options().sigma,
          .x0 = filter.state(),
          .p0 = filter.covariance()};
}

}  // namespace accelid::bench
