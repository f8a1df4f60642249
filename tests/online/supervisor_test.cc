// The supervisor's transitions one by one, and the measurement guard.
#include "online/supervisor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/parameters.h"
#include "online/measurement_guard.h"

namespace cms {
namespace {

TEST(Supervisor, StartupReachesCueingAtNeutral) {
  Supervisor s(SupervisorOptions(), SupervisorState::kStartup);
  EXPECT_EQ(s.OnQpResult(true, 0.0), TransitionReason::kNone);
  EXPECT_EQ(s.OnAtNeutral(1.0), TransitionReason::kAtNeutral);
  EXPECT_EQ(s.state(), SupervisorState::kCueing);
  ASSERT_EQ(s.num_transitions(), 1);
  EXPECT_EQ(s.transitions()[0].from, SupervisorState::kStartup);
  EXPECT_EQ(s.transitions()[0].to, SupervisorState::kCueing);
  EXPECT_DOUBLE_EQ(s.transitions()[0].time, 1.0);
}

TEST(Supervisor, EndOfReferenceStopRequestAndStaleReferenceWashOutThenHold) {
  for (int cause = 0; cause < 3; ++cause) {
    Supervisor s;
    TransitionReason r = TransitionReason::kNone;
    if (cause == 0) r = s.OnEndOfReference(2.0);
    if (cause == 1) r = s.OnStopRequest(2.0);
    if (cause == 2) {
      EXPECT_EQ(s.OnReferenceAge(0.2, 1.0), TransitionReason::kNone);  // at the timeout: still fresh
      r = s.OnReferenceAge(0.2 + 1e-9, 2.0);
    }
    const TransitionReason expected[] = {TransitionReason::kEndOfReference, TransitionReason::kStopRequest,
                                         TransitionReason::kReferenceStale};
    EXPECT_EQ(r, expected[cause]);
    EXPECT_EQ(s.state(), SupervisorState::kWashout);
    // In washout a second stop changes nothing; reaching neutral holds.
    EXPECT_EQ(s.OnStopRequest(2.5), TransitionReason::kNone);
    EXPECT_EQ(s.OnAtNeutral(3.0), TransitionReason::kAtNeutral);
    EXPECT_EQ(s.state(), SupervisorState::kHold);
    EXPECT_EQ(s.fault_reason(), TransitionReason::kNone);
  }
}

TEST(Supervisor, NanReferenceAgeIsStale) {
  Supervisor s;
  EXPECT_EQ(s.OnReferenceAge(std::numeric_limits<double>::quiet_NaN(), 0.0),
            TransitionReason::kReferenceStale);
}

TEST(Supervisor, QpFailuresInARowFaultAndAGoodSolveResetsTheCount) {
  Supervisor s;
  EXPECT_EQ(s.OnQpResult(false, 0.0), TransitionReason::kNone);
  EXPECT_EQ(s.OnQpResult(false, 0.1), TransitionReason::kNone);
  EXPECT_EQ(s.OnQpResult(true, 0.2), TransitionReason::kNone);
  EXPECT_EQ(s.consecutive_qp_failures(), 0);
  EXPECT_EQ(s.OnQpResult(false, 0.3), TransitionReason::kNone);
  EXPECT_EQ(s.OnQpResult(false, 0.4), TransitionReason::kNone);
  EXPECT_EQ(s.OnQpResult(false, 0.5), TransitionReason::kQpFailures);
  EXPECT_EQ(s.state(), SupervisorState::kFaultBraking);
  EXPECT_EQ(s.fault_reason(), TransitionReason::kQpFailures);
}

TEST(Supervisor, MoreThanTheAllowedRejectedMeasurementsInARowFault) {
  Supervisor s;  // 3 allowed
  for (int i = 0; i < 3; ++i) EXPECT_EQ(s.OnMeasurement(false, i), TransitionReason::kNone);
  EXPECT_EQ(s.OnMeasurement(false, 3), TransitionReason::kMeasurementRejected);
  EXPECT_EQ(s.state(), SupervisorState::kFaultBraking);
}

TEST(Supervisor, OverrunsAndBadDatagramsFault) {
  Supervisor a, b;
  const int n = a.options().max_consecutive_overruns;
  EXPECT_EQ(n, 5);
  for (int i = 0; i < n - 1; ++i) EXPECT_EQ(a.OnCycle(true, i), TransitionReason::kNone);
  EXPECT_EQ(a.OnCycle(false, n), TransitionReason::kNone);  // the count restarts
  for (int i = 0; i < n - 1; ++i) EXPECT_EQ(a.OnCycle(true, n + 1 + i), TransitionReason::kNone);
  EXPECT_EQ(a.OnCycle(true, 2 * n), TransitionReason::kOverruns);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(b.OnRobotDatagram(false, i), TransitionReason::kNone);
  EXPECT_EQ(b.OnRobotDatagram(false, 2), TransitionReason::kBadRobotDatagrams);
}

// Live: a cycle is late when its answer leaves after late_answer_latency_s, or when the robot counted an
// answer late; a slow preparation alone is not.
TEST(Supervisor, LateAnswersFault) {
  Supervisor a, b;
  const double limit = a.options().late_answer_latency_s;
  EXPECT_DOUBLE_EQ(limit, 0.006);
  ASSERT_EQ(a.options().max_consecutive_overruns, 5);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.OnAnswer(limit, false, i), TransitionReason::kNone);
  EXPECT_EQ(a.OnAnswer(limit * 1.01, false, 100), TransitionReason::kNone);
  EXPECT_EQ(a.OnAnswer(1e-4, true, 101), TransitionReason::kNone);
  EXPECT_EQ(a.OnAnswer(0.02, false, 102), TransitionReason::kNone);
  EXPECT_EQ(a.OnAnswer(1e-4, true, 103), TransitionReason::kNone);
  EXPECT_EQ(a.OnAnswer(std::numeric_limits<double>::quiet_NaN(), false, 104), TransitionReason::kOverruns);
  EXPECT_EQ(a.state(), SupervisorState::kFaultBraking);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(b.OnAnswer(0.02, false, i), TransitionReason::kNone);
  EXPECT_EQ(b.OnAnswer(1e-4, false, 4), TransitionReason::kNone);  // the count restarts
  for (int i = 0; i < 4; ++i) EXPECT_EQ(b.OnAnswer(0.02, false, 5 + i), TransitionReason::kNone);
  EXPECT_EQ(b.state(), SupervisorState::kCueing);
  SupervisorOptions bad;
  bad.late_answer_latency_s = 0.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("late_answer_latency_s"), std::string::npos) << why;
}

TEST(Supervisor, FaultFromEveryStateBrakesThenHoldsAndOnlyResetRecovers) {
  for (SupervisorState from : {SupervisorState::kStartup, SupervisorState::kCueing,
                               SupervisorState::kWashout, SupervisorState::kHold}) {
    Supervisor s(SupervisorOptions(), from);
    EXPECT_EQ(s.OnNonFiniteInput(1.0), TransitionReason::kNonFiniteInput) << ToString(from);
    EXPECT_EQ(s.state(), SupervisorState::kFaultBraking);
    // A second fault keeps the first reason; nothing but rest moves it on.
    EXPECT_EQ(s.OnQpResult(false, 1.1), TransitionReason::kNone);
    EXPECT_EQ(s.OnQpResult(false, 1.2), TransitionReason::kNone);
    EXPECT_EQ(s.OnQpResult(false, 1.3), TransitionReason::kNone);
    EXPECT_EQ(s.OnAtNeutral(1.4), TransitionReason::kNone);
    EXPECT_EQ(s.OnStopRequest(1.4), TransitionReason::kNone);
    EXPECT_EQ(s.Reset(true, 1.45), TransitionReason::kNone);  // not while braking
    EXPECT_EQ(s.fault_reason(), TransitionReason::kNonFiniteInput);
    EXPECT_EQ(s.OnAtRest(1.5), TransitionReason::kAtRest);
    EXPECT_EQ(s.state(), SupervisorState::kFaultHold);
    EXPECT_EQ(s.OnAtNeutral(1.6), TransitionReason::kNone);
    EXPECT_EQ(s.state(), SupervisorState::kFaultHold);
    EXPECT_EQ(s.Reset(false, 2.0), TransitionReason::kReset);
    EXPECT_EQ(s.state(), SupervisorState::kStartup);
    EXPECT_EQ(s.fault_reason(), TransitionReason::kNone);
    EXPECT_EQ(s.consecutive_qp_failures(), 0);
  }
}

TEST(Supervisor, ResetFromHoldAtNeutralGoesStraightToCueing) {
  Supervisor s(SupervisorOptions(), SupervisorState::kHold);
  EXPECT_EQ(s.Reset(true, 0.0), TransitionReason::kReset);
  EXPECT_EQ(s.state(), SupervisorState::kCueing);
  EXPECT_EQ(s.Reset(true, 0.1), TransitionReason::kNone);  // nothing to recover from
}

TEST(Supervisor, TransitionLogKeepsTheFirstAndCountsTheRest) {
  Supervisor s(SupervisorOptions(), SupervisorState::kHold);
  const int cycles = Supervisor::kTransitionLogCapacity;  // 2 transitions per cycle
  for (int i = 0; i < cycles; ++i) {
    s.Reset(true, i);
    s.OnStopRequest(i + 0.5);
    s.OnAtNeutral(i + 0.75);
  }
  EXPECT_EQ(s.num_transitions(), Supervisor::kTransitionLogCapacity);
  EXPECT_EQ(s.transitions_total(), 3L * cycles);
  EXPECT_EQ(s.transitions()[0].reason, TransitionReason::kReset);
}

TEST(Supervisor, InvalidOptionsThrow) {
  SupervisorOptions o;
  o.max_consecutive_qp_failures = 0;
  EXPECT_THROW(Supervisor{o}, std::invalid_argument);
  o = SupervisorOptions();
  o.reference_timeout_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Supervisor{o}, std::invalid_argument);
}

TEST(MeasurementGuard, AcceptsNearThePredictionAndRejectsNanAndJumpsWithoutTouchingTheFilter) {
  const CmsParameters p = DefaultParameters();
  AxisKalmanFilter filter(p, KalmanOptions());
  filter.Reset(p.x_neutral());
  MeasurementGuard guard;
  const VecAxes q = p.q_neutral;
  const Eigen::Vector2d v = Eigen::Vector2d::Zero();
  EXPECT_EQ(guard.Apply(q + VecAxes::Constant(1e-3), v, &filter), MeasurementVerdict::kAccepted);
  const VecX before = filter.state();
  const AxisKalmanFilter::Covariance p_before = filter.covariance();
  VecAxes q_nan = q;
  q_nan[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(guard.Apply(q_nan, v, &filter), MeasurementVerdict::kNonFinite);
  EXPECT_EQ(guard.Apply(q, Eigen::Vector2d(0.0, std::numeric_limits<double>::infinity()), &filter),
            MeasurementVerdict::kNonFinite);
  VecAxes q_jump = q;
  q_jump[5] += 1.01 * guard.options().max_position_jump;
  EXPECT_EQ(guard.Apply(q_jump, v, &filter), MeasurementVerdict::kJump);
  EXPECT_EQ(guard.Apply(q, Eigen::Vector2d(1.01 * guard.options().max_velocity_jump, 0.0), &filter),
            MeasurementVerdict::kJump);
  EXPECT_EQ(filter.state(), before);
  EXPECT_EQ(filter.covariance(), p_before);
  EXPECT_EQ(guard.rejected_non_finite(), 2);
  EXPECT_EQ(guard.rejected_jumps(), 2);
}

}  // namespace
}  // namespace cms
