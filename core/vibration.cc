#include "core/vibration.h"

#include <Eigen/LU>
#include <unsupported/Eigen/MatrixFunctions>

#include "core/axis_dynamics.h"
#include "core/vibration_impl.h"

namespace cms {

Vec3 VibrationModel::DcGain() const {
  const Eigen::Matrix<double, kNw, kNw> I = Eigen::Matrix<double, kNw, kNw>::Identity();
  const Eigen::Matrix<double, kNw, kNw> M = sample_time > 0.0 ? Eigen::Matrix<double, kNw, kNw>(I - A_v)
                                                              : Eigen::Matrix<double, kNw, kNw>(-A_v);
  const Eigen::Matrix3d G = C_v * M.partialPivLu().solve(B_v) + D_v;
  return G.diagonal();
}

VibrationModel ContinuousVibrationModel(const CmsParameters& params) {
  VibrationModel model;
  model.sample_time = 0.0;
  model.f_rest = params.rest_specific_force();
  for (int c = 0; c < 3; ++c) {
    const VibrationChannel& ch = params.vibration[c];
    const int k = 2 * c;
    model.A_v(k, k + 1) = 1.0;
    model.A_v(k + 1, k) = -ch.a0;
    model.A_v(k + 1, k + 1) = -ch.a1;
    model.B_v(k + 1, c) = ch.a0;
    model.C_v(c, k) = (ch.b0 - ch.b2 * ch.a0) / ch.a0;
    model.C_v(c, k + 1) = (ch.b1 - ch.b2 * ch.a1) / ch.a0;
    model.D_v(c, c) = ch.b2;
  }
  return model;
}

VibrationModel DiscretizeVibration(const CmsParameters& params, double sample_time) {
  const VibrationModel cont = ContinuousVibrationModel(params);
  // Zero-order hold: exp([[A, B], [0, 0]] t_s) = [[A_d, B_d], [0, I]].
  Eigen::Matrix<double, kNw + 3, kNw + 3> M = Eigen::Matrix<double, kNw + 3, kNw + 3>::Zero();
  M.topLeftCorner<kNw, kNw>() = cont.A_v * sample_time;
  M.topRightCorner<kNw, 3>() = cont.B_v * sample_time;
  const Eigen::Matrix<double, kNw + 3, kNw + 3> E = M.exp();
  VibrationModel model = cont;
  model.sample_time = sample_time;
  model.A_v = E.topLeftCorner<kNw, kNw>();
  model.B_v = E.topRightCorner<kNw, 3>();
  return model;
}

AugmentedModel::AugmentedModel(const CmsParameters& params, int stage_steps)
    : params_(params), vib_(DiscretizeVibration(params, params.sample_time)), m_(stage_steps) {}

template void AugmentedModel::Transition<double>(const double*, const double*, double*) const;
template void AugmentedModel::Output<double>(const double*, const double*, double*) const;

void AugmentedModel::Stage(const VecXAug& x_aug, const VecU& u, VecXAug* x_aug_next,
                           StageJacobian* d_next, VecY* y, AugOutputJacobian* d_y) const {
  const double ts = params_.sample_time;
  const Vec3& f0 = vib_.f_rest;
  VecX x = x_aug.head<kNx>();
  VecW w = x_aug.tail<kNw>();
  // dw_j / d(x_aug, u), starting from the identity on w.
  Eigen::Matrix<double, kNw, kNumStageArgs> dw = Eigen::Matrix<double, kNw, kNumStageArgs>::Zero();
  dw.block<kNw, kNw>(0, kNx).setIdentity();
  Eigen::Matrix<double, 3, kNumStageArgs> df;
  OutputJacobian J;
  const bool need_jacobian = d_next != nullptr || d_y != nullptr;
  for (int j = 0; j < m_; ++j) {
    const VecY y_j = InertialOutputWithJacobian(params_, x, u, need_jacobian ? &J : nullptr);
    if (need_jacobian) {
      // Chain through the sub-step map: q_j = q + j t_s v + (j+1) j / 2 t_s^2 u, v_j = v + j t_s u.
      const double c_v = j * ts;
      const double c_q = 0.5 * (j + 1) * j * ts * ts;
      const auto Jq = J.block<3, kNumAxes>(0, 0);
      const auto Jv = J.block<3, kNumAxes>(0, kNumAxes);
      const auto Ju = J.block<3, kNumAxes>(0, kNx);
      df.block<3, kNumAxes>(0, 0) = Jq;
      df.block<3, kNumAxes>(0, kNumAxes) = c_v * Jq + Jv;
      df.block<3, kNw>(0, kNx).setZero();
      df.block<3, kNu>(0, kNxAug) = c_q * Jq + c_v * Jv + Ju;
      if (j == 0 && d_y != nullptr) {
        // eq. (16): f = f0 + C_v w + D_v (f_H - f0); omega_H does not depend on w or u.
        d_y->topRows<3>() = vib_.D_v * df;
        d_y->block<3, kNw>(0, kNx) = vib_.C_v;
        d_y->bottomRows<3>().setZero();
        d_y->block<3, kNx>(3, 0) = J.block<3, kNx>(3, 0);
        d_y->block<3, kNu>(3, kNxAug) = J.block<3, kNu>(3, kNx);
      }
      dw = vib_.A_v * dw + vib_.B_v * df;
    }
    if (j == 0 && y != nullptr) {
      y->head<3>() = f0 + vib_.C_v * w + vib_.D_v * (y_j.head<3>() - f0);
      y->tail<3>() = y_j.tail<3>();
    }
    w = vib_.A_v * w + vib_.B_v * (y_j.head<3>() - f0);
    VecX x_next;
    AxisStage(ts, 1, x.data(), u.data(), x_next.data());
    x = x_next;
  }
  if (x_aug_next != nullptr) {
    x_aug_next->head<kNx>() = x;
    x_aug_next->tail<kNw>() = w;
  }
  if (d_next != nullptr) {
    d_next->setZero();
    d_next->block<kNx, kNx>(0, 0) = StageTransitionA(ts, m_);
    d_next->block<kNx, kNu>(0, kNxAug) = StageTransitionB(ts, m_);
    d_next->bottomRows<kNw>() = dw;
  }
}

}  // namespace cms
