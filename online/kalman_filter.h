// State estimation for the online controller (paper Sec. III-D): a linear Kalman filter on the axis
// model (2)/(5) at the position-controller sample time t_s,
//   x+ = A x + B u,  A = [[I, t_s I], [0, I]],  B = [[t_s^2 I], [t_s I]],
// with u the average acceleration over the step (eq. 3), measuring the 8 axis positions and
// the velocities of axes 0 (linear rail) and 7 (cabin rail), the axes with velocity sensors. The
// velocities of axes 1..6 are not measured: the filter infers them from the position sequence.
//
// Fixed sizes only: Predict() and Update() never allocate (real-time path, STYLE item 3).
// See docs/estimation_and_plant.md for the noise defaults and the config keys.
#pragma once

#include <Eigen/Core>
#include <string>

#include "core/config.h"
#include "core/parameters.h"
#include "core/types.h"

namespace cms {

// Number of measurements: 8 positions and the velocities of axes 0 and 7.
constexpr int kNumKalmanMeasurements = kNumAxes + 2;

struct KalmanOptions {
  // Standard deviations of the process noise per step t_s, per axis, in axis units (m or rad, and
  // m/s or rad/s). Small: the position controller follows the increments closely, so the model (2)
  // is nearly exact. The velocity estimate enters the command directly (Delta = t_s v0 + t_s^2 u0,
  // eq. 4): a filter that trusts the 1e-3 velocity sensor more than the model passes that noise on
  // to the axes (in closed loop on the bundled recording, process_noise_v = 1e-3 made axis 7 jitter
  // and raised the mean stage cost ~100 times over 1e-5).
  VecAxes process_noise_q = VecAxes::Constant(1e-6);
  VecAxes process_noise_v = VecAxes::Constant(1e-5);
  // Standard deviations of the sensors: position encoders of all 8 axes, velocity of axes 0 and 7.
  // measurement_noise_q is a tuning, ten times the encoders' 1e-4: the MPC's output weights turn
  // estimate noise into felt motion (the closed loop on the ideal plant with 1e-4 encoder noise moves the
  // head by it), and a filter that trusts the commanded motion more removes most of that while the
  // position controller follows the increments closely (docs/estimation_and_plant.md, "Defaults").
  VecAxes measurement_noise_q = VecAxes::Constant(1e-3);
  Eigen::Vector2d measurement_noise_v = Eigen::Vector2d::Constant(1e-3);
  // Prior standard deviations around the state given to Reset(). Deliberately wide, so that the
  // first measurements dominate a poor initial guess.
  double initial_std_q = 0.1;
  double initial_std_v = 0.2;

  // False (with the reason in *why, if not null) if a value is not finite, a process noise is
  // negative, or a measurement noise or initial standard deviation is not positive.
  bool IsValid(std::string* why) const;
};

// Reads the optional keys kalman.process_noise_q (8 values), kalman.process_noise_v (8),
// kalman.measurement_noise_q (8), kalman.measurement_noise_v (2), kalman.initial_std_q,
// kalman.initial_std_v into *options. Throws ConfigError naming the key and where it was set on a
// wrong count or a bad value.
void ApplyKalmanConfig(ConfigFile& config, KalmanOptions* options);

class AxisKalmanFilter {
 public:
  using Covariance = Eigen::Matrix<double, kNx, kNx>;
  using MeasurementVector = Eigen::Matrix<double, kNumKalmanMeasurements, 1>;

  // Throws std::invalid_argument if !options.IsValid() or the sample time is not positive.
  AxisKalmanFilter(const CmsParameters& params, const KalmanOptions& options);

  // x = x0, P = diag(initial_std_q^2 I, initial_std_v^2 I).
  void Reset(const VecX& x0);
  // Time update over one t_s: x = A x + B u, P = A P A^T + Q. In the loop pass the commanded
  // acceleration u = (Delta - t_s v_est) / t_s^2 of the increment Delta sent (eq. 3 on the estimate):
  // then the prediction is q_est + Delta, Delta / t_s, i.e. eq. (2) applied to the estimate.
  void Predict(const VecU& u);
  // Measurement update with the 8 measured positions and the measured velocities of axes 0 and 7.
  // Joseph form P = (I - K H) P (I - K H)^T + K R K^T, then symmetrised, so that P stays
  // symmetric positive definite in floating point.
  void Update(const VecAxes& q_measured, const Eigen::Vector2d& v_measured_axes_0_7);

  const VecX& state() const { return x_; }
  const Covariance& covariance() const { return P_; }
  const KalmanOptions& options() const { return options_; }
  // The last innovation z - H x (before the update), for monitoring.
  const MeasurementVector& innovation() const { return innovation_; }

 private:
  using MeasurementMatrix = Eigen::Matrix<double, kNumKalmanMeasurements, kNx>;
  using MeasurementCovariance = Eigen::Matrix<double, kNumKalmanMeasurements, kNumKalmanMeasurements>;

  KalmanOptions options_;
  Covariance A_;  // eq. (5)
  Eigen::Matrix<double, kNx, kNu> B_;
  Covariance Q_;             // diag(process_noise_q^2, process_noise_v^2)
  MeasurementMatrix H_;      // selects q_0..q_7, v_0, v_7
  MeasurementCovariance R_;  // diag(measurement_noise_q^2, measurement_noise_v^2)
  VecX x_ = VecX::Zero();
  Covariance P_ = Covariance::Identity();
  MeasurementVector innovation_ = MeasurementVector::Zero();
};

}  // namespace cms
