// Template definitions of AugmentedModel (core/vibration.h). Include only to instantiate another
// scalar type.
#pragma once

#include "core/axis_dynamics.h"
#include "core/kinematics_impl.h"
#include "core/vibration.h"

namespace cms {

template <typename T>
void AugmentedModel::Transition(const T* x_aug, const T* u, T* x_aug_next) const {
  T x[kNx];
  T w[kNw];
  for (int i = 0; i < kNx; ++i) x[i] = x_aug[i];
  for (int i = 0; i < kNw; ++i) w[i] = x_aug[kNx + i];
  const Vec3& f0 = vib_.f_rest;
  for (int j = 0; j < m_; ++j) {
    // f_H re-evaluated on the axis state after j samples (Sec. VI: m evaluations of eq. 15).
    T y[kNy];
    InertialOutput(params_, x, x + kNumAxes, u, y);
    T w_next[kNw];
    for (int r = 0; r < kNw; ++r) {
      T acc = T(0.0);
      for (int c = 0; c < kNw; ++c) acc += vib_.A_v(r, c) * w[c];
      for (int c = 0; c < 3; ++c) acc += vib_.B_v(r, c) * (y[c] - f0[c]);
      w_next[r] = acc;
    }
    for (int r = 0; r < kNw; ++r) w[r] = w_next[r];
    T x_next[kNx];
    AxisStage(params_.sample_time, 1, x, u, x_next);
    for (int i = 0; i < kNx; ++i) x[i] = x_next[i];
  }
  for (int i = 0; i < kNx; ++i) x_aug_next[i] = x[i];
  for (int i = 0; i < kNw; ++i) x_aug_next[kNx + i] = w[i];
}

template <typename T>
void AugmentedModel::Output(const T* x_aug, const T* u, T* y) const {
  T y_plain[kNy];
  InertialOutput(params_, x_aug, x_aug + kNumAxes, u, y_plain);
  const T* w = x_aug + kNx;
  for (int r = 0; r < 3; ++r) {
    T acc = T(vib_.f_rest[r]);
    for (int c = 0; c < kNw; ++c) acc += vib_.C_v(r, c) * w[c];
    for (int c = 0; c < 3; ++c) acc += vib_.D_v(r, c) * (y_plain[c] - vib_.f_rest[c]);
    y[r] = acc;
  }
  for (int r = 3; r < kNy; ++r) y[r] = y_plain[r];
}

}  // namespace cms
