// The offline problem's second start from the online controller's run (offline/online_start.h).
#include "offline/online_start.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/parameters.h"
#include "io/errors.h"
#include "io/synthetic.h"
#include "offline/offline_solver.h"

namespace cms {
namespace {

// A run of n samples at t_s whose q, v, u rows are distinct numbers (i + axis / 10, and so on).
Trajectory NumberedRun(const CmsParameters& p, int n) {
  Trajectory run;
  run.time = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) * p.sample_time);
  run.q.resize(n, kNumAxes);
  run.v.resize(n, kNumAxes);
  run.u.resize(n, kNumAxes);
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < kNumAxes; ++a) {
      run.q(i, a) = i + 0.1 * a;
      run.v(i, a) = -i - 0.1 * a;
      run.u(i, a) = 0.5 * i + a;
    }
  }
  return run;
}

TEST(WarmStartFromRun, TakesTheStageSamplesAndTheStagesMeanAccelerationAndRestsPastTheRunsEnd) {
  const CmsParameters p = DefaultParameters();
  const int n = 10, m = 4, stages = 4;  // samples 0, 4, 8 in the run; stage 3 (sample 12) past it
  const Trajectory run = NumberedRun(p, n);
  const OfflineSolution w = WarmStartFromRun(p, run, m, stages, OfflineModel::kSm);
  ASSERT_EQ(w.q.rows(), stages + 1);
  ASSERT_EQ(w.u.rows(), stages + 1);
  EXPECT_DOUBLE_EQ(w.stage_time, m * p.sample_time);
  EXPECT_DOUBLE_EQ(w.time(stages), stages * m * p.sample_time);
  for (int a = 0; a < kNumAxes; ++a) {
    EXPECT_DOUBLE_EQ(w.q(1, a), run.q(4, a));
    EXPECT_DOUBLE_EQ(w.v(2, a), run.v(8, a));
    // Stage 0: the mean of samples 0..3; stage 2: samples 8 and 9, then nothing (at rest) over 10, 11.
    EXPECT_DOUBLE_EQ(w.u(0, a), (run.u(0, a) + run.u(1, a) + run.u(2, a) + run.u(3, a)) / 4.0);
    EXPECT_DOUBLE_EQ(w.u(2, a), (run.u(8, a) + run.u(9, a)) / 4.0);
    // Past the end: where the run left the robot, at rest; no u at the last node (eq. 11).
    EXPECT_DOUBLE_EQ(w.q(3, a), run.q(n - 1, a));
    EXPECT_DOUBLE_EQ(w.v(3, a), 0.0);
    EXPECT_DOUBLE_EQ(w.u(3, a), 0.0);
    EXPECT_DOUBLE_EQ(w.u(stages, a), 0.0);
  }
}

TEST(WarmStartFromRun, RefusesAnEmptyRunOrAnotherSampleTime) {
  const CmsParameters p = DefaultParameters();
  EXPECT_THROW(WarmStartFromRun(p, Trajectory(), 1, 3, OfflineModel::kSm), InputError);
  Trajectory run = NumberedRun(p, 5);
  run.time *= 2.0;  // sampled at 2 t_s
  EXPECT_THROW(WarmStartFromRun(p, run, 1, 3, OfflineModel::kSm), InputError);
}

TEST(OnlineRunForStart, RefusesAReferenceNotSampledAtTheControlPeriod) {
  const CmsParameters p = DefaultParameters();
  SyntheticSignalOptions s;
  s.channel = SignalChannel::kFx;
  s.amplitude = 1.0;
  s.duration = 1.0;
  Recording r = MakeSyntheticSignal(s);
  r.sample_time *= 2.0;
  r.time *= 2.0;
  EXPECT_THROW(OnlineRunForStart(p, r, OfflineModel::kSm), InputError);
}

// On the battery's lateral doublet of 2 m/s^2, 3 s (paper Table V's signal, default lead-in and
// tail), Ipopt from rest ends in the local optimum that turns the wrist one way; from the online
// controller's run it reaches the other, better one (48 ms stages; measured 0.131 against 0.095).
TEST(SolveOfflineFromTwoStarts, KeepsTheLowerOptimumWhichOnTheLateralDoubletIsTheOnlineRuns) {
  const CmsParameters p = DefaultParameters();
  SyntheticSignalOptions s;
  s.shape = SignalShape::kDoublet;
  s.channel = SignalChannel::kFy;
  s.amplitude = 2.0;
  s.duration = 3.0;
  const Recording reference = MakeSyntheticSignal(s);
  OfflineOptions o;
  o.stage_steps = 4;
  TwoStartsReport report;
  const OfflineSolution best = SolveOfflineFromTwoStarts(p, reference, o, nullptr, &report);
  ASSERT_TRUE(Converged(report.first.status)) << report.first.BriefReport();
  ASSERT_TRUE(Converged(report.online.status)) << report.online.BriefReport();
  EXPECT_TRUE(report.online_start_taken);
  // A better optimum by more than the solver's tolerance could explain: at least 15 % lower.
  EXPECT_LT(report.online.objective, 0.85 * report.first.objective);
  EXPECT_DOUBLE_EQ(best.summary.objective, report.online.objective);
  EXPECT_GE(best.summary.wall_time, report.first.wall_time + report.online.wall_time);
  // The first start alone is SolveOffline's own optimum.
  const OfflineSolution alone = SolveOffline(p, reference, o);
  EXPECT_NEAR(alone.summary.objective, report.first.objective, 1e-9 * report.first.objective);
}

}  // namespace
}  // namespace cms
