// bench/generic_ekf_peer.hpp: the benchmark's stand-in for a generic header-only EKF library in the style of
// mherb/kalman (not in Debian, so not a dependency; this is written from the textbook equations, not copied).
//
// What makes it "generic", and what it costs: the filter knows nothing about the problem. The user derives a
// system model and a measurement model with virtual f(x, u), h(x) and update_jacobians(), and the filter runs
// the textbook EKF on whatever they return, every step:
//     predict:  F, W = Jacobians at x;   x = f(x, u);   P = F P F^T + W Q W^T
//     update:   H, V = Jacobians at x;   S = H P H^T + V R V^T;   K = P H^T S^-1 (a Cholesky solve)
//               x = x + K (z - h(x));    P = P - K H P
// Dense fixed-size products throughout, the Jacobians re-evaluated per step (a linear model returns constants),
// no structure exploited (C = [1 0 0] would make S a copy of P(0,0)), the short form of the covariance update.
// accelid's KalmanFilter does the same arithmetic for this problem specialised: C = [1 0 0] in its internal
// coordinates, symmetric P, the Joseph form, and it also computes the amplitudes, std and NIS gate.
//
// Benchmark-only code: not part of the library.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace accelid::bench::generic_ekf {

template <typename T, int N>
using Vector = Eigen::Matrix<T, N, 1>;
template <typename T, int Rows, int Cols>
using Matrix = Eigen::Matrix<T, Rows, Cols>;

/// x_{n+1} = f(x_n, u_n) + W w_n, w ~ N(0, Q). F and W are the Jacobians df/dx, df/dw at the current x.
template <typename T, int StateSize, int ControlSize>
class SystemModel {
 public:
  using State = Vector<T, StateSize>;
  using Control = Vector<T, ControlSize>;
  virtual ~SystemModel() = default;
  virtual State f(const State& x, const Control& u) const = 0;
  virtual void update_jacobians(const State& x, const Control& u) = 0;

  Matrix<T, StateSize, StateSize> F = Matrix<T, StateSize, StateSize>::Identity();
  Matrix<T, StateSize, StateSize> W = Matrix<T, StateSize, StateSize>::Identity();
  Matrix<T, StateSize, StateSize> Q = Matrix<T, StateSize, StateSize>::Zero();
};

/// z_n = h(x_n) + V v_n, v ~ N(0, R). H and V are the Jacobians dh/dx, dh/dv at the current x.
template <typename T, int StateSize, int MeasurementSize>
class MeasurementModel {
 public:
  using State = Vector<T, StateSize>;
  using Measurement = Vector<T, MeasurementSize>;
  virtual ~MeasurementModel() = default;
  virtual Measurement h(const State& x) const = 0;
  virtual void update_jacobians(const State& x) = 0;

  Matrix<T, MeasurementSize, StateSize> H = Matrix<T, MeasurementSize, StateSize>::Zero();
  Matrix<T, MeasurementSize, MeasurementSize> V = Matrix<T, MeasurementSize, MeasurementSize>::Identity();
  Matrix<T, MeasurementSize, MeasurementSize> R = Matrix<T, MeasurementSize, MeasurementSize>::Identity();
};

template <typename T, int StateSize>
class ExtendedKalmanFilter {
 public:
  using State = Vector<T, StateSize>;
  using Covariance = Matrix<T, StateSize, StateSize>;

  void init(const State& x, const Covariance& p) {
    x_ = x;
    p_ = p;
  }

  template <int ControlSize>
  const State& predict(SystemModel<T, StateSize, ControlSize>& system,
                       const typename SystemModel<T, StateSize, ControlSize>::Control& u) {
    system.update_jacobians(x_, u);
    x_ = system.f(x_, u);
    p_ = system.F * p_ * system.F.transpose() + system.W * system.Q * system.W.transpose();
    return x_;
  }

  template <int MeasurementSize>
  const State& update(MeasurementModel<T, StateSize, MeasurementSize>& measurement,
                      const typename MeasurementModel<T, StateSize, MeasurementSize>::Measurement& z) {
    using Innovation = Matrix<T, MeasurementSize, MeasurementSize>;
    measurement.update_jacobians(x_);
    const Innovation s = measurement.H * p_ * measurement.H.transpose() +
        measurement.V * measurement.R * measurement.V.transpose();
    // K = P H^T S^-1, i.e. K^T = S^-1 H P (S and P symmetric): a Cholesky solve, no inverse.
    const Matrix<T, StateSize, MeasurementSize> k = s.llt().solve(measurement.H * p_).transpose();
    x_ += k * (z - measurement.h(x_));
    p_ -= k * measurement.H * p_;
    return x_;
  }

  const State& state() const { return x_; }
  const Covariance& covariance() const { return p_; }

 private:
  State x_ = State::Zero();
  Covariance p_ = Covariance::Identity();
};

// ---- the benchmark's problem written as a user of such a library would write it ----------------------

/// A linear system f(x) = Phi x with additive noise Q (no control input).
class LinearSystem : public SystemModel<double, 3, 1> {
 public:
  LinearSystem(const Eigen::Matrix3d& phi, const Eigen::Matrix3d& q) : phi_(phi) { Q = q; }
  State f(const State& x, const Control&) const override { return phi_ * x; }
  void update_jacobians(const State&, const Control&) override { F = phi_; }

 private:
  Eigen::Matrix3d phi_;
};

/// A linear scalar measurement h(x) = c x with noise variance r.
class LinearMeasurement : public MeasurementModel<double, 3, 1> {
 public:
  LinearMeasurement(const Eigen::RowVector3d& c, double r) : c_(c) { R(0, 0) = r; }
  Measurement h(const State& x) const override { return Measurement(c_.dot(x)); }
  void update_jacobians(const State&) override { H = c_; }

 private:
  Eigen::RowVector3d c_;
};

}  // namespace accelid::bench::generic_ekf
