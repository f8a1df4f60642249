#include "online/kalman_filter.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/axis_dynamics.h"

namespace cms {
namespace {

bool AllFinite(const Eigen::Ref<const Eigen::VectorXd>& v) { return v.allFinite(); }

}  // namespace

bool KalmanOptions::IsValid(std::string* why) const {
  const auto fail = [&](const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
  };
  if (!AllFinite(process_noise_q) || (process_noise_q.array() < 0.0).any()) {
    return fail("process_noise_q must be finite and >= 0");
  }
  if (!AllFinite(process_noise_v) || (process_noise_v.array() < 0.0).any()) {
    return fail("process_noise_v must be finite and >= 0");
  }
  if (!AllFinite(measurement_noise_q) || (measurement_noise_q.array() <= 0.0).any()) {
    return fail("measurement_noise_q must be finite and > 0");
  }
  if (!AllFinite(measurement_noise_v) || (measurement_noise_v.array() <= 0.0).any()) {
    return fail("measurement_noise_v must be finite and > 0");
  }
  if (!(std::isfinite(initial_std_q) && initial_std_q > 0.0)) {
    return fail("initial_std_q must be finite and > 0");
  }
  if (!(std::isfinite(initial_std_v) && initial_std_v > 0.0)) {
    return fail("initial_std_v must be finite and > 0");
  }
  return true;
}

void ApplyKalmanConfig(ConfigFile& config, KalmanOptions* options) {
  // Takes `key` into `out` (if present) and checks every value against `lower` (inclusive or not).
  const auto take = [&](const std::string& key, auto* out, bool zero_allowed) {
    if (!config.Has(key)) return;
    const std::vector<double> values = config.Take(key, static_cast<int>(out->size()));
    for (size_t i = 0; i < values.size(); ++i) {
      if (values[i] < 0.0 || (!zero_allowed && values[i] == 0.0)) {
        throw ConfigError(config.Where(key) + ": key '" + key + "' must be " +
                          (zero_allowed ? ">= 0" : "> 0") + " (a standard deviation)");
      }
      (*out)(static_cast<Eigen::Index>(i)) = values[i];
    }
  };
  take("kalman.process_noise_q", &options->process_noise_q, true);
  take("kalman.process_noise_v", &options->process_noise_v, true);
  take("kalman.measurement_noise_q", &options->measurement_noise_q, false);
  take("kalman.measurement_noise_v", &options->measurement_noise_v, false);
  Eigen::Matrix<double, 1, 1> scalar;
  scalar(0) = options->initial_std_q;
  take("kalman.initial_std_q", &scalar, false);
  options->initial_std_q = scalar(0);
  scalar(0) = options->initial_std_v;
  take("kalman.initial_std_v", &scalar, false);
  options->initial_std_v = scalar(0);
}

AxisKalmanFilter::AxisKalmanFilter(const CmsParameters& params, const KalmanOptions& options)
    : options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("KalmanOptions: " + why);
  const double ts = params.sample_time;
  if (!(std::isfinite(ts) && ts > 0.0)) {
    throw std::invalid_argument("AxisKalmanFilter: sample_time must be positive");
  }
  A_ = StageTransitionA(ts, 1);  // eq. (5), m = 1
  B_ = StageTransitionB(ts, 1);
  Q_.setZero();
  Q_.diagonal().head<kNumAxes>() = options.process_noise_q.array().square().matrix();
  Q_.diagonal().tail<kNumAxes>() = options.process_noise_v.array().square().matrix();
  H_.setZero();
  H_.leftCols<kNumAxes>().topRows<kNumAxes>().setIdentity();
  H_(kNumAxes, kNumAxes + 0) = 1.0;      // v_0
  H_(kNumAxes + 1, kNumAxes + 7) = 1.0;  // v_7
  R_.setZero();
  R_.diagonal().head<kNumAxes>() = options.measurement_noise_q.array().square().matrix();
  R_.diagonal().tail<2>() = options.measurement_noise_v.array().square().matrix();
  Reset(VecX::Zero());
}

void AxisKalmanFilter::Reset(const VecX& x0) {
  x_ = x0;
  P_.setZero();
  P_.diagonal().head<kNumAxes>().setConstant(options_.initial_std_q * options_.initial_std_q);
  P_.diagonal().tail<kNumAxes>().setConstant(options_.initial_std_v * options_.initial_std_v);
  innovation_.setZero();
}

void AxisKalmanFilter::Predict(const VecU& u) {
  // eq. (5): x+ = A x + B u. Fixed-size temporaries live on the stack.
  const VecX x_next = A_ * x_ + B_ * u;
  x_ = x_next;
  const Covariance P_next = A_ * P_ * A_.transpose() + Q_;
  P_ = P_next;
}

void AxisKalmanFilter::Update(const VecAxes& q_measured, const Eigen::Vector2d& v_measured_axes_0_7) {
  MeasurementVector z;
  z.head<kNumAxes>() = q_measured;
  z.tail<2>() = v_measured_axes_0_7;
  innovation_ = z - H_ * x_;
  // S = H P H^T + R (SPD since R is), K = P H^T S^-1 = (S^-1 H P)^T with P symmetric.
  const MeasurementCovariance S = H_ * P_ * H_.transpose() + R_;
  const Eigen::LLT<MeasurementCovariance> llt(S);
  const Eigen::Matrix<double, kNumKalmanMeasurements, kNx> HP = H_ * P_;
  const Eigen::Matrix<double, kNx, kNumKalmanMeasurements> K = llt.solve(HP).transpose();
  x_ += K * innovation_;
  // Joseph form: symmetric PD for any gain, robust to round-off.
  const Covariance I_KH = Covariance::Identity() - K * H_;
  const Covariance P_next = I_KH * P_ * I_KH.transpose() + K * R_ * K.transpose();
  P_ = 0.5 * (P_next + P_next.transpose());
}

}  // namespace cms
