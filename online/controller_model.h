// The two prediction models of the RTI controller, behind one interface:
//   PlainStageModel  (SM): x = [q; v] in R^16, linear stage dynamics (A_m, B_m) of eq. (6), output y
//                         of eq. (10);
//   AugmentedStageModel (AM): x_aug = [q; v; w] in R^22, the stage transition of eq. (15) over m
//                         sub-steps with f_H re-evaluated at each, output y_v of eq. (16).
// Each linearises a stage at a working point (value and exact Jacobians by jets) and steps one
// position-controller sample t_s (for the shift of the working trajectory).
#pragma once

#include "core/axis_dynamics.h"
#include "core/kinematics.h"
#include "core/parameters.h"
#include "core/vibration.h"

namespace cms {

template <int NX>
struct LinearizedStage {
  Eigen::Matrix<double, NX, 1> x_next;    // F(x, u): the state at the next stage
  Eigen::Matrix<double, NX, NX> A;        // dF/dx
  Eigen::Matrix<double, NX, kNu> B;       // dF/du
  VecY y;                                 // output at (x, u)
  Eigen::Matrix<double, kNy, NX> C_x;     // dy/dx
  Eigen::Matrix<double, kNy, kNu> C_u;    // dy/du
};

class PlainStageModel {
 public:
  static constexpr int kStateSize = kNx;
  static constexpr const char* kName = "SM";
  using State = Eigen::Matrix<double, kNx, 1>;

  PlainStageModel(const CmsParameters& params, int stage_steps)
      : params_(params),
        A_m_(StageTransitionA(params.sample_time, stage_steps)),
        B_m_(StageTransitionB(params.sample_time, stage_steps)),
        A_1_(StageTransitionA(params.sample_time, 1)),
        B_1_(StageTransitionB(params.sample_time, 1)) {}

  // A stage of m samples.
  void Linearize(const State& x, const VecU& u, LinearizedStage<kNx>* out) const {
    Linearize(x, u, /*one_sample=*/false, out);
  }
  // A stage of m samples, or of one sample (the fine stages of the online grid).
  void Linearize(const State& x, const VecU& u, bool one_sample, LinearizedStage<kNx>* out) const {
    const MatXX& A = one_sample ? A_1_ : A_m_;
    const MatXU& B = one_sample ? B_1_ : B_m_;
    out->x_next = A * x + B * u;
    out->A = A;
    out->B = B;
    OutputJacobian J;
    out->y = InertialOutputWithJacobian(params_, x, u, &J);
    out->C_x = J.leftCols<kNx>();
    out->C_u = J.rightCols<kNu>();
  }
  VecY Output(const State& x, const VecU& u) const { return InertialOutput(params_, x, u); }
  // One sample t_s with constant u (eq. 5).
  State StepOneSample(const State& x, const VecU& u) const {
    State next;
    AxisStage(params_.sample_time, 1, x.data(), u.data(), next.data());
    return next;
  }
  // The model state for axis state x (SM: x itself).
  static State FromAxisState(const VecX& x, const State& /*previous*/) { return x; }

 private:
  CmsParameters params_;
  MatXX A_m_;
  MatXU B_m_;
  MatXX A_1_;
  MatXU B_1_;
};

class AugmentedStageModel {
 public:
  static constexpr int kStateSize = kNxAug;
  static constexpr const char* kName = "AM";
  using State = VecXAug;

  AugmentedStageModel(const CmsParameters& params, int stage_steps)
      : stage_(params, stage_steps), sample_(params, 1) {}

  // A stage of m samples.
  void Linearize(const State& x, const VecU& u, LinearizedStage<kNxAug>* out) const {
    Linearize(x, u, /*one_sample=*/false, out);
  }
  // A stage of m samples, or of one sample (the fine stages of the online grid).
  void Linearize(const State& x, const VecU& u, bool one_sample, LinearizedStage<kNxAug>* out) const {
    StageJacobian d_next;
    AugOutputJacobian d_y;
    (one_sample ? sample_ : stage_).Stage(x, u, &out->x_next, &d_next, &out->y, &d_y);
    out->A = d_next.leftCols<kNxAug>();
    out->B = d_next.rightCols<kNu>();
    out->C_x = d_y.leftCols<kNxAug>();
    out->C_u = d_y.rightCols<kNu>();
  }
  VecY Output(const State& x, const VecU& u) const {
    VecY y;
    stage_.Output(x.data(), u.data(), y.data());
    return y;
  }
  State StepOneSample(const State& x, const VecU& u) const {
    State next;
    sample_.Transition(x.data(), u.data(), next.data());
    return next;
  }
  // The vibration state is not measured: it comes from the controller's own prediction (the paper's
  // Sec. VIII suggests IMU feedback as future work).
  static State FromAxisState(const VecX& x, const State& previous) {
    State s = previous;
    s.head<kNx>() = x;
    return s;
  }

 private:
  AugmentedModel stage_;   // m sub-steps: the stage transition
  AugmentedModel sample_;  // one sub-step: the shift by t_s
};

}  // namespace cms
