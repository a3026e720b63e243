// Simulate the default scenario, follow alpha_P with the paper's Kalman filter, compare with the truth.
#include <cmath>
#include <cstdio>

#include "accelid/estimate/kalman/kalman_filter.hpp"
#include "accelid/simulate/simulator.hpp"

int main() {
  const accelid::Scenario scenario = accelid::default_scenario();  // w0 0.1 rad/s, xi 0.005 1/s, 1" noise
  const accelid::SimulatedRecord record = accelid::simulate(scenario, /*seed=*/1);
  accelid::KalmanFilter filter(scenario.assumed_parameters(), {.sigma = scenario.sigma});
  accelid::Estimate est;
  for (double alpha : record.alpha) est = filter.step(alpha);  // one sample at a time, no allocation
  const double error = est.alpha_p - record.alpha_p_true.back();
  std::printf("alpha_P = %.4f\" +- %.4f\" (truth %.4f\", error %.2f std, status %s)\n", est.alpha_p,
              est.alpha_p_std, record.alpha_p_true.back(), error / est.alpha_p_std,
              accelid::to_string(est.status).data());
  return est.status == accelid::Status::kOk && std::abs(error) < 5.0 * est.alpha_p_std ? 0 : 1;
}
