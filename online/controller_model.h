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
        m_(stage_steps),
        A_m_(StageTransitionA(params.sample_time, stage_steps)),
        B_m_(StageTransitionB(params.sample_time, stage_steps)),
        A_1_(StageTransitionA(params.sample_time, 1)),
        B_1_(StageTransitionB(params.sample_time, 1)),
        A_c_(StageTransitionA(params.sample_time, params.coarse_stage_steps)),
        B_c_(StageTransitionB(params.sample_time, params.coarse_stage_steps)) {}

  // A stage of m samples.
  void Linearize(const State& x, const VecU& u, LinearizedStage<kNx>* out) const {
    Linearize(x, u, m_, out);
  }
  // A stage of `steps` samples, one of the online grid's lengths (CmsParameters::steps_of_stage): 1
  // (its fine stages), m, or else coarse_stage_steps (its coarse stages).
  void Linearize(const State& x, const VecU& u, int steps, LinearizedStage<kNx>* out) const {
    const MatXX& A = steps == 1 ? A_1_ : steps == m_ ? A_m_ : A_c_;
    const MatXU& B = steps == 1 ? B_1_ : steps == m_ ? B_m_ : B_c_;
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
  int m_;
  MatXX A_m_;
  MatXU B_m_;
  MatXX A_1_;
  MatXU B_1_;
  MatXX A_c_;
  MatXU B_c_;
};

class AugmentedStageModel {
 public:
  static constexpr int kStateSize = kNxAug;
  static constexpr const char* kName = "AM";
  using State = VecXAug;

  AugmentedStageModel(const CmsParameters& params, int stage_steps)
      : m_(stage_steps),
        stage_(params, stage_steps),
        sample_(params, 1),
        coarse_(params, params.coarse_stage_steps) {}

  // A stage of m samples.
  void Linearize(const State& x, const VecU& u, LinearizedStage<kNxAug>* out) const {
    Linearize(x, u, m_, out);
  }
  // A stage of `steps` samples, one of the online grid's lengths (CmsParameters::steps_of_stage): 1
  // (its fine stages), m, or else coarse_stage_steps (its coarse stages).
  void Linearize(const State& x, const VecU& u, int steps, LinearizedStage<kNxAug>* out) const {
    StageJacobian d_next;
    AugOutputJacobian d_y;
    const AugmentedModel& model = steps == 1 ? sample_ : steps == m_ ? stage_ : coarse_;
    model.Stage(x, u, &out->x_next, &d_next, &out->y, &d_y);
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
  int m_;
  AugmentedModel stage_;   // m sub-steps: the stage transition
  AugmentedModel sample_;  // one sub-step: the shift by t_s
  AugmentedModel coarse_;  // coarse_stage_steps sub-steps: the coarse stages at the horizon's end
};

}  // namespace cms
