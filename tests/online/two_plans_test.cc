// Two plans (docs/online.md, "Two plans"): the exchange of plans between two RTI controllers, the plan's
// objective of eq. (11), the control cycle's second plan on the wrist's mirror way (allocation-free,
// its keys), and what it does on a lateral doublet whose long-horizon plan turns the wrist the worse way.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <thread>
#include <vector>

#include "core/config.h"
#include "core/kinematics.h"
#include "online/qp/riccati_ipm_solver.h"
#include "io/synthetic.h"
#include "io/vehicle_maneuver.h"
#include "online/closed_loop.h"
#include "online/control_cycle.h"
#include "online/plant.h"
#include "online/rti_controller.h"
#include "online/stage_cost.h"
#include "tests/common/allocation_counter.h"
#include "tests/common/recording_util.h"

namespace cms {
namespace {

using cms::testing::BatterySignal;

constexpr double kLimitTolerance = 1e-9;  // the plant's largest excursion beyond Table II
constexpr double kObjectiveTolerance = 1e-12;  // relative, of two sums of the same terms
// A wait for the parallel second plan no preparation of these tests comes near: it is never late.
constexpr double kNeverLateWait = 10.0;  // [s]
// A lead of the second plan (relative) that some exchanges on the wrist cue of StepOnAWristCue reach
// and others do not (the two plans there stay within about 1 % of each other).
constexpr double kImmediateLead = 0.003;
// Two plans' tracking error against one plan's, relative: on the same way within this, on another way
// beyond it.
constexpr double kSameWayTolerance = 0.01;

// A plan of the plain model: seeded random inputs at 20 % of u_max from x_neut, simulated stage by stage.
void RandomPlan(const CmsParameters& p, unsigned seed, std::vector<VecX>* x, std::vector<VecU>* u) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const PlainStageModel model(p, p.stage_steps);
  x->assign(p.horizon + 1, p.x_neutral());
  u->assign(p.horizon, VecU::Zero());
  for (int k = 0; k < p.horizon; ++k) {
    for (int a = 0; a < kNumAxes; ++a) (*u)[k][a] = 0.2 * p.limits.u_max[a] * unit(rng);
    VecX next = (*x)[k];
    for (int j = 0; j < p.steps_of_stage(k); ++j) next = model.StepOneSample(next, (*u)[k]);
    (*x)[k + 1] = next;
  }
}

TEST(TwoPlans, PlanObjectiveIsEq11OfTheWorkingTrajectory) {
  const CmsParameters p = DefaultParameters();
  RtiController<PlainStageModel> c(p);
  c.Reset(p.x_neutral());
  std::vector<VecX> x;
  std::vector<VecU> u;
  RandomPlan(p, 7, &x, &u);
  c.SetWorkingTrajectory(x, u);
  std::vector<VecY> reference(p.horizon + 1);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.5);
  for (auto& y : reference) {
    y << p.rest_specific_force(), Vec3::Zero();
    for (int i = 0; i < kNy; ++i) y[i] += noise(rng);
  }
  // eq. (11)-(13) written out: stages weighted by their share of the horizon, then l_N.
  double expected = 0.0;
  const double horizon_samples = p.stage_offset(p.horizon);
  for (int k = 0; k < p.horizon; ++k) {
    const VecY e = InertialOutput(p, x[k], u[k]) - reference[k];
    const VecX dx = x[k] - p.x_neutral();
    double l = 0.0;
    for (int i = 0; i < kNy; ++i) l += std::pow(p.w_y[i] * e[i], 2);
    for (int a = 0; a < kNumAxes; ++a) {
      l += std::pow(p.w_q[a] * dx[a], 2) + std::pow(p.w_v[a] * dx[kNumAxes + a], 2) + std::pow(p.w_u[a] * u[k][a], 2);
    }
    expected += p.steps_of_stage(k) / horizon_samples * l;
  }
  const VecX dxN = x[p.horizon] - p.x_neutral();
  for (int a = 0; a < kNumAxes; ++a) {
    expected += std::pow(p.w_q_terminal[a] * dxN[a], 2) + std::pow(p.w_v_terminal[a] * dxN[kNumAxes + a], 2);
  }
  EXPECT_NEAR(c.PlanObjective(reference), expected, kObjectiveTolerance * expected);
}

TEST(TwoPlans, SwapPlanWithExchangesThePlansAndKeepsEachCommandState) {
  const CmsParameters p = DefaultParameters();
  RtiController<PlainStageModel> a(p), b(p);
  std::vector<VecX> xa, xb;
  std::vector<VecU> ua, ub;
  RandomPlan(p, 1, &xa, &ua);
  RandomPlan(p, 2, &xb, &ub);
  a.Reset(p.x_neutral());
  b.Reset(p.x_neutral());
  a.SetWorkingTrajectory(xa, ua);
  b.SetWorkingTrajectory(xb, ub);
  VecX command_a = p.x_neutral(), command_b = p.x_neutral();
  command_a[0] += 0.01;
  command_b[0] -= 0.01;
  a.SetCommandState(command_a);
  b.SetCommandState(command_b);
  std::vector<VecY> reference(p.horizon + 1, VecY::Zero());
  const double ja = a.PlanObjective(reference), jb = b.PlanObjective(reference);
  ASSERT_NE(ja, jb);
  a.SwapPlanWith(b);
  EXPECT_EQ(a.working_states()[p.horizon], xb[p.horizon]);
  EXPECT_EQ(b.working_inputs()[3], ua[3]);
  EXPECT_EQ(a.command_state(), command_a);
  EXPECT_EQ(b.command_state(), command_b);
  EXPECT_DOUBLE_EQ(a.PlanObjective(reference), jb);
  EXPECT_DOUBLE_EQ(b.PlanObjective(reference), ja);
  // A plan is taken only if its prepared QP was accepted: an injected QP failure in the preparation
  // leaves it unaccepted (the cycle then keeps its own plan), and the QP's status goes with the plan.
  std::vector<VecY> rest(p.horizon + 1);
  for (auto& y : rest) y << p.rest_specific_force(), Vec3::Zero();
  a.Prepare(p.x_neutral(), rest);
  b.InjectFault(InjectedFault::kQpFailure);
  b.Prepare(p.x_neutral(), rest);
  EXPECT_TRUE(a.prepared_step_accepted());
  EXPECT_FALSE(b.prepared_step_accepted());
  const qp::SolverStatus status_a = a.last_step().qp_status;
  a.SwapPlanWith(b);
  EXPECT_FALSE(a.prepared_step_accepted());
  EXPECT_TRUE(b.prepared_step_accepted());
  EXPECT_EQ(b.last_step().qp_status, status_a);
  // The solvers go with the plans; a solver of another horizon cannot.
  qp::RiccatiIpmSolver<16, 8> s20(20), s30(30);
  EXPECT_THROW(s20.Swap(s30), std::invalid_argument);
}

TEST(TwoPlans, KeysSetTheOptionsAndBadValuesAreRefusedByName) {
  ControlCycleOptions o;
  ConfigFile config = ConfigFile::Parse(
      "alternative_plan.enabled = 1\nalternative_plan.margin = 0.05\nalternative_plan.check_interval = 10\n"
      "alternative_plan.distinct_wrist = 0.3\nalternative_plan.useless_ratio = 2\nalternative_plan.parallel = 1\n"
      "alternative_plan.wait_for_distinct_mirror = 0\nalternative_plan.levenberg_marquardt = 0.05\n"
      "alternative_plan.confirmations = 4\nalternative_plan.immediate_margin = 0.3\n"
      "alternative_plan.preparation_wait = 0.002\nalternative_plan.max_sqp_iterations = 3\n"
      "alternative_plan.preparation_budget = 0.008\n",
      "test");
  ApplyControlCycleConfig(config, &o);
  config.CheckAllUsed();
  EXPECT_TRUE(o.alternative.enabled);
  EXPECT_TRUE(o.alternative.parallel);
  EXPECT_DOUBLE_EQ(o.alternative.margin, 0.05);
  EXPECT_EQ(o.alternative.check_interval, 10);
  EXPECT_EQ(o.alternative.confirmations, 4);
  EXPECT_DOUBLE_EQ(o.alternative.immediate_margin, 0.3);
  EXPECT_DOUBLE_EQ(o.alternative.preparation_wait, 0.002);
  EXPECT_DOUBLE_EQ(o.alternative.distinct_wrist, 0.3);
  EXPECT_DOUBLE_EQ(o.alternative.useless_ratio, 2.0);
  EXPECT_FALSE(o.alternative.wait_for_distinct_mirror);  // its default is 1
  EXPECT_DOUBLE_EQ(o.alternative.levenberg_marquardt, 0.05);
  EXPECT_EQ(o.alternative.max_sqp_iterations, 3);
  EXPECT_DOUBLE_EQ(o.alternative.preparation_budget, 0.008);
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  for (const std::string bad : {"alternative_plan.enabled = 2", "alternative_plan.parallel = 0.5",
                                "alternative_plan.wait_for_distinct_mirror = -1",
                                "alternative_plan.margin = 1",
                                "alternative_plan.check_interval = 0", "alternative_plan.confirmations = 0",
                                "alternative_plan.confirmations = 1.5", "alternative_plan.immediate_margin = 1",
                                "alternative_plan.distinct_wrist = 0",
                                "alternative_plan.useless_ratio = 1", "alternative_plan.levenberg_marquardt = -1",
                                "alternative_plan.preparation_wait = -0.001", "alternative_plan.preparation_wait = 2",
                                "alternative_plan.max_sqp_iterations = -1", "alternative_plan.max_sqp_iterations = 1.5",
                                "alternative_plan.preparation_budget = -0.001",
                                "alternative_plan.preparation_budget = 11"}) {
    ControlCycleOptions other;
    ConfigFile c = ConfigFile::Parse(bad + "\n", "test");
    try {
      ApplyControlCycleConfig(c, &other);
      ADD_FAILURE() << bad << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(bad.substr(0, bad.find(' '))), std::string::npos) << e.what();
    }
  }
  // The second plan's controller has its own beta, the plan's keeps the plan's.
  {
    CmsParameters p = DefaultParameters();
    p.horizon = 20;
    p.fine_stages = p.coarse_stages = 0;
    ControlCycleOptions two;
    two.alternative.enabled = true;
    ControlCycle<PlainStageModel> cycle(p, two, p.x_neutral());
    EXPECT_EQ(cycle.controller().params().levenberg_marquardt, p.levenberg_marquardt);
    EXPECT_EQ(cycle.alternative().params().levenberg_marquardt, two.alternative.levenberg_marquardt);
    two.alternative.levenberg_marquardt = -1.0;  // the plan's own
    ControlCycle<PlainStageModel> same(p, two, p.x_neutral());
    EXPECT_EQ(same.alternative().params().levenberg_marquardt, p.levenberg_marquardt);
    // Its own Gauss-Newton iterations and budget; 0 keeps the plan's, each on its own.
    EXPECT_EQ(cycle.alternative().options().max_sqp_iterations, two.rti.max_sqp_iterations);
    EXPECT_DOUBLE_EQ(cycle.alternative().options().preparation_budget_s, two.rti.preparation_budget_s);
    two.alternative.max_sqp_iterations = 3;
    ControlCycle<PlainStageModel> iterations_only(p, two, p.x_neutral());
    EXPECT_EQ(iterations_only.alternative().options().max_sqp_iterations, 3);
    EXPECT_DOUBLE_EQ(iterations_only.alternative().options().preparation_budget_s, two.rti.preparation_budget_s);
    two.alternative.preparation_budget = 0.008;
    ControlCycle<PlainStageModel> more(p, two, p.x_neutral());
    EXPECT_EQ(more.alternative().options().max_sqp_iterations, 3);
    EXPECT_DOUBLE_EQ(more.alternative().options().preparation_budget_s, 0.008);
    EXPECT_EQ(more.controller().options().max_sqp_iterations, two.rti.max_sqp_iterations);
    EXPECT_DOUBLE_EQ(more.controller().options().preparation_budget_s, two.rti.preparation_budget_s);
  }
  // It needs the advanced step: the paper's RTI has no prepared QP to compare.
  o.rti.feedback_phase = FeedbackPhase::kQp;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("advanced step"), std::string::npos) << why;
}

// The preview at sample i of a yaw and lateral cue that moves the wrist and changes along the run.
void FillWristCue(const CmsParameters& p, int i, std::vector<VecY>* preview) {
  VecY rest;
  rest << p.rest_specific_force(), Vec3::Zero();
  for (int k = 0; k <= p.horizon; ++k) {
    VecY& y = (*preview)[k];
    y = rest;
    y[1] += 2.0 * std::sin(0.05 * (i + 4 * k));
    y[5] = 0.5 * std::sin(0.03 * (i + 4 * k));
  }
}

// The rest of a cycle in which a job the preparation did not wait for ends: until the second plan's
// worker is idle, at most 5 s.
template <typename Model>
void WaitUntilTheWorkerIsIdle(ControlCycle<Model>* cycle) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (cycle->plan_worker() != nullptr && cycle->plan_worker()->busy() &&
         std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
}

// The step at sample i on the plant's measurement (the preparation done); the plant follows the command.
template <typename Model>
CycleOutput StepOnThePlant(const CmsParameters& p, int i, ControlCycle<Model>* cycle, PlantSimulator* plant,
                           const std::vector<VecY>* preview) {
  const PlantMeasurement m = plant->Measure();
  CycleInput in;
  in.preview = preview;
  in.time = i * p.sample_time;
  in.q_measured = m.q;
  in.v_measured_axes_0_7 = m.v_axes_0_7;
  const CycleOutput out = cycle->Step(in);
  plant->Step(out.command.increment);
  return out;
}

// One cycle at sample i on the wrist cue: the preview, the preparation and the step. With
// `wait_for_worker`, the step comes once the worker is idle. Allocation-free.
template <typename Model>
CycleOutput StepOnAWristCue(const CmsParameters& p, int i, ControlCycle<Model>* cycle, PlantSimulator* plant,
                            std::vector<VecY>* preview, bool wait_for_worker = false) {
  FillWristCue(p, i, preview);
  cycle->Prepare(preview);
  if (wait_for_worker) WaitUntilTheWorkerIsIdle(cycle);
  return StepOnThePlant(p, i, cycle, plant, preview);
}

template <typename Model>
void ExpectTwoPlanCycleNeverAllocates(bool parallel, bool compared_in_step = false) {
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  ControlCycleOptions options;
  options.alternative.enabled = true;
  options.alternative.parallel = parallel;
  options.alternative.preparation_wait = compared_in_step ? 0.0 : kNeverLateWait;
  options.alternative.check_interval = 2;  // restarts on the mirror way within the guarded steps
  ControlCycle<Model> cycle(p, options, p.x_neutral());
  // The second plan slower than the plan (about 0.3 ms here): not ready at the preparation's end.
  if (compared_in_step) cycle.mutable_alternative().InjectIterationDelay(0.001);
  PlantSimulator plant(p, PlantOptions(), p.x_neutral());
  std::vector<VecY> preview(p.horizon + 1);
  double longest_exchange = 0.0;
  const auto step = [&](int i) {
    StepOnAWristCue(p, i, &cycle, &plant, &preview, compared_in_step);
    longest_exchange = std::max(longest_exchange, cycle.last_exchange_time_s());
  };
  for (int i = 0; i < 5; ++i) step(i);  // warm up
  const long restarts_before = cycle.alternative_restarts();
  ASSERT_EQ(cycle.plan_worker() != nullptr, parallel);
  if (parallel) cycle.plan_worker()->set_allocation_counter(&testing::ThreadAllocationCount);
  longest_exchange = 0.0;
  testing::AllocationGuard guard;
  for (int i = 5; i < 300; ++i) step(i);
  EXPECT_EQ(guard.allocations(), 0) << guard.Report();
  if (parallel) {
    EXPECT_EQ(cycle.plan_worker()->job_allocations(), 0);  // the worker's thread
    EXPECT_EQ(cycle.alternative_late(), 0);
  }
  if (compared_in_step) {
    EXPECT_GT(longest_exchange, 0.0);  // the step's comparison ran under the guard
  }
  // The second plan's paths ran under the guard.
  EXPECT_GT(cycle.alternative_restarts(), restarts_before);
  // The exchange itself (rare on this cue), between prepared controllers, and their steps after it.
  RtiController<Model> a(p, options.rti), b(p, options.rti);
  typename Model::State x0 = Model::State::Zero();
  x0.template head<kNx>() = p.x_neutral();
  a.Reset(x0);
  b.Reset(x0);
  testing::AllocationGuard swap_guard;
  for (int i = 0; i < 20; ++i) {
    a.Prepare(p.x_neutral(), preview);
    b.Prepare(p.x_neutral(), preview);
    a.SwapPlanWith(b);
    a.Feedback(x0, preview);
    b.Feedback(x0, preview);
  }
  EXPECT_EQ(swap_guard.allocations(), 0) << swap_guard.Report();
  EXPECT_GT(cycle.last_preparation_time_s(), 0.0);
}

TEST(TwoPlans, PrepareAndStepNeverAllocateSm) { ExpectTwoPlanCycleNeverAllocates<PlainStageModel>(false); }
TEST(TwoPlans, PrepareAndStepNeverAllocateAm) { ExpectTwoPlanCycleNeverAllocates<AugmentedStageModel>(false); }
TEST(TwoPlans, PrepareAndStepNeverAllocateOnEitherThreadInParallelSm) {
  ExpectTwoPlanCycleNeverAllocates<PlainStageModel>(true);
}
TEST(TwoPlans, PrepareAndStepNeverAllocateOnEitherThreadInParallelAm) {
  ExpectTwoPlanCycleNeverAllocates<AugmentedStageModel>(true);
}
TEST(TwoPlans, PrepareAndStepNeverAllocateWhenTheStepComparesTheSecondPlan) {
  ExpectTwoPlanCycleNeverAllocates<AugmentedStageModel>(true, /*compared_in_step=*/true);
}

// With wait_for_distinct_mirror the second plan is started on the mirror way only in a cycle where the
// plan turns axis 4 by at least distinct_wrist / 2 on its horizon (the mirror is then another way); in
// the cycles before, it is not prepared, and the commands are one plan's, bit for bit.
TEST(TwoPlans, WithWaitForDistinctMirrorTheSecondPlanStartsOnlyOnAnotherWay) {
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;
  const auto run = [&](bool two_plans, std::vector<VecU>* commands, std::vector<double>* turns,
                       std::vector<long>* restarts, std::vector<long>* waits) {
    ControlCycleOptions options;
    options.alternative.enabled = two_plans;
    options.alternative.parallel = false;  // bit for bit: no deadline
    options.alternative.wait_for_distinct_mirror = true;
    options.alternative.check_interval = 5;
    ControlCycle<PlainStageModel> cycle(p, options, p.x_neutral());
    PlantSimulator plant(p, PlantOptions(), p.x_neutral());
    std::vector<VecY> preview(p.horizon + 1);
    for (int i = 0; i < 200; ++i) {
      const std::vector<VecX>& x = cycle.controller().working_states();
      double turn = 0.0;
      for (const VecX& xk : x) turn = std::max(turn, std::abs(xk[4] - x[0][4]));
      turns->push_back(turn);
      commands->push_back(StepOnAWristCue(p, i, &cycle, &plant, &preview).command.command_acceleration);
      restarts->push_back(cycle.alternative_restarts());
      waits->push_back(cycle.alternative_waits());
    }
  };
  std::vector<VecU> one, two;
  std::vector<double> one_turns, turns;
  std::vector<long> unused_restarts, unused_waits, restarts, waits;
  run(false, &one, &one_turns, &unused_restarts, &unused_waits);
  run(true, &two, &turns, &restarts, &waits);
  const double half = 0.5 * AlternativePlanOptions().distinct_wrist;
  long last_restarts = 0, last_waits = 0;
  bool started = false;
  for (std::size_t i = 0; i < two.size(); ++i) {
    if (restarts[i] > last_restarts) {
      EXPECT_GE(turns[i], half) << "started on a mirror that is not another way at sample " << i;
      started = true;
    }
    if (waits[i] > last_waits) {
      EXPECT_LT(turns[i], half) << "waited at sample " << i << " although the mirror was another way";
    }
    EXPECT_LE(restarts[i] - last_restarts + waits[i] - last_waits, 1) << "sample " << i;
    if (!started) {
      EXPECT_EQ(two[i], one[i]) << "sample " << i << ": one plan until the first start";
    }
    last_restarts = restarts[i];
    last_waits = waits[i];
  }
  // Both paths ran: the plan at rest waits, and the cue turns the wrist far enough to start it.
  EXPECT_GT(waits.back(), 0);
  EXPECT_GT(restarts.back(), 0);
}

// A refused QP of the plan is no failure while the second plan's QP was accepted: the second plan stands
// in for it, whatever the objectives (a margin of 0.99 keeps them from exchanging the plans otherwise),
// and the command comes from an accepted QP. With both refused, the cycle falls back.
TEST(TwoPlans, TheSecondPlanStandsInForARefusedQpAndBothRefusedFallBack) {
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;
  ControlCycleOptions options;
  options.alternative.enabled = true;
  options.alternative.parallel = false;
  options.alternative.margin = 0.99;
  options.alternative.wait_for_distinct_mirror = false;  // prepared in every cycle
  ControlCycle<PlainStageModel> cycle(p, options, p.x_neutral());
  PlantSimulator plant(p, PlantOptions(), p.x_neutral());
  std::vector<VecY> preview(p.horizon + 1);
  int i = 0;
  for (; i < 100; ++i) {
    const CycleOutput out = StepOnAWristCue(p, i, &cycle, &plant, &preview);
    ASSERT_EQ(out.state, SupervisorState::kCueing) << "sample " << i << " " << ToString(out.transition);
  }
  ASSERT_GT(cycle.alternative_restarts(), 0) << "the second plan never started";
  // Ten refused QPs in a row (the supervisor stops after 3).
  for (int k = 0; k < 10; ++k, ++i) {
    const long swaps = cycle.alternative_swaps();
    cycle.controller().InjectFault(InjectedFault::kQpFailure);
    const CycleOutput out = StepOnAWristCue(p, i, &cycle, &plant, &preview);
    EXPECT_EQ(out.rti_status, RtiStatus::kOk) << "sample " << i;
    EXPECT_EQ(cycle.alternative_swaps(), swaps + 1) << "sample " << i;
    EXPECT_EQ(out.state, SupervisorState::kCueing) << "sample " << i;
  }
  // Both refused: the command falls back.
  cycle.controller().InjectFault(InjectedFault::kQpFailure);
  cycle.mutable_alternative().InjectFault(InjectedFault::kQpFailure);
  const CycleOutput out = StepOnAWristCue(p, i, &cycle, &plant, &preview);
  EXPECT_EQ(out.rti_status, RtiStatus::kFallback) << "sample " << i;
}

// The first plan converged before the run (docs/online.md, "The first plan"), with two plans: the
// plan and its mirror are both converged for sample 0 of the battery's lateral doublet of 4 m/s^2, 1 s
// (the default, SM), they turn the wrist opposite ways, and the plan kept is the one whose converged
// objective of eq. (11) is the lower by the exchange's margin (here the mirror).
TEST(TwoPlans, TheFirstPlanAndItsMirrorAreConvergedAndTheLowerIsKept) {
  const CmsParameters p = DefaultParameters();
  const Recording reference = BatterySignal("f_y_doublet_A4_D1.h5", p.sample_time);
  ASSERT_GT(reference.size(), 0);
  ControlCycleOptions options;
  options.alternative.parallel = false;
  ControlCycle<PlainStageModel> cycle(p, options, p.x_neutral());
  std::vector<VecY> preview(p.horizon + 1);
  for (int k = 0; k <= p.horizon; ++k) {
    const Eigen::Index i = std::min<Eigen::Index>(p.stage_offset(k), reference.size() - 1);
    preview[k] << reference.specific_force.row(i).transpose(), reference.angular_velocity.row(i).transpose();
  }
  cycle.ConvergeNextPlan();
  cycle.Prepare(&preview);
  EXPECT_GT(cycle.first_plan_iterations(), 1);
  EXPECT_GT(cycle.first_mirror_iterations(), 1);
  ASSERT_TRUE(cycle.controller().prepared_step_accepted());
  ASSERT_TRUE(cycle.alternative().prepared_step_accepted());
  // Opposite ways: axis 4's largest excursion on the horizon has opposite signs in the two plans.
  const auto turn = [](const std::vector<PlainStageModel::State>& x) {
    double extreme = 0.0;
    for (const auto& xk : x) {
      if (std::abs(xk[4] - x[0][4]) > std::abs(extreme)) extreme = xk[4] - x[0][4];
    }
    return extreme;
  };
  const double kept = turn(cycle.controller().working_states()), other = turn(cycle.alternative().working_states());
  EXPECT_LT(kept * other, 0.0) << kept << " " << other;
  const double j_kept = cycle.controller().PlanObjective(preview);
  const double j_other = cycle.alternative().PlanObjective(preview);
  if (cycle.first_plan_mirrored()) {
    EXPECT_LT(j_kept, (1.0 - options.alternative.margin) * j_other);
  } else {
    EXPECT_GE(j_other, (1.0 - options.alternative.margin) * j_kept);
  }
  EXPECT_TRUE(cycle.first_plan_mirrored());  // measured: the mirror, 3.2 % lower
  // The objectives the choice compared are reported as they were before it: the plan converged from
  // the rest plan, and its mirror.
  EXPECT_EQ(cycle.first_plan_mirrored() ? j_other : j_kept, cycle.first_plan_objective());
  EXPECT_EQ(cycle.first_plan_mirrored() ? j_kept : j_other, cycle.first_mirror_objective());
  std::printf("first plan %d iterations, mirror %d; objectives kept %.6f, other %.6f; axis 4 turns %.3f, %.3f rad\n",
              cycle.first_plan_iterations(), cycle.first_mirror_iterations(), j_kept, j_other, kept, other);
}

// The first plan's Gauss-Newton iterations can end in a 2-cycle: two iterates in turn, the QP's step
// between them never below rti.first_plan_input_step. On the double lane change at 60 km/h (SM, the
// default) the plan's mirror does (objectives of eq. (11) 0.388029 and 0.388156, a step of 0.25 rad/s^2
// in axis 3's input on a coarse stage). rti.first_plan_objective_stall ends the iterations there, on the
// lower of the two, instead of at the cap on whichever the cap's parity gives; the plan itself, whose
// steps fall below the input step first, is the same either way.
TEST(TwoPlans, AMirrorInATwoCycleStopsOnTheLowerIterateBeforeTheCap) {
  const CmsParameters p = DefaultParameters();
  DoubleLaneChangeOptions lane_change;
  lane_change.speed_kmh = 60.0;
  lane_change.sample_time = p.sample_time;
  const Recording reference = MakeDoubleLaneChange(lane_change);
  std::vector<VecY> preview(p.horizon + 1);
  for (int k = 0; k <= p.horizon; ++k) {
    const Eigen::Index i = std::min<Eigen::Index>(p.stage_offset(k), reference.size() - 1);
    preview[k] << reference.specific_force.row(i).transpose(), reference.angular_velocity.row(i).transpose();
  }
  ControlCycleOptions until_cap;
  ConfigFile keys = ConfigFile::Parse("rti.first_plan_objective_stall = -1\n", "test");  // < 0: never
  ApplyControlCycleConfig(keys, &until_cap);
  keys.CheckAllUsed();
  EXPECT_EQ(until_cap.rti.first_plan_objective_stall, -1.0);
  until_cap.alternative.parallel = false;
  RtiOptions not_finite;
  not_finite.first_plan_objective_stall = std::numeric_limits<double>::quiet_NaN();
  std::string why;
  EXPECT_FALSE(not_finite.IsValid(&why));
  EXPECT_NE(why.find("first_plan_objective_stall"), std::string::npos) << why;
  ControlCycleOptions options;
  options.alternative.parallel = false;
  ControlCycle<PlainStageModel> capped(p, until_cap, p.x_neutral()), stalled(p, options, p.x_neutral());
  for (ControlCycle<PlainStageModel>* cycle : {&capped, &stalled}) {
    cycle->ConvergeNextPlan();
    cycle->Prepare(&preview);
    ASSERT_TRUE(cycle->controller().prepared_step_accepted());
  }
  const int cap = options.rti.first_plan_max_iterations;
  EXPECT_LT(capped.first_plan_iterations(), cap);
  EXPECT_EQ(stalled.first_plan_iterations(), capped.first_plan_iterations());
  EXPECT_EQ(stalled.first_plan_objective(), capped.first_plan_objective());
  EXPECT_EQ(capped.first_mirror_iterations(), cap);  // never meets the input step
  EXPECT_LT(stalled.first_mirror_iterations(), cap / 2);
  // The same 2-cycle (its two objectives differ by 3.3e-4 of either), and the lower of its two.
  const double j_capped = capped.first_mirror_objective(), j_stalled = stalled.first_mirror_objective();
  EXPECT_NEAR(j_stalled, j_capped, 1e-3 * j_capped);
  EXPECT_LE(j_stalled, j_capped);
  EXPECT_TRUE(capped.first_plan_mirrored());
  EXPECT_TRUE(stalled.first_plan_mirrored());
  EXPECT_EQ(stalled.controller().PlanObjective(preview), j_stalled);
  std::printf("mirror: %d iterations, objective %.6f (to the cap: %d, %.6f)\n", stalled.first_mirror_iterations(),
              j_stalled, capped.first_mirror_iterations(), j_capped);
}

// The paper battery's lateral doublet of 2 m/s^2, 3 s, on the 8.64 s horizon of --preset=two_plans (the
// default's grid with 60 coarse stages): one plan turns the wrist the way that cms_offline's start also
// finds, and tracks about three times worse than the other way (docs/gap.md, "Two plans"). The second
// plan finds the other way. SM on the ideal plant, no IMU noise (the felt error).
TEST(TwoPlans, OnTheLateralDoubletTheSecondPlanFindsTheBetterWayOfTurningTheWrist) {
  CmsParameters p = DefaultParameters();
  p.coarse_stages = 60;
  p.horizon = 156;
  const Recording reference = BatterySignal("f_y_doublet_A2_D3.h5", p.sample_time);
  ASSERT_GT(reference.size(), 0);
  const auto felt = [&](bool two_plans, ClosedLoopSummary* summary, Trajectory* run, bool parallel = false) {
    ClosedLoopOptions options;
    options.cycle.alternative.enabled = two_plans;
    options.cycle.alternative.parallel = parallel;
    options.cycle.alternative.preparation_wait = kNeverLateWait;
    options.plant.kind = PlantKind::kIdeal;
    options.plant.imu_force_noise = options.plant.imu_rate_noise = 0.0;
    *run = RunClosedLoop(p, reference, options, summary);
    return MeanOutputCost(p, *run, OutputSource::kMeasured);
  };
  ClosedLoopSummary one_summary, two_summary;
  Trajectory one_run, two_run;
  const double one = felt(false, &one_summary, &one_run);
  const double two = felt(true, &two_summary, &two_run);
  std::printf("felt error: one plan %.4g, two plans %.4g (%g exchanges, %g restarts)\n", one, two,
              two_run.numeric_attributes.at("alternative_swaps"), two_run.numeric_attributes.at("alternative_restarts"));
  // Measured 0.0823 against 0.0289: bound at half.
  EXPECT_LT(two, 0.5 * one);
  EXPECT_GT(two_run.numeric_attributes.at("alternative_swaps"), 0.0);
  for (const ClosedLoopSummary* s : {&one_summary, &two_summary}) {
    EXPECT_LE(s->max_limit_violation, kLimitTolerance);
    EXPECT_EQ(s->rti.fallbacks, 0);
    EXPECT_EQ(s->final_state, SupervisorState::kCueing);
  }
  // The second plan prepared on the worker thread: the same arithmetic, the same run to the last bit.
  ClosedLoopSummary parallel_summary;
  Trajectory parallel_run;
  const double parallel = felt(true, &parallel_summary, &parallel_run, /*parallel=*/true);
  EXPECT_EQ(parallel, two);
  EXPECT_EQ(parallel_run.q, two_run.q);
  EXPECT_EQ(parallel_run.u, two_run.u);
  EXPECT_EQ(parallel_run.numeric_attributes.at("alternative_swaps"),
            two_run.numeric_attributes.at("alternative_swaps"));
  EXPECT_EQ(parallel_run.numeric_attributes.at("alternative_late"), 0.0);
  // The second controller's QP iterations per step: at least one, and the same on either thread.
  EXPECT_GE(two_run.numeric_attributes.at("alternative_mean_qp_iterations"), 1.0);
  EXPECT_EQ(parallel_run.numeric_attributes.at("alternative_mean_qp_iterations"),
            two_run.numeric_attributes.at("alternative_mean_qp_iterations"));
}

// The study's lateral doublet of 4 m/s^2, 1 s, AM on the vibrating plant, on the default's grid: a few
// cycles after its first start on the mirror way the second plan's objective dips 2-6 % below the plan's
// for nine cycles, and never again by the margin. With one confirmation the plans are exchanged there
// and the robot turns the wrist the other way (tracking 0.01555 against one plan's 0.01682, the plant's
// IMU aligned by its delays, as cms_gap_study measures); with ten the lead is not taken and the motion is
// one plan's (docs/gap.md, "The exchange's confirmations"). With x0 taking the second plan's own
// vibration state after the exchange (what AfterAnExchangeTheVibrationStateIsTheRobots rules out) the
// exchanged run tracked 11 % worse than one plan. The runs start as plain RTI (the first plan one
// iteration from rest, rti.first_plan_max_iterations = 1): converged before the run, the first plan and
// its mirror are compared converged and the mirror is taken at the start (docs/online.md, "The first
// plan"), and no start on the mirror way is left to dip.
TEST(TwoPlans, ASmallLeadRightAfterAStartIsNotTaken) {
  CmsParameters p = DefaultParameters();
  p.coarse_stages = 60;
  p.horizon = 156;
  const Recording reference = BatterySignal("f_y_doublet_A4_D1.h5", p.sample_time);
  ASSERT_GT(reference.size(), 0);
  const auto felt = [&](bool two_plans, int confirmations, ClosedLoopSummary* summary) {
    ClosedLoopOptions options;
    options.model = ControllerModel::kAm;
    options.plant.kind = PlantKind::kVibration;
    options.plant.imu_force_noise = options.plant.imu_rate_noise = 0.0;
    options.cycle.alternative.enabled = two_plans;
    options.cycle.alternative.confirmations = confirmations;
    options.rti.first_plan_max_iterations = 1;
    const Trajectory run = RunClosedLoop(p, reference, options, summary);
    const PlantSimulator plant(p, options.plant, p.x_neutral());
    return MeanOutputCost(p, ImuAlignedWithReference(run, plant.delay_samples()), OutputSource::kMeasured);
  };
  constexpr int confirmations = 10;
  ClosedLoopSummary one_summary, first_summary, confirmed_summary;
  const double one = felt(false, confirmations, &one_summary);
  const double first = felt(true, 1, &first_summary);
  const double confirmed = felt(true, confirmations, &confirmed_summary);
  std::printf("tracking error: one plan %.5g, two plans exchanged at the first lower cycle %.5g, after %d %.5g\n",
              one, first, confirmations, confirmed);
  // One confirmation: the exchange is made, the motion another than one plan's.
  EXPECT_GT(std::abs(first - one), kSameWayTolerance * one);
  // Ten: not made, one plan's motion.
  EXPECT_LT(std::abs(confirmed - one), kSameWayTolerance * one);
  for (const ClosedLoopSummary* s : {&one_summary, &first_summary, &confirmed_summary}) {
    EXPECT_LE(s->max_limit_violation, kLimitTolerance);
    EXPECT_EQ(s->rti.fallbacks, 0);
    EXPECT_EQ(s->final_state, SupervisorState::kCueing);
  }
}

// The vibration state (AM) is not measured: x0 takes it from the plan, which predicted it from the commands
// sent. The second plan predicts the vibration of its own motion, which the robot does not make, so after
// an exchange x0 takes the state of the plan the commands came from, and the second plan steps from the
// plan's x0. On the battery's f_y pulse of 4 m/s^2, 3 s (AM, the vibrating plant, the default's two plans
// on one thread) the plans are exchanged in the first second; the controller's own output (its model at
// the plant's state with its vibration state) stays the plant's IMU, aligned by the plant's delays, to the
// level of runs without an exchange (RMS 0.0009 m/s^2 on f_y here; 0.0005-0.001 on the study's runs
// without one). With x0's vibration state from the plan taken (and the second plan stepped from its own)
// this run's f_y differed by 0.020 RMS and f_z by 0.014, decaying over 5 s with the arm's mode, and the
// lane change at 60 km/h tracked 4 % worse (docs/gap.md, "One plan on every reference"). The run starts
// as plain RTI (rti.first_plan_max_iterations = 1), which exchanges the plans while the robot moves;
// converged before the run, the two ways are compared at rest and the mirror is taken before the first
// command, where both plans have the same vibration state.
TEST(TwoPlans, AfterAnExchangeTheVibrationStateIsTheRobots) {
  constexpr double kModelMismatchBound = 0.003;  // [m/s^2], RMS of IMU - model output, each f channel
  const CmsParameters p = DefaultParameters();
  const Recording reference = BatterySignal("f_y_pulse_A4_D3.h5", p.sample_time);
  ASSERT_GT(reference.size(), 0);
  ClosedLoopOptions options;  // the default's two plans
  ASSERT_TRUE(options.cycle.alternative.enabled);
  options.cycle.alternative.parallel = false;  // the same commands, independent of the load
  options.rti.first_plan_max_iterations = 1;
  options.model = ControllerModel::kAm;
  options.plant.kind = PlantKind::kVibration;
  options.plant.imu_force_noise = options.plant.imu_rate_noise = 0.0;
  ClosedLoopSummary summary;
  const Trajectory run = RunClosedLoop(p, reference, options, &summary);
  EXPECT_LE(summary.max_limit_violation, kLimitTolerance);
  EXPECT_EQ(summary.rti.fallbacks, 0);
  ASSERT_GE(run.numeric_attributes.at("alternative_swaps"), 1.0) << "the case is exercised: an exchange";
  const PlantSimulator plant(p, options.plant, p.x_neutral());
  const std::array<int, kNy>& delay = plant.delay_samples();
  const int d_max = *std::max_element(delay.begin(), delay.end());
  const Eigen::Index n = run.time.size() - d_max;
  ASSERT_GT(n, 0);
  for (int c = 0; c < 3; ++c) {
    const Eigen::VectorXd difference = run.y_measured.col(c).segment(delay[c], n) - run.y_model.col(c).head(n);
    const double rms = std::sqrt(difference.squaredNorm() / static_cast<double>(n));
    std::printf("f channel %d: IMU - model output RMS %.5f\n", c, rms);
    EXPECT_LE(rms, kModelMismatchBound) << "channel " << c;
  }
}

// Two plans in parallel whose second plan is slowed to `slow_second` [s] per preparation, the preparation
// waiting for it up to `wait` [s], `cycles` cycles of a yaw and lateral cue with a pause of `pause` [s]
// after each (0: back to back); the commands, the longest preparation and the cycle's counts.
struct LateRun {
  std::vector<VecU> commands;
  double longest_preparation = 0.0;
  long late = 0, swaps = 0, restarts = 0, waits = 0;
};
// After each cycle: a pause of `pause` seconds; with `until_idle`, then also until the worker has ended
// its job (at most 5 s), so that a late job ends before the next cycle whatever the host's load.
LateRun RunWithASlowSecondPlan(bool two_plans, double wait, double slow_second, int cycles, double pause,
                               bool until_idle = false) {
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;
  ControlCycleOptions options;
  options.alternative.enabled = two_plans;
  options.alternative.parallel = true;
  options.alternative.preparation_wait = wait;
  ControlCycle<PlainStageModel> cycle(p, options, p.x_neutral());
  cycle.mutable_alternative().InjectIterationDelay(slow_second);
  PlantSimulator plant(p, PlantOptions(), p.x_neutral());
  std::vector<VecY> preview(p.horizon + 1);
  LateRun r;
  for (int i = 0; i < cycles; ++i) {
    const CycleOutput out = StepOnAWristCue(p, i, &cycle, &plant, &preview);
    r.longest_preparation = std::max(r.longest_preparation, cycle.last_preparation_time_s());
    EXPECT_EQ(out.rti_status, RtiStatus::kOk) << "sample " << i;
    r.commands.push_back(out.command.command_acceleration);
    std::this_thread::sleep_for(std::chrono::duration<double>(pause));
    if (until_idle) WaitUntilTheWorkerIsIdle(&cycle);
  }
  r.late = cycle.alternative_late();
  r.swaps = cycle.alternative_swaps();
  r.restarts = cycle.alternative_restarts();
  r.waits = cycle.alternative_waits();
  return r;
}

// A second plan on the worker thread that is never ready by the next step is never used:
// the commands are one plan's, bit for bit, and the preparation is not held up by it.
TEST(TwoPlans, ALateSecondPlanIsNotWaitedForAndNotUsed) {
  constexpr double kWait = 0.004;        // [s]
  constexpr double kSlowSecond = 0.030;  // [s]
  constexpr double kPause = 0.010;       // [s] after each cycle: about t_s
  constexpr int kCycles = 20;
  const LateRun one = RunWithASlowSecondPlan(false, kWait, kSlowSecond, kCycles, kPause);
  const LateRun two = RunWithASlowSecondPlan(true, kWait, kSlowSecond, kCycles, kPause);
  EXPECT_EQ(two.swaps, 0);
  // Every start is late; the cycles while it runs (two or three here) find the worker busy, run one
  // plan, and start it again on the mirror way once it is done.
  EXPECT_GE(two.late, 1);
  EXPECT_GE(two.restarts, 2);
  ASSERT_EQ(one.commands.size(), two.commands.size());
  for (std::size_t i = 0; i < one.commands.size(); ++i) EXPECT_EQ(one.commands[i], two.commands[i]) << "sample " << i;
  // Not waited for beyond the wait: the preparation ends within it plus the plan's own time, under the
  // 30 ms the second plan takes (15 ms under ThreadSanitizer, which slows everything).
  EXPECT_LT(two.longest_preparation, kSlowSecond) << "one plan's longest " << one.longest_preparation << " s";
}

// A second plan that is late but done by the next cycle takes the step it missed there and stays on
// its way: it is never started again (one start), however many preparations were late.
TEST(TwoPlans, ASecondPlanLateByLessThanACycleTakesTheStepItMissedAndKeepsItsWay) {
  // The plan's own preparation (a few tenths of a millisecond) never lasts as long as the second's, and
  // each cycle waits for the second's job to end before the next one begins.
  constexpr double kWait = 0.001;        // [s]
  constexpr double kSlowSecond = 0.020;  // [s]
  constexpr double kPause = 0.010;       // [s]
  constexpr int kCycles = 15;
  const LateRun one = RunWithASlowSecondPlan(false, kWait, kSlowSecond, kCycles, kPause);
  const LateRun two = RunWithASlowSecondPlan(true, kWait, kSlowSecond, kCycles, kPause, /*until_idle=*/true);
  // Every cycle but those that wait for a distinct mirror (the first, at rest) is late.
  EXPECT_GT(two.late, 0);
  EXPECT_EQ(two.late + two.waits, kCycles);
  EXPECT_EQ(two.restarts, 1);
  EXPECT_EQ(two.swaps, 0);
  ASSERT_EQ(one.commands.size(), two.commands.size());
  for (std::size_t i = 0; i < one.commands.size(); ++i) EXPECT_EQ(one.commands[i], two.commands[i]) << "sample " << i;
}

// A late job that ends while the plan is prepared in the next cycle is not lost: the second plan takes
// the step it missed right after the plan's preparation and goes on from there, on its way. Cycles in
// the live order (preparation, the rest of the cycle, step); one short cycle makes a job late, and
// from then on every job is late for its step (it starts after the plan's preparation) but done
// within the next one: one start on the mirror way in all.
TEST(TwoPlans, ALateJobDoneWithinThePlansNextPreparationTakesItsStepThereAndKeepsItsWay) {
  // A job started with the preparation ends 20 ms before the step (kSlowSecond < kSlowPlan + kRest);
  // after the short cycle it is 25 ms late for the step; one started after a preparation is 40 ms
  // late for the next step and done 20 ms before the end of the next preparation.
  constexpr double kSlowPlan = 0.060;    // [s] per preparation of the plan
  constexpr double kSlowSecond = 0.090;  // [s] per preparation of the second plan
  constexpr double kRest = 0.050;        // [s] from a preparation's end to the step
  constexpr double kShortRest = 0.005;   // [s] once
  constexpr int kShortCycle = 3;
  constexpr int kCycles = 10;
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;
  struct Run {
    std::vector<VecU> commands;
    long late = 0, restarts = 0, swaps = 0;
  };
  const auto run = [&](bool two_plans) {
    ControlCycleOptions options;
    options.alternative.enabled = two_plans;
    options.alternative.parallel = true;
    options.alternative.preparation_wait = 0.0;
    options.alternative.wait_for_distinct_mirror = false;  // started in the first cycle
    options.alternative.margin = 0.99;  // compared or not, never exchanged: the commands stay one plan's
    ControlCycle<PlainStageModel> cycle(p, options, p.x_neutral());
    cycle.controller().InjectIterationDelay(kSlowPlan);
    cycle.mutable_alternative().InjectIterationDelay(kSlowSecond);
    PlantSimulator plant(p, PlantOptions(), p.x_neutral());
    std::vector<VecY> preview(p.horizon + 1);
    Run r;
    for (int i = 0; i < kCycles; ++i) {
      FillWristCue(p, i, &preview);
      cycle.Prepare(&preview);
      std::this_thread::sleep_for(std::chrono::duration<double>(i == kShortCycle ? kShortRest : kRest));
      const CycleOutput out = StepOnThePlant(p, i, &cycle, &plant, &preview);
      EXPECT_EQ(out.rti_status, RtiStatus::kOk) << "sample " << i;
      r.commands.push_back(out.command.command_acceleration);
    }
    r.late = cycle.alternative_late();
    r.restarts = cycle.alternative_restarts();
    r.swaps = cycle.alternative_swaps();
    return r;
  };
  const Run one = run(false);
  const Run two = run(true);
  std::printf("late %ld of %d cycles, starts on the mirror way %ld\n", two.late, kCycles, two.restarts);
  EXPECT_GE(two.late, kCycles - 1 - kShortCycle);  // from the short cycle on (a loaded host: more)
  EXPECT_EQ(two.restarts, 1);
  EXPECT_EQ(two.swaps, 0);
  ASSERT_EQ(one.commands.size(), two.commands.size());
  for (std::size_t i = 0; i < one.commands.size(); ++i) EXPECT_EQ(one.commands[i], two.commands[i]) << "sample " << i;
}

// With no wait in the preparation, a parallel second plan that is ready by the next step is compared
// there, before its feedback: the run is the one-thread run of two plans to the last bit, exchanges
// included, and the preparation takes the plan's time only.
TEST(TwoPlans, ASecondPlanReadyByTheNextStepIsComparedThereAsOnOneThread) {
  constexpr double kSlowSecond = 0.003;  // [s] per preparation of the second plan
  constexpr int kCycles = 120;
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;
  struct Run {
    std::vector<VecU> commands;
    long swaps = 0, swaps_in_step = 0, late = 0;
    double shortest_preparation = 1e300, longest_exchange = 0.0;
  };
  const auto run = [&](bool parallel) {
    ControlCycleOptions options;
    options.alternative.enabled = true;
    options.alternative.parallel = parallel;
    options.alternative.preparation_wait = 0.0;
    options.alternative.wait_for_distinct_mirror = false;  // compared in every cycle
    options.alternative.margin = 0.0;                      // exchanges on this cue
    ControlCycle<PlainStageModel> cycle(p, options, p.x_neutral());
    cycle.mutable_alternative().InjectIterationDelay(kSlowSecond);
    PlantSimulator plant(p, PlantOptions(), p.x_neutral());
    std::vector<VecY> preview(p.horizon + 1);
    Run r;
    for (int i = 0; i < kCycles; ++i) {
      FillWristCue(p, i, &preview);
      cycle.Prepare(&preview);
      r.shortest_preparation = std::min(r.shortest_preparation, cycle.last_preparation_time_s());
      WaitUntilTheWorkerIsIdle(&cycle);  // the rest of the cycle: the worker ends its job
      const long swaps = cycle.alternative_swaps();
      const CycleOutput out = StepOnThePlant(p, i, &cycle, &plant, &preview);
      EXPECT_EQ(out.rti_status, RtiStatus::kOk) << "sample " << i;
      r.swaps_in_step += cycle.alternative_swaps() - swaps;
      r.longest_exchange = std::max(r.longest_exchange, cycle.last_exchange_time_s());
      r.commands.push_back(out.command.command_acceleration);
    }
    r.swaps = cycle.alternative_swaps();
    r.late = cycle.alternative_late();
    return r;
  };
  const Run one_thread = run(false);
  const Run parallel = run(true);
  std::printf("exchanges %ld (%ld of them in the step), shortest preparation %.2f ms (one thread %.2f ms), "
              "longest comparison in the step %.3f ms\n", parallel.swaps, parallel.swaps_in_step,
              1e3 * parallel.shortest_preparation, 1e3 * one_thread.shortest_preparation,
              1e3 * parallel.longest_exchange);
  EXPECT_EQ(parallel.late, 0);
  EXPECT_GT(one_thread.swaps, 0);
  EXPECT_EQ(parallel.swaps, one_thread.swaps);
  EXPECT_EQ(one_thread.swaps_in_step, 0);  // one thread: compared in the preparation
  EXPECT_GT(parallel.swaps_in_step, 0);    // the slowed second plan is compared in the step
  ASSERT_EQ(parallel.commands.size(), one_thread.commands.size());
  for (std::size_t i = 0; i < parallel.commands.size(); ++i) {
    EXPECT_EQ(parallel.commands[i], one_thread.commands[i]) << "sample " << i;
  }
  // The preparation did not wait for the second plan: some of its preparations were shorter than the
  // second plan's injected delay alone (all are, on an idle machine); the step timed its comparison.
  EXPECT_LT(parallel.shortest_preparation, kSlowSecond);
  EXPECT_GE(one_thread.shortest_preparation, kSlowSecond);
  EXPECT_GT(parallel.longest_exchange, 0.0);
}

// An exchange on a small lead waits for `confirmations` compared cycles in a row in which the second
// plan's objective of eq. (11) is lower than the plan's by the margin, counted afresh after every start
// on the mirror way, and comes at the last of them; a lead of `immediate_margin` is taken at once. The
// objectives are recomputed here after each preparation, with the same function and data as the
// cycle's comparison (one thread: no deadline).
TEST(TwoPlans, AnExchangeOnASmallLeadWaitsForTheConfirmationsInARow) {
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;
  struct Counts {
    long swaps = 0, immediate = 0, confirmed = 0, longest_lower_kept = 0;
  };
  const auto run = [&](int confirmations, double immediate_margin) {
    ControlCycleOptions options;
    options.alternative.enabled = true;
    options.alternative.parallel = false;
    options.alternative.wait_for_distinct_mirror = false;  // compared in every cycle
    options.alternative.margin = 0.0;
    options.alternative.immediate_margin = immediate_margin;
    options.alternative.check_interval = 7;
    options.alternative.confirmations = confirmations;
    ControlCycle<PlainStageModel> cycle(p, options, p.x_neutral());
    PlantSimulator plant(p, PlantOptions(), p.x_neutral());
    std::vector<VecY> preview(p.horizon + 1);
    Counts c;
    long lower_in_a_row = 0;
    for (int i = 0; i < 400; ++i) {
      FillWristCue(p, i, &preview);
      const long swaps = cycle.alternative_swaps(), restarts = cycle.alternative_restarts();
      cycle.Prepare(&preview);
      const bool swapped = cycle.alternative_swaps() > swaps;
      if (cycle.alternative_restarts() > restarts) lower_in_a_row = 0;
      // After an exchange the plan is the former second plan.
      const double j_plan = cycle.controller().PlanObjective(preview);
      const double j_second = cycle.alternative().PlanObjective(preview);
      const double lead = swapped ? 1.0 - j_plan / j_second : 1.0 - j_second / j_plan;
      lower_in_a_row = lead > 0.0 ? lower_in_a_row + 1 : 0;
      const bool far = lead > immediate_margin;
      EXPECT_EQ(swapped, far || lower_in_a_row >= confirmations)
          << "sample " << i << ": lead " << lead << ", " << lower_in_a_row << " lower in a row";
      if (swapped) {
        ++(far ? c.immediate : c.confirmed);
        lower_in_a_row = 0;
      }
      c.longest_lower_kept = std::max(c.longest_lower_kept, lower_in_a_row);
      const CycleOutput out = StepOnThePlant(p, i, &cycle, &plant, &preview);
      EXPECT_EQ(out.rti_status, RtiStatus::kOk) << "sample " << i;
    }
    c.swaps = cycle.alternative_swaps();
    return c;
  };
  const Counts one = run(1, 0.5);
  const Counts three = run(3, kImmediateLead);
  std::printf("exchanges: %ld at the first lower cycle; with three confirmations %ld (%ld at once, %ld confirmed, "
              "longest lower run kept %ld)\n", one.swaps, three.swaps, three.immediate, three.confirmed,
              three.longest_lower_kept);
  // Every path ran: exchanges at once, confirmed ones, and lower cycles that did not exchange.
  EXPECT_GT(one.swaps, 0);
  EXPECT_EQ(one.longest_lower_kept, 0);
  EXPECT_GT(three.immediate, 0);
  EXPECT_GT(three.confirmed, 0);
  EXPECT_GE(three.longest_lower_kept, 1);
}
}  // namespace
}  // namespace cms
