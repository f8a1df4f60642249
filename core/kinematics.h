// Forward kinematics T_H^W(q) of the CMS (docs/model.md, paper eq. 9) and its inertial output
// y(q, v, u) = [f_H; omega_H] (docs/model.md, "The output", paper eq. 7-10).
//
// The output is computed analytically by a forward recursion of angular velocity, angular
// acceleration and linear acceleration along the chain (Table I, then the head point and the cabin
// pitch of axis 7), so that it is exact for any scalar type: with T = ceres::Jet it yields the exact
// Jacobian dy/d(q, v, u). The axis acceleration is the average acceleration u (eq. 3).
//
// The templates are defined in core/kinematics_impl.h and instantiated in core/kinematics.cc for
// double and ceres::Jet<double, 16> (the derivatives in (q, v)); include the impl header only to instantiate another
// scalar type.
#pragma once

#include "core/parameters.h"
#include "core/types.h"

namespace cms {

// Number of inputs of y: (q, v, u).
constexpr int kNumOutputArgs = 3 * kNumAxes;  // 24
using OutputJacobian = Eigen::Matrix<double, kNy, kNumOutputArgs>;  // dy/d(q, v, u)

// Head pose T_H^W(q): rotation R_H^W and position r_H^W (eq. 9).
template <typename T>
void HeadPose(const CmsParameters& params, const T* q, Mat3T<T>* R, Vec3T<T>* r);

// Motion of the head frame, all in world coordinates.
template <typename T>
struct HeadMotion {
  Mat3T<T> R;              // R_H^W
  Vec3T<T> r;              // r_H^W
  Vec3T<T> omega_world;    // omega_W, [omega_W]x = R' R^T
  Vec3T<T> accel_world;    // r''_H^W with v' = u
  // d r''_H^W / du at the point (its value: a jet's derivative part is not carried): r'' is affine in
  // u (column i: z x (r_H - p) for a revolute axis through p, z for a prismatic one, 0 for the cabin
  // pitch about the head point). Filled on request only.
  Eigen::Matrix<double, 3, kNumAxes> accel_input_gain;
};

// Forward recursion of orientation, angular velocity, angular acceleration and linear acceleration.
template <typename T>
void ComputeHeadMotion(const CmsParameters& params, const T* q, const T* v, const T* u,
                       HeadMotion<T>* motion, bool with_input_gain = false);

// y = [f_H; omega_H] with f_H = R^T (g_W - r''), omega_H = R^T omega_W (eq. 8, 10). y has 6 entries.
template <typename T>
void InertialOutput(const CmsParameters& params, const T* q, const T* v, const T* u, T* y);

// Convenience for double: y(x, u) with x = [q; v].
VecY InertialOutput(const CmsParameters& params, const VecX& x, const VecU& u);

// y(x, u) and, if jacobian is not null, dy/d(q, v, u) (6 x 24), exact: dy/d(q, v) by
// ceres::Jet<double, 16> through the recursion, dy/du = [-R^T d r''/du; 0] since y is affine in u.
VecY InertialOutputWithJacobian(const CmsParameters& params, const VecX& x, const VecU& u,
                                OutputJacobian* jacobian);

}  // namespace cms
