// Fault tolerance of the online controller: every injectable fault at several times, in SM and AM runs,
// keeps the plant's motion within Table II (checked on the plant's rows, independently of the safety
// filter) and ends in the expected supervisor state; the control cycle never allocates; a soak of 10^6
// cycles with random faults; a failed QP's dump replays to the same status; cms_online's fault flags.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "io/h5_util.h"
#include "io/imu_import.h"
#include "online/closed_loop.h"
#include "online/control_cycle.h"
#include "online/plant.h"
#include "online/qp/qp_hdf5.h"
#include "online/qp/riccati_ipm_solver.h"
#include "online/stage_cost.h"
#include "tests/common/recording_util.h"
#include "tests/common/allocation_counter.h"
#include "tests/common/run_command.h"

namespace cms {
namespace {

using cms::testing::FirstSeconds;

// The plant follows the commands exactly; the limits hold to rounding.
constexpr double kLimitTolerance = 1e-9;
// Rest at the end of a fault stop: the braking law ends in an exact zero velocity.
constexpr double kRestTolerance = 1e-9;


// Largest excursion of a run's plant motion beyond Table II, from the rows alone: positions,
// velocities, applied accelerations, and the velocity implied by consecutive positions.
double WorstExcursion(const CmsParameters& p, const Trajectory& run) {
  const AxisLimits& lim = p.limits;
  double worst = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < run.q.rows(); ++i) {
    for (int a = 0; a < kNumAxes; ++a) {
      worst = std::max({worst, run.q(i, a) - lim.q_max[a], lim.q_min[a] - run.q(i, a),
                        std::abs(run.v(i, a)) - lim.v_max[a], std::abs(run.u(i, a)) - lim.u_max[a]});
      if (i > 0) {
        const double v = (run.q(i, a) - run.q(i - 1, a)) / p.sample_time;
        worst = std::max(worst, std::abs(v) - lim.v_max[a] - 1e-9);
      }
    }
  }
  if (!run.q.allFinite() || !run.v.allFinite() || !run.u.allFinite()) {
    return std::numeric_limits<double>::infinity();
  }
  return worst;
}

struct FaultCase {
  FaultKind kind;
  int count;
  SupervisorState expected;
  TransitionReason reason;  // of the first transition, kNone if none
};

// Each kind below and above its threshold (3 QP failures, 3 rejected measurements, 0.2 s of stale
// reference = 16.7 samples).
const FaultCase kCases[] = {
    {FaultKind::kNanMeasurement, 1, SupervisorState::kCueing, TransitionReason::kNone},
    {FaultKind::kNanMeasurement, 3, SupervisorState::kCueing, TransitionReason::kNone},
    {FaultKind::kNanMeasurement, 4, SupervisorState::kFaultHold, TransitionReason::kMeasurementRejected},
    {FaultKind::kMeasurementJump, 2, SupervisorState::kCueing, TransitionReason::kNone},
    {FaultKind::kMeasurementJump, 40, SupervisorState::kFaultHold, TransitionReason::kMeasurementRejected},
    {FaultKind::kQpFailure, 2, SupervisorState::kCueing, TransitionReason::kNone},
    {FaultKind::kQpFailure, 3, SupervisorState::kFaultHold, TransitionReason::kQpFailures},
    {FaultKind::kNonFiniteSolution, 1, SupervisorState::kCueing, TransitionReason::kNone},
    {FaultKind::kStaleReference, 10, SupervisorState::kCueing, TransitionReason::kNone},
    {FaultKind::kStaleReference, 40, SupervisorState::kWashout, TransitionReason::kReferenceStale},
};

class FaultsInClosedLoop : public ::testing::TestWithParam<ControllerModel> {};

TEST_P(FaultsInClosedLoop, EveryFaultKeepsTheLimitsAndEndsInTheExpectedState) {
  const CmsParameters p = DefaultParameters();
  const Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 5.0);
  for (const FaultCase& c : kCases) {
    for (double time : {0.6, 2.5, 4.2}) {
      ClosedLoopOptions options;
      options.model = GetParam();
      options.plant.kind = GetParam() == ControllerModel::kAm ? PlantKind::kVibration : PlantKind::kIdeal;
      // QP failures with one plan: with two, the second plan's accepted QP stands in for a refused one
      // (TwoPlans.TheSecondPlanStandsInForARefusedQpAndBothRefusedFallBack).
      if (c.kind == FaultKind::kQpFailure) options.cycle.alternative.enabled = false;
      FaultInjection f;
      f.kind = c.kind;
      f.step = static_cast<int>(std::lround(time / p.sample_time));
      f.count = c.count;
      options.faults = {f};
      ClosedLoopSummary summary;
      const Trajectory run = RunClosedLoop(p, reference, options, &summary);
      const std::string what = std::string(ToString(c.kind)) + " x" + std::to_string(c.count) + " at " +
                               std::to_string(time) + " s";
      EXPECT_LE(WorstExcursion(p, run), kLimitTolerance) << what;
      EXPECT_LE(summary.max_limit_violation, kLimitTolerance) << what;
      // A washout that started late may still be on its way at the end of the recording.
      if (c.expected == SupervisorState::kWashout) {
        EXPECT_TRUE(summary.final_state == SupervisorState::kWashout ||
                    summary.final_state == SupervisorState::kHold)
            << what << ": " << ToString(summary.final_state);
      } else if (c.expected == SupervisorState::kFaultHold && time > 4.0) {
        EXPECT_TRUE(IsFault(summary.final_state)) << what << ": " << ToString(summary.final_state);
      } else {
        EXPECT_EQ(summary.final_state, c.expected) << what << ": " << ToString(summary.final_state);
      }
      if (c.reason == TransitionReason::kNone) {
        EXPECT_TRUE(summary.transitions.empty()) << what;
      } else {
        ASSERT_FALSE(summary.transitions.empty()) << what;
        EXPECT_EQ(summary.transitions[0].reason, c.reason) << what;
        EXPECT_GE(summary.transitions[0].time, time - 1e-9) << what;
      }
      if (summary.final_state == SupervisorState::kFaultHold) {
        // At rest, and holding: the last rows do not move.
        EXPECT_LE(run.v.bottomRows(1).cwiseAbs().maxCoeff(), kRestTolerance) << what;
        EXPECT_EQ(run.status.rfind("fault_stop", 0), 0u) << what << ": " << run.status;
      }
      if (c.kind == FaultKind::kNanMeasurement || c.kind == FaultKind::kMeasurementJump) {
        EXPECT_GE(summary.measurements_replaced, std::min(c.count, 4)) << what;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(SmAndAm, FaultsInClosedLoop,
                         ::testing::Values(ControllerModel::kSm, ControllerModel::kAm),
                         [](const auto& info) { return std::string(ToString(info.param)); });

TEST(FaultTolerance, ASingleNanMeasurementIsAbsorbedAndTrackingResumes) {
  const CmsParameters p = DefaultParameters();
  const Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 8.0);
  ClosedLoopOptions options;
  ClosedLoopSummary clean_summary, nan_summary;
  const Trajectory clean = RunClosedLoop(p, reference, options, &clean_summary);
  options.faults = {{FaultKind::kNanMeasurement, 300, 1}};
  const Trajectory with_nan = RunClosedLoop(p, reference, options, &nan_summary);
  EXPECT_EQ(nan_summary.final_state, SupervisorState::kCueing);
  EXPECT_EQ(nan_summary.measurements_replaced, 1);
  EXPECT_EQ(nan_summary.rti.fallbacks, 0);
  EXPECT_TRUE(with_nan.q.allFinite() && with_nan.u.allFinite() && with_nan.y_model.allFinite());
  const double cost_clean = MeanStageCost(p, clean, p.x_neutral());
  const double cost_nan = MeanStageCost(p, with_nan, p.x_neutral());
  EXPECT_LT(cost_nan, 1.02 * cost_clean) << cost_nan << " vs " << cost_clean;
  // The motion after the fault is back on the clean run's (the noise sequences are the same).
  EXPECT_LT((with_nan.q.bottomRows(100) - clean.q.bottomRows(100)).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(FaultTolerance, ThreeQpFailuresInARowEndAtRest) {
  const CmsParameters p = DefaultParameters();
  const Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 6.0);
  ClosedLoopOptions options;
  options.model = ControllerModel::kAm;
  options.plant.kind = PlantKind::kVibration;
  options.cycle.alternative.enabled = false;  // one plan: nothing stands in for its refused QPs
  options.faults = {{FaultKind::kQpFailure, 200, 3}};
  ClosedLoopSummary summary;
  const Trajectory run = RunClosedLoop(p, reference, options, &summary);
  ASSERT_EQ(summary.transitions.size(), 2u);
  EXPECT_EQ(summary.transitions[0].to, SupervisorState::kFaultBraking);
  EXPECT_EQ(summary.transitions[0].reason, TransitionReason::kQpFailures);
  EXPECT_NEAR(summary.transitions[0].time, reference.time[202], 1e-12);
  EXPECT_EQ(summary.transitions[1].to, SupervisorState::kFaultHold);
  EXPECT_EQ(summary.final_state, SupervisorState::kFaultHold);
  // From the rest transition on, nothing moves.
  int rest_row = 0;
  while (rest_row < run.time.size() && run.time[rest_row] < summary.transitions[1].time) ++rest_row;
  ASSERT_LT(rest_row + 1, run.time.size());
  for (int i = rest_row + 1; i < run.time.size(); ++i) {
    EXPECT_LE(run.v.row(i).cwiseAbs().maxCoeff(), kRestTolerance) << "row " << i;
    EXPECT_EQ(run.q.row(i), run.q.row(rest_row + 1)) << "row " << i;
  }
  EXPECT_LE(WorstExcursion(p, run), kLimitTolerance);
}

template <typename Model>
void ExpectCycleNeverAllocates() {
  CmsParameters p = DefaultParameters();
  p.horizon = 20;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  ControlCycleOptions options;
  ControlCycle<Model> cycle(p, options, p.x_neutral());
  PlantOptions plant_options;
  PlantSimulator plant(p, plant_options, p.x_neutral());
  VecY rest;
  rest << p.rest_specific_force(), Vec3::Zero();
  std::vector<VecY> preview(p.horizon + 1, rest);
  preview[3][1] = 1.0;
  CycleInput in;
  in.preview = &preview;
  const auto step = [&](int i, bool nan) {
    cycle.Prepare();
    const PlantMeasurement m = plant.Measure();
    in.time = i * p.sample_time;
    in.q_measured = m.q;
    in.v_measured_axes_0_7 = m.v_axes_0_7;
    if (nan) in.q_measured[2] = std::numeric_limits<double>::quiet_NaN();
    const CycleOutput out = cycle.Step(in);
    plant.Step(out.command.increment);
  };
  for (int i = 0; i < 5; ++i) step(i, false);  // warm up
  testing::AllocationGuard guard;
  for (int i = 5; i < 15; ++i) step(i, false);
  for (int i = 15; i < 20; ++i) step(i, true);  // rejected measurements, then a fault: braking
  for (int i = 20; i < 200; ++i) step(i, false);
  const long allocations = guard.allocations();
  EXPECT_EQ(allocations, 0) << guard.Report();
  EXPECT_EQ(cycle.supervisor().state(), SupervisorState::kFaultHold);
}

TEST(ControlCycle, PrepareAndStepNeverAllocateSm) { ExpectCycleNeverAllocates<PlainStageModel>(); }
TEST(ControlCycle, PrepareAndStepNeverAllocateAm) { ExpectCycleNeverAllocates<AugmentedStageModel>(); }

TEST(ControlCycle, NonFiniteReferenceIsAFaultAndNeverReachesTheSolver) {
  const CmsParameters p = DefaultParameters();
  SmControlCycle cycle(p, ControlCycleOptions(), p.x_neutral());
  VecY rest;
  rest << p.rest_specific_force(), Vec3::Zero();
  std::vector<VecY> preview(p.horizon + 1, rest);
  preview[p.horizon][4] = std::numeric_limits<double>::quiet_NaN();
  CycleInput in;
  in.q_measured = p.q_neutral;
  in.preview = &preview;
  cycle.Prepare();
  const CycleOutput out = cycle.Step(in);
  ASSERT_GE(cycle.supervisor().num_transitions(), 1);
  EXPECT_EQ(cycle.supervisor().transitions()[0].reason, TransitionReason::kNonFiniteInput);
  EXPECT_EQ(cycle.supervisor().fault_reason(), TransitionReason::kNonFiniteInput);
  EXPECT_FALSE(out.qp_ran);
  EXPECT_EQ(cycle.controller().qp_summary().status, qp::SolverStatus::kNotSolved);
  EXPECT_TRUE(out.command.increment.allFinite());
}

TEST(ControlCycle, StartupFromAPoseNearTheLimitsReachesNeutralThenCues) {
  // The default grid (12 ms stages near the present) from a start at the cabin rail's end (axis 7 at
  // q_min): the QP stays feasible (docs/online.md, "The stage grid").
  const CmsParameters p = DefaultParameters();
  ControlCycleOptions options;
  options.initial_state = SupervisorState::kStartup;
  VecX x0 = p.x_neutral();
  // Anywhere within the limits: the rail near its end, the arm off its neutral pose.
  x0[0] = p.limits.q_max[0] - 1e-3;
  x0[1] = 0.3;
  x0[3] = p.limits.q_min[3] + 0.01;
  x0[7] = p.limits.q_min[7];
  SmControlCycle cycle(p, options, x0);
  PlantOptions plant_options;
  PlantSimulator plant(p, plant_options, x0);
  VecY rest;
  rest << p.rest_specific_force(), Vec3::Zero();
  std::vector<VecY> preview(p.horizon + 1, rest);
  CycleInput in;
  in.preview = &preview;
  const int max_steps = static_cast<int>(60.0 / p.sample_time);
  int step = 0;
  double worst = -1.0;
  for (; step < max_steps && cycle.supervisor().state() == SupervisorState::kStartup; ++step) {
    cycle.Prepare();
    const PlantMeasurement m = plant.Measure();
    in.time = step * p.sample_time;
    in.q_measured = m.q;
    in.v_measured_axes_0_7 = m.v_axes_0_7;
    const CycleOutput out = cycle.Step(in);
    const VecU u = plant.Step(out.command.increment);
    const VecX& x = plant.state();
    for (int a = 0; a < kNumAxes; ++a) {
      worst = std::max({worst, x[a] - p.limits.q_max[a], p.limits.q_min[a] - x[a],
                        std::abs(x[kNumAxes + a]) - p.limits.v_max[a], std::abs(u[a]) - p.limits.u_max[a]});
    }
  }
  EXPECT_EQ(cycle.supervisor().state(), SupervisorState::kCueing) << "after " << step << " steps";
  EXPECT_LE(worst, kLimitTolerance);
  EXPECT_LE((plant.state().head<kNumAxes>() - p.q_neutral).cwiseAbs().maxCoeff(),
            options.neutral_position_tolerance + 1e-3);
  EXPECT_EQ(cycle.controller().summary().fallbacks, 0);
  RecordProperty("startup_seconds", std::to_string(step * p.sample_time));
}

TEST(ControlCycle, FailedQpDumpReplaysToTheSameStatus) {
  const CmsParameters p = DefaultParameters();
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("cms_qp_dump_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  ControlCycleOptions options;
  options.qp_dump_directory = dir.string();
  // The solver itself fails: two interior-point iterations are too few for this QP, whose residuals
  // then stay above the acceptance threshold. (A wild estimate alone does not make the QP infeasible:
  // its bounds give way where the estimate puts them out of reach.)
  options.rti.qp.max_iterations = 2;
  SmControlCycle cycle(p, options, p.x_neutral());
  // The estimator believes the rail moves at twice its velocity limit: the plan must brake it.
  VecX x = p.x_neutral();
  x[kNumAxes] = 2.0 * p.limits.v_max[0];
  cycle.mutable_kalman().Reset(x);
  VecY rest;
  rest << p.rest_specific_force(), Vec3::Zero();
  std::vector<VecY> preview(p.horizon + 1, rest);
  CycleInput in;
  in.q_measured = x.head<kNumAxes>();
  in.v_measured_axes_0_7 = Eigen::Vector2d(x[kNumAxes], 0.0);
  in.preview = &preview;
  cycle.Prepare();
  const CycleOutput out = cycle.Step(in);
  ASSERT_EQ(out.rti_status, RtiStatus::kFallback);
  ASSERT_NE(out.qp_status, qp::SolverStatus::kSolved);
  const std::string path = cycle.WritePendingQpDump();
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(cycle.WritePendingQpDump(), "");  // one file per failure
  qp::OcpQpSolutionData stored;
  const qp::OcpQpData data = qp::LoadOcpQpData(path, "/", &stored);
  EXPECT_EQ(stored.status, qp::ToString(out.qp_status));
  const auto replay_qp = qp::FromData<kNx, kNu>(data);
  qp::RiccatiIpmSolver<kNx, kNu> solver(p.horizon, options.rti.qp);
  qp::OcpQpSolution<kNx, kNu> solution(p.horizon);
  EXPECT_EQ(solver.Solve(replay_qp, &solution), out.qp_status);
  std::filesystem::remove_all(dir);
}

// 10^6 control cycles (SM, ideal plant, a short horizon to fit the suite's time) with a random fault
// at 1 % of the samples; after a fault stop or a washout the cycle is reset and starts up again.
TEST(FaultTolerance, SoakOfAMillionCyclesWithRandomFaultsNeverLeavesTheLimits) {
  CmsParameters p = DefaultParameters();
  p.horizon = 4;
  p.fine_stages = p.coarse_stages = 0;  // the uniform grid of 48 ms stages, shortened
  p.tightening_steps = 2;
  constexpr long kCycles = 1000000;
  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  ControlCycleOptions options;
  SmControlCycle cycle(p, options, p.x_neutral());
  PlantOptions plant_options;
  plant_options.seed = 7;
  PlantSimulator plant(p, plant_options, p.x_neutral());
  std::vector<VecY> preview(p.horizon + 1);
  CycleInput in;
  in.preview = &preview;
  double worst = -1.0;
  long faults = 0, resets = 0, stale_until = -1, nan_until = -1, jump_until = -1, qp_until = -1;
  double fresh_time = 0.0;
  VecY y = VecY::Zero();
  for (long i = 0; i < kCycles; ++i) {
    const double t = i * p.sample_time;
    if (uniform(rng) < 0.01) {
      ++faults;
      const int kind = static_cast<int>(uniform(rng) * 4.0);
      const long length = 1 + static_cast<long>(uniform(rng) * 6.0);
      if (kind == 0) nan_until = i + length;
      if (kind == 1) jump_until = i + length;
      if (kind == 2) qp_until = i + length;
      if (kind == 3) stale_until = i + 5 * length;
    }
    if (i >= stale_until) {
      fresh_time = t;
      // A reference that uses several axes: lateral and longitudinal force, yaw rate.
      for (int k = 0; k <= p.horizon; ++k) {
        const double tk = t + k * p.stage_time();
        y << 2.0 * std::sin(0.7 * tk), 1.5 * std::sin(1.3 * tk), -9.81, 0.0, 0.0, 0.3 * std::sin(0.5 * tk);
        preview[k] = y;
      }
    }
    if (i < qp_until) cycle.controller().InjectFault(InjectedFault::kQpFailure);
    cycle.Prepare();
    PlantMeasurement m = plant.Measure();
    if (i < nan_until) m.q[i % kNumAxes] = std::numeric_limits<double>::quiet_NaN();
    if (i < jump_until) m.q.array() += kInjectedJump;
    in.time = t;
    in.q_measured = m.q;
    in.v_measured_axes_0_7 = m.v_axes_0_7;
    in.reference_age_s = t - fresh_time;
    const CycleOutput out = cycle.Step(in);
    const VecU u = plant.Step(out.command.increment);
    const VecX& x = plant.state();
    for (int a = 0; a < kNumAxes; ++a) {
      worst = std::max({worst, x[a] - p.limits.q_max[a], p.limits.q_min[a] - x[a],
                        std::abs(x[kNumAxes + a]) - p.limits.v_max[a], std::abs(u[a]) - p.limits.u_max[a]});
    }
    ASSERT_TRUE(out.command.increment.allFinite()) << "cycle " << i;
    const SupervisorState s = cycle.supervisor().state();
    if (s == SupervisorState::kFaultHold || s == SupervisorState::kHold) {
      ASSERT_TRUE(cycle.Reset(t)) << "cycle " << i;
      ++resets;
    }
  }
  RecordProperty("faults", std::to_string(faults));
  RecordProperty("resets", std::to_string(resets));
  EXPECT_LE(worst, kLimitTolerance);
  EXPECT_GT(faults, 9000);
  EXPECT_GT(resets, 10);  // the faults did stop the robot, and it started up again
}

// A reset in the first cycle of fault_hold: the fault stop ends once the command is at rest to
// cycle.rest_velocity_tolerance, not exactly, so the command may still move. Reset() keeps that
// velocity, and the commands after it stay within u_max as the plant makes them. (With the velocity set
// to rest, the next command's acceleration as the robot makes it is off by that velocity / t_s, 3 rad/s^2
// with this tolerance.)
TEST(FaultTolerance, AResetRightAfterAFaultStopKeepsTheCommandedVelocity) {
  CmsParameters p = DefaultParameters();
  p.horizon = 4;
  p.fine_stages = p.coarse_stages = 0;
  ControlCycleOptions options;
  options.rest_velocity_tolerance = 0.05;  // a coarse rest: hold begins with the command still moving
  SmControlCycle cycle(p, options, p.x_neutral());
  PlantOptions plant_options;
  plant_options.position_noise = plant_options.velocity_noise = 0.0;
  PlantSimulator plant(p, plant_options, p.x_neutral());
  std::vector<VecY> preview(p.horizon + 1);
  CycleInput in;
  in.preview = &preview;
  double worst = -1.0;
  bool reset_done = false;
  VecX command_before = VecX::Zero();
  constexpr int kSteps = 600;
  for (int i = 0; i < kSteps; ++i) {
    const double t = i * p.sample_time;
    for (int k = 0; k <= p.horizon; ++k) {
      const double tk = t + k * p.stage_time();
      preview[k] << 3.0 * std::sin(1.1 * tk), 0.0, -9.81, 0.0, 0.0, 0.4 * std::sin(0.9 * tk);
    }
    // QP failures from 1.5 s on until the fault stop.
    if (t >= 1.5 && !reset_done) cycle.controller().InjectFault(InjectedFault::kQpFailure);
    cycle.Prepare();
    const PlantMeasurement m = plant.Measure();
    in.time = t;
    in.q_measured = m.q;
    in.v_measured_axes_0_7 = m.v_axes_0_7;
    const CycleOutput out = cycle.Step(in);
    const VecU u = plant.Step(out.command.increment);
    for (int a = 0; a < kNumAxes; ++a) worst = std::max(worst, std::abs(u[a]) - p.limits.u_max[a]);
    if (!reset_done && cycle.supervisor().state() == SupervisorState::kFaultHold) {
      command_before = cycle.controller().command_state();
      ASSERT_TRUE(cycle.Reset(t));
      reset_done = true;
      EXPECT_EQ(cycle.controller().command_state(), command_before);
    }
  }
  ASSERT_TRUE(reset_done) << "no fault stop";
  // The case this test is about: the command was not at rest when the stop ended.
  EXPECT_GT(command_before.tail<kNumAxes>().cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LE(worst, kLimitTolerance);
}

// ---- cms_online ------------------------------------------------------------------------------

testing::CommandResult RunOnline(const std::string& args) {
  return testing::RunProgram(CMS_ONLINE_BIN, "--progress=false " + args);
}

class CmsOnlineFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("cms_online_faults_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    const CmsParameters p = DefaultParameters();
    WriteRecording(FirstSeconds(LoadBundledRecording(p.sample_time), 4.0), (dir_ / "ref.h5").string());
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

TEST_F(CmsOnlineFaults, AbsorbedFaultsExitZeroAFaultStopExitsOneAndBothWriteTheSupervisorGroup) {
  const std::string ref = " --reference=" + Path("ref.h5");
  const testing::CommandResult absorbed = RunOnline(
      ref + " --out=" + Path("a.h5") + " --fault=nan_measurement@1.0 --fault=qp_failure@2.0:2");
  EXPECT_EQ(absorbed.exit_code, 0) << absorbed.output;
  const testing::CommandResult stopped =
      RunOnline(ref + " --out=" + Path("b.h5") + " --model=am --fault=qp_failure@1.5:3");
  EXPECT_EQ(stopped.exit_code, 1) << stopped.output;
  EXPECT_NE(stopped.output.find("qp_failures"), std::string::npos) << stopped.output;
  for (const char* name : {"a.h5", "b.h5"}) {
    H5::H5File file = h5::OpenForReading(Path(name));
    const Eigen::VectorXd state = h5::ReadVector(file, "supervisor/state", h5::kAnySize);
    const Eigen::VectorXd replaced = h5::ReadVector(file, "supervisor/measurement_replaced", state.size());
    const Eigen::MatrixXd faults = h5::ReadMatrix(file, "supervisor/faults", h5::kAnySize, 3);
    const Eigen::MatrixXd transitions = h5::ReadMatrix(file, "supervisor/transitions", h5::kAnySize, 4);
    EXPECT_EQ(state.size(), 334);
    if (std::string(name) == "a.h5") {
      EXPECT_EQ(replaced.sum(), 1.0);
      EXPECT_EQ(faults.rows(), 2);
      EXPECT_EQ(transitions.rows(), 0);
      EXPECT_EQ(state.maxCoeff(), static_cast<double>(SupervisorState::kCueing));
    } else {
      EXPECT_EQ(faults.rows(), 1);
      ASSERT_EQ(transitions.rows(), 2);
      EXPECT_EQ(transitions(0, 3), static_cast<double>(TransitionReason::kQpFailures));
      EXPECT_EQ(state[state.size() - 1], static_cast<double>(SupervisorState::kFaultHold));
    }
  }
  EXPECT_EQ(ReadTrajectory(Path("b.h5")).status, "fault_stop: qp_failures");
}

TEST_F(CmsOnlineFaults, BadFaultTextsAreExitTwoNamingTheFlag) {
  for (const char* bad : {"nan_measurement", "bogus@1", "qp_failure@-1", "qp_failure@1:0",
                          "qp_failure@x", "stale_reference@1:2.5"}) {
    const testing::CommandResult r =
        RunOnline("--reference=" + Path("ref.h5") + " --out=" + Path("c.h5") + " --fault=" + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("--fault="), std::string::npos) << bad << ": " << r.output;
  }
}

}  // namespace
}  // namespace cms
