#include "core/parameters.h"

#include <cmath>
#include <string>

#include <Eigen/LU>

#include "core/config.h"

namespace cms {
namespace {

VecAxes Axes(double a0, double a1, double a2, double a3, double a4, double a5, double a6,
             double a7) {
  VecAxes v;
  v << a0, a1, a2, a3, a4, a5, a6, a7;
  return v;
}

template <typename Derived>
void RequireFinite(const Eigen::MatrixBase<Derived>& m, const std::string& key) {
  if (!m.allFinite()) throw ConfigError("parameter '" + key + "' has a non-finite value");
}

template <typename Derived>
void RequireNonNegative(const Eigen::MatrixBase<Derived>& m, const std::string& key) {
  RequireFinite(m, key);
  for (int i = 0; i < m.size(); ++i) {
    if (m(i) < 0.0) {
      throw ConfigError("parameter '" + key + "' entry " + std::to_string(i) +
                        " is negative (" + std::to_string(m(i)) + ")");
    }
  }
}

void RequirePositive(double value, const std::string& key) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw ConfigError("parameter '" + key + "' must be positive and finite, got " +
                      std::to_string(value));
  }
}

}  // namespace

CmsParameters DefaultParameters() {
  CmsParameters p;
  const double pi = M_PI;
  // Table I: {a, d, alpha, theta_offset, theta_sign, prismatic}.
  p.dh[0] = {0.0, 0.0, -pi / 2, pi, 1.0, true};  // d = q0, theta = pi
  p.dh[1] = {0.5, 2.03, -pi / 2, 0.0, -1.0, false};    // theta = -q1
  p.dh[2] = {1.3, 0.0, 0.0, 0.0, 1.0, false};
  p.dh[3] = {0.055, 0.0, pi / 2, -pi / 2, 1.0, false};  // theta = q3 - pi/2
  p.dh[4] = {0.0, -1.025, -pi / 2, 0.0, 1.0, false};
  p.dh[5] = {0.0, 0.0, pi / 2, 0.0, 1.0, false};
  p.dh[6] = {0.0, -0.29, 0.0, 0.0, 1.0, false};
  // docs/model.md, "Frames and signs": head point and head frame in flange frame 6.
  p.head_offset = Vec3(0.50, 0.00, -1.00);
  p.head_rotation << 0, 0, 1,
                     0, 1, 0,
                     -1, 0, 0;
  p.gravity = Vec3(0.0, 9.81, 0.0);
  // Table II.
  p.limits.q_min = Axes(0.200, -20, -2.050, -0.680, -3.016, -0.770, -3.016, 1.500);
  p.limits.q_max = Axes(9.100, 20, -0.980, 1.450, 3.016, 0.770, 3.016, 1.600);
  p.limits.v_max = Axes(1.470, 1.180, 0.975, 1.180, 1.300, 1.300, 2.053, 0.010);
  p.limits.v_max_terminal = VecAxes::Constant(0.001);
  p.limits.u_max = Axes(1.078, 1.676, 1.197, 2.189, 0.564, 1.625, 1.317, 0.100);
  // Table III.
  p.w_u = VecAxes::Constant(0.2);
  p.w_q = Axes(0.120, 0, 0.200, 0.200, 0.200, 0.200, 0.200, 100);
  p.w_v = Axes(0, 0, 0, 0, 0, 0, 0, 5000);
  p.w_q_terminal = Axes(0.030, 0.030, 0.030, 0.030, 0.030, 0.030, 0.030, 100);
  p.w_v_terminal = Axes(10, 10, 10, 10, 10, 10, 10, 5000);
  p.q_neutral = Axes(5, 1.571, -1.096, 0.747, 0, 0.349, 0, 1.55);
  // docs/model.md: W_y = diag(1, 1, 1, 10, 10, 10)^2.
  p.w_y << 1, 1, 1, 10, 10, 10;
  // Table IV / docs/model.md, "Vibration model": {delay, b2, b1, b0, a1, a0}.
  p.vibration[0] = {0.096, 0.98, 19, 480, 4.1, 480};
  p.vibration[1] = {0.072, 0.51, 16, 420, 1.8, 420};
  p.vibration[2] = {0.072, 0.92, 14, 440, 3.6, 430};
  p.angular_velocity_delay = 0.072;
  return p;
}

void ValidateParameters(const CmsParameters& p) {
  RequirePositive(p.sample_time, "sample_time");
  if (p.stage_steps < 1) throw ConfigError("parameter 'stage_steps' must be >= 1");
  if (p.horizon < 1) throw ConfigError("parameter 'horizon' must be >= 1");
  if (p.fine_stages < 0 || p.fine_stages > p.horizon) {
    throw ConfigError("parameter 'fine_stages' must be in [0, horizon]");
  }
  if (p.coarse_stages < 0 || p.coarse_stages > p.horizon - p.fine_stages) {
    throw ConfigError("parameter 'coarse_stages' (" + std::to_string(p.coarse_stages) +
                      ") must be in [0, horizon - fine_stages] = [0, " + std::to_string(p.horizon - p.fine_stages) +
                      "]: a shorter horizon needs fine_stages and coarse_stages of its own (docs/online.md, "
                      "\"The stage grid\")");
  }
  if (p.coarse_stage_steps < 1) throw ConfigError("parameter 'coarse_stage_steps' must be >= 1");
  for (int i = 0; i < kNumDhAxes; ++i) {
    const DhRow& r = p.dh[i];
    if (!std::isfinite(r.a) || !std::isfinite(r.d) || !std::isfinite(r.alpha) ||
        !std::isfinite(r.theta_offset) || !std::isfinite(r.theta_sign)) {
      throw ConfigError("parameter 'dh_*' of axis " + std::to_string(i) + " is not finite");
    }
  }
  RequireFinite(p.head_offset, "head_offset");
  RequireFinite(p.head_rotation, "head_rotation");
  constexpr double kRotationTolerance = 1e-9;  // R_H6 must be orthonormal, det +1
  if (!(p.head_rotation.transpose() * p.head_rotation).isApprox(Mat3::Identity(),
                                                                kRotationTolerance) ||
      std::abs(p.head_rotation.determinant() - 1.0) > kRotationTolerance) {
    throw ConfigError("parameter 'head_rotation' is not a rotation matrix");
  }
  RequirePositive(p.cabin_radius, "cabin_radius");
  if (!std::isfinite(p.cabin_zero)) throw ConfigError("parameter 'cabin_zero' is not finite");
  RequireFinite(p.gravity, "gravity");
  RequireFinite(p.limits.q_min, "q_min");
  RequireFinite(p.limits.q_max, "q_max");
  for (int i = 0; i < kNumAxes; ++i) {
    if (p.limits.q_min[i] > p.limits.q_max[i]) {
      throw ConfigError("parameters 'q_min' > 'q_max' at axis " + std::to_string(i));
    }
  }
  RequireNonNegative(p.limits.v_max, "v_max");
  RequireNonNegative(p.limits.v_max_terminal, "v_max_terminal");
  RequireNonNegative(p.limits.u_max, "u_max");
  RequireNonNegative(p.w_u, "w_u");
  RequireNonNegative(p.w_q, "w_q");
  RequireNonNegative(p.w_v, "w_v");
  RequireNonNegative(p.w_q_terminal, "w_q_terminal");
  RequireNonNegative(p.w_v_terminal, "w_v_terminal");
  RequireNonNegative(p.w_y, "w_y");
  RequireFinite(p.q_neutral, "q_neutral");
  for (int i = 0; i < kNumAxes; ++i) {
    if (p.q_neutral[i] < p.limits.q_min[i] || p.q_neutral[i] > p.limits.q_max[i]) {
      throw ConfigError("parameter 'q_neutral' axis " + std::to_string(i) +
                        " is outside [q_min, q_max]");
    }
  }
  const char* channel_keys[3] = {"vibration_x", "vibration_y", "vibration_z"};
  for (int c = 0; c < 3; ++c) {
    const VibrationChannel& v = p.vibration[c];
    const std::string key = channel_keys[c];
    if (!std::isfinite(v.b2) || !std::isfinite(v.b1) || !std::isfinite(v.b0) ||
        !std::isfinite(v.delay) || v.delay < 0.0) {
      throw ConfigError("parameter '" + key + "' has a non-finite value or a negative delay");
    }
    // A stable second-order denominator s^2 + a1 s + a0 needs a1 > 0 and a0 > 0.
    if (!(v.a1 > 0.0) || !(v.a0 > 0.0) || !std::isfinite(v.a1) || !std::isfinite(v.a0)) {
      throw ConfigError("parameter '" + key + "' denominator is not stable (need a1 > 0, a0 > 0)");
    }
  }
  if (!std::isfinite(p.angular_velocity_delay) || p.angular_velocity_delay < 0.0) {
    throw ConfigError("parameter 'angular_velocity_delay' must be finite and >= 0");
  }
  if (p.tightening_steps < 0) throw ConfigError("parameter 'tightening_steps' must be >= 0");
  if (!std::isfinite(p.tightening_alpha) || p.tightening_alpha < 0.0 ||
      p.tightening_alpha >= 1.0) {
    throw ConfigError("parameter 'tightening_alpha' must be in [0, 1)");
  }
  if (!std::isfinite(p.levenberg_marquardt) || p.levenberg_marquardt < 0.0) {
    throw ConfigError("parameter 'levenberg_marquardt' must be finite and >= 0");
  }
}

}  // namespace cms
