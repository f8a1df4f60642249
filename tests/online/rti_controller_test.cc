// The RTI controller: the shift of the working trajectory, the rest state, the fallback path under
// injected faults, and no allocation in Prepare() / Feedback().
#include "online/rti_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "tests/common/allocation_counter.h"

namespace cms {
namespace {

// Sums of O(100) products of O(10) numbers.
constexpr double kRoundoffTolerance = 1e-10;

CmsParameters ShortHorizon() {
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  return p;
}

// A consistent plan of the model: random inputs, states by simulation sample by sample.
template <typename Model>
void MakePlan(const Model& model, const CmsParameters& p, std::mt19937* rng,
              std::vector<typename Model::State>* xs, std::vector<VecU>* us,
              std::vector<typename Model::State>* samples) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const int N = p.horizon, m = p.stage_steps;
  xs->assign(N + 1, Model::State::Zero());
  us->assign(N, VecU::Zero());
  (*xs)[0].template head<kNx>() = p.x_neutral();
  for (int k = 0; k < N; ++k) {
    for (int i = 0; i < kNu; ++i) (*us)[k][i] = 0.3 * p.limits.u_max[i] * unit(*rng);
  }
  samples->assign(N * m + 1, Model::State::Zero());
  (*samples)[0] = (*xs)[0];
  for (int j = 0; j < N * m; ++j) (*samples)[j + 1] = model.StepOneSample((*samples)[j], (*us)[j / m]);
  for (int k = 0; k <= N; ++k) (*xs)[k] = (*samples)[k * m];
}

template <typename Model>
void CheckShift() {
  const CmsParameters p = ShortHorizon();
  const int N = p.horizon, m = p.stage_steps;
  RtiController<Model> controller(p);
  std::mt19937 rng(17);
  std::vector<typename Model::State> xs, samples;
  std::vector<VecU> us;
  MakePlan(controller.model(), p, &rng, &xs, &us, &samples);
  controller.SetWorkingTrajectory(xs, us);
  controller.ShiftWorkingTrajectory();
  // States: the old plan sampled at the new stage times t0 + t_s + k T (sample 1 + k m).
  for (int k = 0; k < N; ++k) {
    EXPECT_LT((controller.working_states()[k] - samples[1 + k * m]).norm(), kRoundoffTolerance)
        << "stage " << k;
  }
  // Beyond the horizon the plan rests.
  EXPECT_LT((controller.working_states()[N] - controller.model().StepOneSample(xs[N], VecU::Zero())).norm(),
            kRoundoffTolerance);
  // Inputs: the old plan's average over the new stage window.
  for (int k = 0; k + 1 < N; ++k) {
    const VecU expected = ((m - 1) * us[k] + us[k + 1]) / m;
    EXPECT_LT((controller.working_inputs()[k] - expected).norm(), kRoundoffTolerance);
  }
  EXPECT_LT((controller.working_inputs()[N - 1] - us[N - 1]).norm(), kRoundoffTolerance);
}

TEST(RtiShift, SamplesTheOldPlanAtTheNewStageTimesSm) { CheckShift<PlainStageModel>(); }
TEST(RtiShift, SamplesTheOldPlanAtTheNewStageTimesAm) { CheckShift<AugmentedStageModel>(); }

TEST(RtiShift, MShiftsOfAConstantInputPlanAreOneStage) {
  const CmsParameters p = ShortHorizon();
  const int N = p.horizon, m = p.stage_steps;
  SmRtiController controller(p);
  std::vector<VecX> xs(N + 1);
  std::vector<VecU> us(N, 0.1 * p.limits.u_max);
  xs[0] = p.x_neutral();
  for (int k = 0; k < N; ++k) {
    AxisStage(p.sample_time, m, xs[k].data(), us[k].data(), xs[k + 1].data());
  }
  controller.SetWorkingTrajectory(xs, us);
  for (int j = 0; j < m; ++j) controller.ShiftWorkingTrajectory();
  for (int k = 0; k < N; ++k) {
    EXPECT_LT((controller.working_states()[k] - xs[k + 1]).norm(), kRoundoffTolerance) << k;
    EXPECT_LT((controller.working_inputs()[k] - us[k]).norm(), kRoundoffTolerance) << k;
  }
}

// One simulated step of an ideal plant: the position controller follows the increment (eq. 2).
VecX PlantStep(const CmsParameters& p, const VecX& x, const RtiCommand& c) {
  VecX next;
  next << x.head<kNumAxes>() + c.increment, c.increment / p.sample_time;
  return next;
}

std::vector<VecY> RestReference(const CmsParameters& p) {
  return std::vector<VecY>(p.horizon + 1, InertialOutput(p, p.x_neutral(), VecU::Zero()));
}

TEST(RtiController, RestIsAFixedPoint) {
  const CmsParameters p = ShortHorizon();
  RtiOptions options;  // tight QP tolerances: the default 1e-7 lets the rest drift by ~1e-8 m
  options.qp.tol_stationarity = options.qp.tol_equality = options.qp.tol_inequality =
      options.qp.tol_complementarity = 1e-11;
  SmRtiController controller(p, options);
  const std::vector<VecY> reference = RestReference(p);
  VecX x = p.x_neutral();
  for (int step = 0; step < 20; ++step) {
    controller.Prepare();
    const RtiCommand c = controller.Feedback(x, reference);
    EXPECT_EQ(controller.last_step().status, RtiStatus::kOk);
    constexpr double kRestTolerance = 1e-9;  // the QP's tolerance, well above t_s^2 * 1e-11
    EXPECT_LT(c.increment.norm(), kRestTolerance) << "step " << step;
    x = PlantStep(p, x, c);
  }
}

TEST(RtiController, FeedbackRefusesAReferenceShorterThanTheStageTimes) {
  const CmsParameters p = ShortHorizon();
  SmRtiController controller(p);
  std::vector<VecY> reference = RestReference(p);  // N + 1 values
  reference.pop_back();                            // N: one short
  controller.Prepare();
  try {
    controller.Feedback(p.x_neutral(), reference);
    FAIL() << "a reference of N values was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("has 20 values; it needs N + 1 = 21"), std::string::npos) << e.what();
  }
  reference.push_back(reference.back());  // N + 1 again: accepted
  controller.Feedback(p.x_neutral(), reference);
  EXPECT_EQ(controller.last_step().status, RtiStatus::kOk);
}

TEST(RtiController, AnEstimatePastTheStoppingCurveKeepsTheQpFeasible) {
  // The safety filter lets the commanded state brake onto a limit exactly (docs/online.md, "Safety"),
  // so an estimate can lie micrometres past the axis' stopping curve, where no plan keeps the bound.
  // The QP's bounds give way along the braking path from the estimate: every QP solves, and the axis
  // stops within those micrometres of the limit. Axis A2 towards q_min, on the default grid.
  const CmsParameters p = DefaultParameters();
  RtiOptions options;
  options.feedback_phase = FeedbackPhase::kQp;  // the QP in Feedback(), from this very estimate
  SmRtiController controller(p, options);
  const std::vector<VecY> reference = RestReference(p);
  const int a = 2;
  const double ts = p.sample_time, lost = ts * p.limits.u_max[a], speed = 0.2;
  double stop = 0.0;  // braking from `speed` at u_max: the velocities after each step, each for t_s (eq. 5)
  for (double w = speed - lost; w > 0.0; w -= lost) stop += ts * w;
  constexpr double kPast = 1e-5;
  VecX x = p.x_neutral();
  x[a] = p.limits.q_min[a] + stop - kPast;
  x[kNumAxes + a] = -speed;
  controller.Reset(x);
  for (int step = 0; step < 60; ++step) {
    controller.Prepare();
    const RtiCommand c = controller.Feedback(x, reference);
    EXPECT_EQ(controller.last_step().status, RtiStatus::kOk) << "step " << step;
    x = PlantStep(p, x, c);
    ASSERT_GE(x[a], p.limits.q_min[a] - kPast - kRoundoffTolerance) << "step " << step;
  }
  EXPECT_EQ(controller.summary().fallbacks, 0);
  EXPECT_NEAR(x[kNumAxes + a], 0.0, lost);  // stopped
}

TEST(RtiController, TracksAStepInLateralForceAndRecoversFromInjectedFaults) {
  const CmsParameters p = ShortHorizon();
  SmRtiController controller(p);
  std::vector<VecY> reference = RestReference(p);
  for (auto& y : reference) y[1] += 1.0;  // sustained lateral specific force of 1 m/s^2
  VecX x = p.x_neutral();
  for (int step = 0; step < 250; ++step) {  // 3 s
    if (step == 30) controller.InjectFault(InjectedFault::kQpFailure);
    if (step == 31) controller.InjectFault(InjectedFault::kNonFiniteSolution);
    controller.Prepare();
    const std::vector<VecU> plan_before = controller.working_inputs();
    const RtiCommand c = controller.Feedback(x, reference);
    ASSERT_TRUE(c.increment.allFinite());
    if (step == 30 || step == 31) {
      EXPECT_EQ(controller.last_step().status, RtiStatus::kFallback);
      // The fallback follows the previous (shifted) plan, braked only where the limits demand it.
      EXPECT_LT((c.command_acceleration - plan_before[0]).norm(), 1e-9);
    } else {
      EXPECT_EQ(controller.last_step().status, RtiStatus::kOk) << "step " << step;
    }
    x = PlantStep(p, x, c);
  }
  EXPECT_EQ(controller.summary().fallbacks, 2);
  // The cabin tilts to feel the sustained lateral force (slowly: omega_H is tracked at 0 with the
  // large W_y weight 100): after 3 s f_y has moved most of the way to the reference.
  EXPECT_GT(InertialOutput(p, x, VecU::Zero())[1], 0.8);
}

// PrepareConverged (the closed loop's first plan, docs/online.md, "The first plan"): from rest, with a
// sustained lateral force ahead, Gauss-Newton iterations until the QP's step in every input is at most
// first_plan_input_step. The plan it leaves is a fixed point: a second call takes one iteration, whose
// step is within the tolerance already, and allocates nothing. With first_plan_max_iterations = 1 it is
// Prepare(x0, reference): the same command follows.
TEST(RtiController, PrepareConvergedIteratesToAFixedPointOfTheGaussNewtonStep) {
  const CmsParameters p = ShortHorizon();
  std::vector<VecY> reference = RestReference(p);
  for (auto& y : reference) y[1] += 1.0;  // sustained lateral specific force of 1 m/s^2
  const VecX x = p.x_neutral();
  SmRtiController controller(p);
  const int iterations = controller.PrepareConverged(x, reference);
  EXPECT_GT(iterations, 1);
  EXPECT_LT(iterations, controller.options().first_plan_max_iterations);  // converged, not capped
  testing::AllocationGuard guard;
  EXPECT_EQ(controller.PrepareConverged(x, reference), 1);
  EXPECT_EQ(guard.allocations(), 0) << guard.Report();
  EXPECT_EQ(controller.summary().first_plan_sqp_iterations, iterations + 1);
  EXPECT_EQ(controller.summary().qp_iteration_total, 0);  // the cycles' count, not the first plan's

  RtiOptions one;
  one.first_plan_max_iterations = 1;
  SmRtiController single(p, one), plain(p, one);
  EXPECT_EQ(single.PrepareConverged(x, reference), 1);
  plain.Prepare(x, reference);
  const RtiCommand a = single.Feedback(x, reference), b = plain.Feedback(x, reference);
  EXPECT_EQ((a.increment - b.increment).cwiseAbs().maxCoeff(), 0.0);
  // The converged plan's first command differs from one iteration's: the iterations moved it.
  const RtiCommand c = controller.Feedback(x, reference);
  EXPECT_GT((c.increment - a.increment).cwiseAbs().maxCoeff(), kRoundoffTolerance);
}

template <typename Controller>
void CheckNoAllocation() {
  const CmsParameters p = DefaultParameters();  // N = 60 as online
  Controller controller(p);
  std::vector<VecY> reference = RestReference(p);
  for (auto& y : reference) y[0] += 0.5;
  typename Controller::State x = Controller::State::Zero();
  x.template head<kNx>() = p.x_neutral();
  for (int step = 0; step < 5; ++step) {  // warm up: every code path has run once
    controller.Prepare();
    const RtiCommand c = controller.Feedback(x, reference);
    x.template head<kNx>() = PlantStep(p, x.template head<kNx>(), c);
  }
  for (int step = 0; step < 5; ++step) {
    testing::AllocationGuard prepare_guard;
    controller.Prepare();
    EXPECT_EQ(prepare_guard.allocations(), 0) << "Prepare: " << prepare_guard.Report();
    testing::AllocationGuard feedback_guard;
    const RtiCommand c = controller.Feedback(x, reference);
    EXPECT_EQ(feedback_guard.allocations(), 0) << "Feedback: " << feedback_guard.Report();
    x.template head<kNx>() = PlantStep(p, x.template head<kNx>(), c);
  }
}

TEST(RtiController, PrepareAndFeedbackNeverAllocateSm) { CheckNoAllocation<SmRtiController>(); }
TEST(RtiController, PrepareAndFeedbackNeverAllocateAm) { CheckNoAllocation<AmRtiController>(); }

TEST(RtiController, AllocationGuardSeesAllocations) {
  // The guard itself must be able to fail.
  testing::AllocationGuard guard;
  std::vector<double>* v = new std::vector<double>(100);
  EXPECT_GT(guard.allocations(), 0);
  delete v;
}

}  // namespace
}  // namespace cms
