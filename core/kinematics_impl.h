// Template definitions of core/kinematics.h. Include only to instantiate another scalar type.
#pragma once

#include <cmath>

#include <Eigen/Geometry>

#include "core/kinematics.h"

namespace cms {
namespace internal {

template <typename T>
inline Vec3T<T> Cross(const Vec3T<T>& a, const Vec3T<T>& b) {
  return Vec3T<T>(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]);
}

// R * Rz(theta), given c = cos(theta), s = sin(theta).
template <typename T>
inline Mat3T<T> TimesRz(const Mat3T<T>& R, const T& c, const T& s) {
  Mat3T<T> out;
  out.col(0) = c * R.col(0) + s * R.col(1);
  out.col(1) = c * R.col(1) - s * R.col(0);
  out.col(2) = R.col(2);
  return out;
}

// R * Rx(alpha) for a constant alpha, given ca = cos(alpha), sa = sin(alpha).
template <typename T>
inline Mat3T<T> TimesRx(const Mat3T<T>& R, double ca, double sa) {
  Mat3T<T> out;
  out.col(0) = R.col(0);
  out.col(1) = R.col(1) * ca + R.col(2) * sa;
  out.col(2) = R.col(2) * ca - R.col(1) * sa;
  return out;
}

// R * Ry(phi), given c = cos(phi), s = sin(phi).
template <typename T>
inline Mat3T<T> TimesRy(const Mat3T<T>& R, const T& c, const T& s) {
  Mat3T<T> out;
  out.col(0) = c * R.col(0) - s * R.col(2);
  out.col(1) = R.col(1);
  out.col(2) = s * R.col(0) + c * R.col(2);
  return out;
}

// R * C for a constant C.
template <typename T>
inline Mat3T<T> TimesConst(const Mat3T<T>& R, const Mat3& C) {
  Mat3T<T> out;
  for (int j = 0; j < 3; ++j) {
    out.col(j) = R.col(0) * C(0, j) + R.col(1) * C(1, j) + R.col(2) * C(2, j);
  }
  return out;
}

// R * p for a constant p.
template <typename T>
inline Vec3T<T> TimesConstVec(const Mat3T<T>& R, const Vec3& p) {
  return R.col(0) * p[0] + R.col(1) * p[1] + R.col(2) * p[2];
}

// The value of a scalar: itself for double, the scalar part of a jet.
inline double ValueOf(double x) { return x; }
template <typename J>
inline double ValueOf(const J& x) {
  return ValueOf(x.a);  // nested jets: the innermost scalar part
}

template <typename T>
inline Vec3 ValueOf(const Vec3T<T>& x) {
  return Vec3(ValueOf(x[0]), ValueOf(x[1]), ValueOf(x[2]));
}

}  // namespace internal

template <typename T>
void HeadPose(const CmsParameters& params, const T* q, Mat3T<T>* R_out, Vec3T<T>* r_out) {
  using std::cos;
  using std::sin;
  Mat3T<T> R = Mat3T<T>::Identity();
  Vec3T<T> r = Vec3T<T>::Zero();
  for (int i = 0; i < kNumDhAxes; ++i) {
    const DhRow& row = params.dh[i];
    const T theta = row.prismatic ? T(row.theta_offset) : row.theta_sign * q[i] + row.theta_offset;
    const T d = row.prismatic ? q[i] + row.d : T(row.d);
    const Mat3T<T> R_mid = internal::TimesRz(R, T(cos(theta)), T(sin(theta)));
    r += R_mid.col(0) * row.a + R_mid.col(2) * d;
    R = internal::TimesRx(R_mid, std::cos(row.alpha), std::sin(row.alpha));
  }
  r += internal::TimesConstVec(R, params.head_offset);
  const T phi = (q[7] - params.cabin_zero) / params.cabin_radius;
  *R_out = internal::TimesRy(internal::TimesConst(R, params.head_rotation), T(cos(phi)), T(sin(phi)));
  *r_out = r;
}

template <typename T>
void ComputeHeadMotion(const CmsParameters& params, const T* q, const T* v, const T* u,
                       HeadMotion<T>* motion, bool with_input_gain) {
  using std::cos;
  using std::sin;
  using internal::Cross;
  // World-frame quantities of the current frame i-1: orientation, origin, angular velocity,
  // angular acceleration and the linear acceleration of the origin. The base (W) is at rest.
  Mat3T<T> R = Mat3T<T>::Identity();
  Vec3T<T> r = Vec3T<T>::Zero();
  Vec3T<T> omega = Vec3T<T>::Zero();
  Vec3T<T> omega_dot = Vec3T<T>::Zero();
  Vec3T<T> accel = Vec3T<T>::Zero();
  Vec3 axis_dir[kNumDhAxes], axis_point[kNumDhAxes];  // joint axes (values), for accel_input_gain
  for (int i = 0; i < kNumDhAxes; ++i) {
    const DhRow& row = params.dh[i];
    const Vec3T<T> z = R.col(2);  // the joint axis of frame i is z_{i-1}
    if (with_input_gain) {
      axis_dir[i] = internal::ValueOf<T>(z);
      axis_point[i] = internal::ValueOf<T>(r);
    }
    if (row.prismatic) {
      // d = d0 + q_i slides along z_{i-1}: Coriolis term 2 omega x z d' and z d''.
      const T theta = T(row.theta_offset);
      const Mat3T<T> R_mid = internal::TimesRz(R, T(cos(theta)), T(sin(theta)));
      const Vec3T<T> link = R_mid.col(0) * row.a + z * (q[i] + row.d);
      const Vec3T<T> z_rate = z * v[i];
      accel += Cross(omega_dot, link) + Cross(omega, Cross(omega, link)) +
               T(2.0) * Cross(omega, z_rate) + z * u[i];
      r += link;
      R = internal::TimesRx(R_mid, std::cos(row.alpha), std::sin(row.alpha));
    } else {
      const T theta = row.theta_sign * q[i] + row.theta_offset;
      const T theta_rate = row.theta_sign * v[i];
      const T theta_acc = row.theta_sign * u[i];
      const Mat3T<T> R_mid = internal::TimesRz(R, T(cos(theta)), T(sin(theta)));
      // The link vector (a, 0, d) in the frame rotated by theta turns with the new omega.
      const Vec3T<T> link = R_mid.col(0) * row.a + z * row.d;
      const Vec3T<T> z_rate = z * theta_rate;
      omega_dot += z * theta_acc + Cross(omega, z_rate);
      omega += z_rate;
      accel += Cross(omega_dot, link) + Cross(omega, Cross(omega, link));
      r += link;
      R = internal::TimesRx(R_mid, std::cos(row.alpha), std::sin(row.alpha));
    }
  }
  // Head point: fixed offset p in flange frame 6.
  const Vec3T<T> offset = internal::TimesConstVec(R, params.head_offset);
  accel += Cross(omega_dot, offset) + Cross(omega, Cross(omega, offset));
  r += offset;
  // Axis 7: cabin pitch phi = (q7 - q7_zero) / radius about Y_H through the head point.
  const Mat3T<T> R_h0 = internal::TimesConst(R, params.head_rotation);
  const T phi = (q[7] - params.cabin_zero) / params.cabin_radius;
  omega += R_h0.col(1) * (v[7] / params.cabin_radius);
  motion->R = internal::TimesRy(R_h0, T(cos(phi)), T(sin(phi)));
  if (with_input_gain) {
    const Vec3 r_head = internal::ValueOf<T>(r);
    for (int i = 0; i < kNumDhAxes; ++i) {
      const DhRow& row = params.dh[i];
      motion->accel_input_gain.col(i) =
          row.prismatic ? axis_dir[i] : Vec3(row.theta_sign * axis_dir[i].cross(r_head - axis_point[i]));
    }
    motion->accel_input_gain.col(7).setZero();
  }
  motion->r = r;
  motion->omega_world = omega;
  motion->accel_world = accel;
}

template <typename T>
void InertialOutput(const CmsParameters& params, const T* q, const T* v, const T* u, T* y) {
  HeadMotion<T> m;
  ComputeHeadMotion(params, q, v, u, &m);
  Vec3T<T> g;
  g << T(params.gravity[0]), T(params.gravity[1]), T(params.gravity[2]);
  const Vec3T<T> f_world = g - m.accel_world;  // eq. (8)
  for (int i = 0; i < 3; ++i) {
    y[i] = m.R.col(i).dot(f_world);           // f_H = R^T (g - r'')
    y[3 + i] = m.R.col(i).dot(m.omega_world);  // omega_H = R^T omega_W
  }
}

}  // namespace cms
