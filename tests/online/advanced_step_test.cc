// The advanced step (FeedbackPhase::kPredictor, docs/online.md "Advanced-step feedback"): the solver's
// tangential predictor against re-solved QPs, the predictor controller against the paper's RTI on the
// same steps and in closed loop, and no allocation in its preparation and feedback.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "core/kinematics.h"
#include "io/imu_import.h"
#include "io/synthetic.h"
#include "online/closed_loop.h"
#include "online/rti_controller.h"
#include "online/stage_cost.h"
#include "tests/common/allocation_counter.h"
#include "tests/common/recording_util.h"

namespace cms {
namespace {

using cms::testing::FirstSeconds;

// The plant follows the commands exactly; the limits hold to rounding.
constexpr double kLimitTolerance = 1e-9;
// QP tolerances for the sensitivity checks: tight, so that the first-order prediction is compared
// with solutions, not with solver noise.
constexpr double kTightQpTolerance = 1e-10;
// Relative error of the tangential predictor within one active set.
constexpr double kPredictionTolerance = 0.02;

RtiOptions TightOptions(FeedbackPhase phase) {
  RtiOptions o;
  o.qp.tol_stationarity = o.qp.tol_equality = o.qp.tol_inequality = o.qp.tol_complementarity =
      kTightQpTolerance;
  o.qp.max_iterations = 100;
  o.feedback_phase = phase;
  return o;
}

// A reference that makes the controller move: a 3 m/s^2 lateral step from stage 5 on.
std::vector<VecY> StepReference(const CmsParameters& p) {
  std::vector<VecY> ref(p.horizon + 1, InertialOutput(p, p.x_neutral(), VecU::Zero()));
  for (int k = 5; k <= p.horizon; ++k) ref[k][1] += 3.0;
  return ref;
}

// The first input of a freshly prepared controller's QP for initial state x0 and reference ref.
template <typename Model>
VecU SolvedFirstInput(const CmsParameters& p, const typename Model::State& x0,
                      const std::vector<VecY>& ref) {
  RtiController<Model> c(p, TightOptions(FeedbackPhase::kQp));
  c.Prepare();
  c.Feedback(x0, ref);
  EXPECT_EQ(c.last_step().status, RtiStatus::kOk);
  return c.qp_solution().u[0];
}

// The tangential predictor: du_0 for a change of x_0 and of the gradients (as a reference change
// makes) is the difference of two solved QPs, for changes too small to change the active set.
template <typename Model>
void CheckTangentialPredictor() {
  CmsParameters p = DefaultParameters();
  p.horizon = 30;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  using State = typename Model::State;
  State x0 = State::Zero();
  x0.template head<kNx>() = p.x_neutral();
  const std::vector<VecY> ref = StepReference(p);
  RtiController<Model> c(p, TightOptions(FeedbackPhase::kQp));
  c.Prepare();
  c.Feedback(x0, ref);
  ASSERT_EQ(c.last_step().status, RtiStatus::kOk);
  // The QP's data are those of the solve: reuse them for the predictor.
  qp::RiccatiIpmSolver<Model::kStateSize, kNu> solver(p.horizon, TightOptions(FeedbackPhase::kQp).qp);
  auto qp = c.qp();
  typename RtiController<Model>::QpSolution sol(p.horizon);
  ASSERT_EQ(solver.Solve(qp, &sol), qp::SolverStatus::kSolved);
  const VecU u0 = sol.u[0];

  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  // Small against each axis' range and velocity limit, so that the active set stays (axis 7's
  // v_max is 0.01 m/s).
  State direction = State::Zero();
  for (int i = 0; i < kNumAxes; ++i) {
    direction[i] = normal(rng) * 1e-4 * (p.limits.q_max[i] - p.limits.q_min[i]);
    direction[kNumAxes + i] = normal(rng) * 1e-4 * p.limits.v_max[i];
  }
  double r_scale = 0.0;
  for (int k = 0; k < p.horizon; ++k) r_scale = std::max(r_scale, qp.r[k].cwiseAbs().maxCoeff());
  std::vector<typename qp::OcpQp<Model::kStateSize, kNu>::StateVector> dq(p.horizon + 1);
  std::vector<VecU> dr(p.horizon);
  for (auto& v : dq) v.setZero();
  for (auto& v : dr) v.setZero();
  for (const double scale : {1.0, 0.5}) {
    // Perturb x_0 and the gradients (as a reference change would), re-solve, compare.
    auto moved = qp;
    const State dx0 = scale * direction;
    moved.FixInitialState(qp.x_lower[0] + dx0);
    for (int k = 0; k < p.horizon; ++k) {
      dr[k] = scale * 1e-4 * r_scale * VecU::Constant(std::sin(k));
      moved.r[k] += dr[k];
    }
    typename RtiController<Model>::QpSolution moved_sol(p.horizon);
    qp::RiccatiIpmSolver<Model::kStateSize, kNu> fresh(p.horizon, TightOptions(FeedbackPhase::kQp).qp);
    ASSERT_EQ(fresh.Solve(moved, &moved_sol), qp::SolverStatus::kSolved);
    VecU du0;
    ASSERT_TRUE(solver.PredictInitialInput(qp, dx0, &dq, &dr, &du0));
    const VecU actual = moved_sol.u[0] - u0;
    const double error = (du0 - actual).norm();
    // Within the active set the QP's solution is affine in (x_0, q, r): the prediction is exact up to
    // the barrier's smoothing and the solver's accuracy (~1e-7 here against changes of ~1e-4).
    EXPECT_LT(error, kPredictionTolerance * actual.norm())
        << "scale " << scale << " predicted " << du0.transpose() << " actual " << actual.transpose();
  }
}

TEST(TangentialPredictor, MatchesResolvedQpsToFirstOrderSm) { CheckTangentialPredictor<PlainStageModel>(); }
TEST(TangentialPredictor, MatchesResolvedQpsToFirstOrderAm) {
  CheckTangentialPredictor<AugmentedStageModel>();
}

TEST(TangentialPredictor, RefusesWithoutAFactorisation) {
  CmsParameters p = DefaultParameters();
  p.horizon = 10;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  qp::RiccatiIpmSolver<kNx, kNu> solver(p.horizon);
  qp::OcpQp<kNx, kNu> qp(p.horizon);
  VecU du0 = VecU::Constant(3.0);
  EXPECT_FALSE(solver.PredictInitialInput(qp, VecX::Zero(), nullptr, nullptr, &du0));
  EXPECT_EQ(du0, VecU::Constant(3.0));
}

// With the predicted state and reference equal to the feedback's, the advanced step solves the very
// QP the paper's RTI solves, one phase earlier: the commands agree to the solver's tolerance.
TEST(AdvancedStep, EqualsThePapersRtiWhenThePredictionIsExact) {
  CmsParameters p = DefaultParameters();
  p.horizon = 30;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  const std::vector<VecY> ref = StepReference(p);
  SmRtiController rti(p, TightOptions(FeedbackPhase::kQp));
  SmRtiController advanced(p, TightOptions(FeedbackPhase::kPredictor));
  VecX x = p.x_neutral();
  for (int step = 0; step < 20; ++step) {
    rti.Prepare();
    advanced.Prepare(x, ref);
    const RtiCommand a = rti.Feedback(x, ref);
    const RtiCommand b = advanced.Feedback(x, ref);
    ASSERT_EQ(b.increment.size(), a.increment.size());
    EXPECT_TRUE(advanced.last_step().predicted);
    EXPECT_LT((a.increment - b.increment).cwiseAbs().maxCoeff(), 1e-9) << "step " << step;
    x << x.head<kNumAxes>() + a.increment, a.increment / p.sample_time;
  }
}

// A measurement off the prediction: the corrected command is the re-solved one to first order, much
// closer than the uncorrected prepared solution.
TEST(AdvancedStep, CorrectsTheCommandForTheEstimate) {
  CmsParameters p = DefaultParameters();
  p.horizon = 30;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  const std::vector<VecY> ref = StepReference(p);
  VecX predicted = p.x_neutral();
  VecX estimate = predicted;
  estimate.segment<kNumAxes>(kNumAxes) += VecAxes::Constant(2e-3);  // 2 mm/s off on every axis
  SmRtiController rti(p, TightOptions(FeedbackPhase::kQp));
  rti.Prepare();
  const RtiCommand exact = rti.Feedback(estimate, ref);
  SmRtiController uncorrected(p, TightOptions(FeedbackPhase::kQp));
  uncorrected.Prepare();
  const RtiCommand stale = uncorrected.Feedback(predicted, ref);
  SmRtiController advanced(p, TightOptions(FeedbackPhase::kPredictor));
  advanced.Prepare(predicted, ref);
  const RtiCommand corrected = advanced.Feedback(estimate, ref);
  ASSERT_TRUE(advanced.last_step().predicted);
  const double error = (corrected.command_acceleration - exact.command_acceleration).norm();
  const double stale_error = (stale.command_acceleration - exact.command_acceleration).norm();
  EXPECT_LT(error, 0.05 * stale_error) << "corrected " << error << " uncorrected " << stale_error;
}

// A change of the weights between preparation and feedback (the supervisor switched the tracking
// mode) invalidates the prediction: the feedback solves the QP itself.
TEST(AdvancedStep, SolvesInTheFeedbackWhenThePredictionIsStale) {
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  const std::vector<VecY> ref = StepReference(p);
  SmRtiController advanced(p, TightOptions(FeedbackPhase::kPredictor));
  advanced.Prepare(p.x_neutral(), ref);
  advanced.SetTrackingMode(TrackingMode::kState);
  advanced.Feedback(p.x_neutral(), ref);
  EXPECT_FALSE(advanced.last_step().predicted);
  EXPECT_EQ(advanced.last_step().status, RtiStatus::kOk);
}

template <typename Model>
void CheckNoAllocation() {
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  const std::vector<VecY> ref = StepReference(p);
  std::vector<VecY> moved = ref;
  moved[3][0] += 0.1;  // a changed reference takes the sweep
  RtiOptions o;
  o.feedback_phase = FeedbackPhase::kPredictor;
  RtiController<Model> c(p, o);
  typename Model::State x = Model::State::Zero();
  x.template head<kNx>() = p.x_neutral();
  VecX axes = p.x_neutral();
  c.Prepare(axes, ref);
  c.Feedback(x, ref);
  cms::testing::AllocationGuard guard;
  for (int step = 0; step < 10; ++step) {
    c.Prepare(axes, ref);
    c.Feedback(x, step % 2 == 0 ? ref : moved);
  }
  EXPECT_EQ(guard.allocations(), 0) << guard.Report();
  EXPECT_TRUE(c.last_step().predicted);
}

TEST(AdvancedStep, DoesNotAllocateSm) { CheckNoAllocation<PlainStageModel>(); }
TEST(AdvancedStep, DoesNotAllocateAm) { CheckNoAllocation<AugmentedStageModel>(); }

// In closed loop with the default sensor noise, SM on the ideal and AM on the vibrating plant: the
// advanced step's cost is the paper's RTI's (within 1 %), no fallback, every limit held.
TEST(AdvancedStep, ClosedLoopCostEqualsThePapersRti) {
  const CmsParameters p = DefaultParameters();
  const Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 8.0);
  for (const auto& [model, plant] : {std::pair(ControllerModel::kSm, PlantKind::kIdeal),
                                     std::pair(ControllerModel::kAm, PlantKind::kVibration)}) {
    {
      double cost[2];
      for (int phase = 0; phase < 2; ++phase) {
        ClosedLoopOptions options;
        options.model = model;
        options.plant.kind = plant;
        options.rti.feedback_phase = phase == 0 ? FeedbackPhase::kQp : FeedbackPhase::kPredictor;
        options.cycle.alternative.enabled = false;  // one plan each: the feedback phases compared alone
        ClosedLoopSummary summary;
        const Trajectory run = RunClosedLoop(p, reference, options, &summary);
        EXPECT_LE(summary.max_limit_violation, kLimitTolerance);
        EXPECT_EQ(summary.rti.fallbacks, 0);
        cost[phase] = MeanStageCost(p, run, p.x_neutral());
      }
      EXPECT_NEAR(cost[1], cost[0], 0.01 * cost[0])
          << ToString(model) << " plant " << ToString(plant) << ": RTI " << cost[0]
          << " advanced step " << cost[1];
    }
  }
}

}  // namespace
}  // namespace cms

namespace cms {
namespace {

// The deadline-aware preparation on a slow machine (every Gauss-Newton iteration takes >= 4 ms): with a
// 6 ms budget a second iteration (it would end past 8 ms) never starts, with a long budget all three
// run; the feedback uses the prediction either way.
TEST(AdvancedStep, FurtherIterationsStartOnlyWithinTheBudget) {
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  const std::vector<VecY> ref = StepReference(p);
  for (const double budget : {0.006, 1.0}) {
    RtiOptions o;
    o.feedback_phase = FeedbackPhase::kPredictor;
    o.max_sqp_iterations = 3;
    o.preparation_budget_s = budget;
    SmRtiController c(p, o);
    c.InjectIterationDelay(0.004);
    for (int step = 0; step < 3; ++step) {
      c.Prepare(p.x_neutral(), ref);
      c.Feedback(p.x_neutral(), ref);
      ASSERT_TRUE(c.last_step().predicted);
      EXPECT_EQ(c.last_step().sqp_iterations, budget < 0.01 ? 1 : 3) << "budget " << budget;
      EXPECT_EQ(c.last_step().status, RtiStatus::kOk);
    }
  }
}

}  // namespace
}  // namespace cms
