// The safety filter: whatever is asked, the command sequence stays within Table II and able to stop.
#include "online/safety_filter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/axis_dynamics.h"

namespace cms {
namespace {

// The limits hold to rounding of a few additions of O(10) numbers.
constexpr double kLimitTolerance = 1e-9;

void ExpectWithinLimits(const CmsParameters& p, const VecX& x, const VecU& u, int step) {
  for (int i = 0; i < kNumAxes; ++i) {
    ASSERT_LE(std::abs(u[i]), p.limits.u_max[i] + kLimitTolerance) << "axis " << i << " step " << step;
    ASSERT_LE(std::abs(x[kNumAxes + i]), p.limits.v_max[i] + kLimitTolerance) << "axis " << i;
    ASSERT_GE(x[i], p.limits.q_min[i] - kLimitTolerance) << "axis " << i << " step " << step;
    ASSERT_LE(x[i], p.limits.q_max[i] + kLimitTolerance) << "axis " << i << " step " << step;
  }
}

TEST(SafetyFilter, AdversarialRequestsNeverLeaveTheLimits) {
  const CmsParameters p = DefaultParameters();
  const SafetyFilter filter(p);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> wild(-20.0, 20.0);
  std::uniform_int_distribution<int> pick(0, 9);
  for (int run = 0; run < 20; ++run) {
    VecX x = p.x_neutral();
    for (int step = 0; step < 3000; ++step) {
      VecU desired;
      for (int i = 0; i < kNumAxes; ++i) {
        const int kind = pick(rng);
        // Mostly full-scale pushes in one direction (to reach the limits), some noise, some garbage.
        desired[i] = kind < 6   ? (run % 2 ? 1 : -1) * 10.0 * p.limits.u_max[i]
                     : kind < 9 ? wild(rng)
                                : std::numeric_limits<double>::quiet_NaN();
      }
      VecU u;
      filter.Filter(x, desired, &u);
      VecX next;
      AxisStage(p.sample_time, 1, x.data(), u.data(), next.data());
      ExpectWithinLimits(p, next, u, step);
      ASSERT_TRUE(filter.IsRecoverable(next, kLimitTolerance)) << "step " << step;
      x = next;
    }
  }
}

// Brakes axis i from x at full deceleration (towards rest, in the model of eq. 5, without the filter)
// and returns the farthest position it reaches in its direction of motion.
double PositionAfterFullBraking(const CmsParameters& p, VecX x, int i) {
  const double u_max = p.limits.u_max[i];
  for (int step = 0; step < 100000 && x[kNumAxes + i] != 0.0; ++step) {
    VecU u = VecU::Zero();
    u[i] = std::clamp(-x[kNumAxes + i] / p.sample_time, -u_max, u_max);
    VecX next;
    AxisStage(p.sample_time, 1, x.data(), u.data(), next.data());
    x = next;
  }
  return x[i];
}

TEST(SafetyFilter, EveryFilteredStateStopsWithinTheLimitsWhenBrakingInSimulation) {
  // The invariance the filter claims, checked by simulating the stop rather than by its own formula:
  // after any filtered command, braking at u_max ends within the position limits.
  const CmsParameters p = DefaultParameters();
  const SafetyFilter filter(p);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int run = 0; run < 10; ++run) {
    VecX x = p.x_neutral();
    for (int step = 0; step < 1500; ++step) {
      VecU desired;
      for (int i = 0; i < kNumAxes; ++i) {
        // Pushes towards one limit, so that the axes spend time braking near it.
        desired[i] = ((run % 2 ? 1.0 : -1.0) + 0.5 * unit(rng)) * 2.0 * p.limits.u_max[i];
      }
      VecU u;
      filter.Filter(x, desired, &u);
      VecX next;
      AxisStage(p.sample_time, 1, x.data(), u.data(), next.data());
      x = next;
      if (step % 7 != 0) continue;
      for (int i = 0; i < kNumAxes; ++i) {
        const double stop = PositionAfterFullBraking(p, x, i);
        ASSERT_LE(stop, p.limits.q_max[i] + kLimitTolerance) << "axis " << i << " step " << step;
        ASSERT_GE(stop, p.limits.q_min[i] - kLimitTolerance) << "axis " << i << " step " << step;
      }
    }
  }
}

TEST(SafetyFilter, TheBrakingBoundIsTheDiscreteStopItself) {
  // The largest admissible command leaves the axis exactly at the edge: braking from there stops on
  // the limit (not before it: the filter takes no more than the limits need), and a command that
  // asks for 1e-6 more is refused. Random distances and velocities, every axis.
  const CmsParameters p = DefaultParameters();
  const SafetyFilter filter(p);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> fraction(0.0, 1.0);
  // The stop lands on the limit to rounding of the braking's few hundred additions.
  constexpr double kStopTolerance = 1e-10;
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int i = trial % kNumAxes;
    VecX x = p.x_neutral();
    // Moving towards q_max about as far from it as braking takes (up to 2 cm more or less).
    const double v = (0.05 + 0.85 * fraction(rng)) * p.limits.v_max[i];
    x[kNumAxes + i] = v;
    x[i] = p.limits.q_max[i] - v * v / (2.0 * p.limits.u_max[i]) + 0.02 * (fraction(rng) - 0.5);
    if (PositionAfterFullBraking(p, x, i) > p.limits.q_max[i]) continue;  // already beyond recovery
    double lo, hi;
    filter.AdmissibleInterval(i, x[i], x[kNumAxes + i], &lo, &hi);
    ASSERT_LE(lo, hi);
    if (hi >= p.limits.u_max[i]) continue;  // the limit is not yet in view
    VecU u = VecU::Zero();
    u[i] = hi;
    VecX next;
    AxisStage(p.sample_time, 1, x.data(), u.data(), next.data());
    if (std::abs(next[kNumAxes + i]) >= p.limits.v_max[i]) continue;  // the velocity bound is the one
    EXPECT_NEAR(PositionAfterFullBraking(p, next, i), p.limits.q_max[i], kStopTolerance)
        << "axis " << i << " trial " << trial;
    VecU more = u;
    more[i] = hi + 1e-6;
    VecU filtered;
    EXPECT_TRUE(filter.Filter(x, more, &filtered)) << "axis " << i << " trial " << trial;
    ++checked;
  }
  EXPECT_GE(checked, 200);  // most trials have the limit in view and are recoverable
}

TEST(SafetyFilter, FullBrakingOntoTheLimitPassesUnchanged) {
  // A bang-bang move that accelerates at u_max and brakes at u_max to stop exactly on the position
  // limit, as an optimal plan towards an active limit does (docs/online.md, "Safety"): the filter
  // must not change it. The limit sits 1e-9 beyond the stop, for the rounding of the sums.
  CmsParameters p = DefaultParameters();
  const int i = 5;  // axis A5, the wrist that yaw cues drive onto its limit
  const double u_max = p.limits.u_max[i];
  constexpr int kSteps = 60;  // 0.72 s each way: v peaks at 1.17 rad/s, below v_max = 1.3
  VecX x = p.x_neutral();
  std::vector<VecX> states{x};
  for (int step = 0; step < 2 * kSteps; ++step) {
    VecU u = VecU::Zero();
    u[i] = step < kSteps ? u_max : -u_max;
    VecX next;
    AxisStage(p.sample_time, 1, x.data(), u.data(), next.data());
    x = next;
    states.push_back(x);
  }
  ASSERT_NEAR(x[kNumAxes + i], 0.0, 1e-12);
  p.limits.q_max[i] = x[i] + 1e-9;
  const SafetyFilter filter(p);
  for (int step = 0; step < 2 * kSteps; ++step) {
    VecU u = VecU::Zero();
    u[i] = step < kSteps ? u_max : -u_max;
    VecU filtered;
    EXPECT_FALSE(filter.Filter(states[step], u, &filtered)) << "step " << step;
  }
}

TEST(SafetyFilter, AdmissibleRequestsPassUnchanged) {
  const CmsParameters p = DefaultParameters();
  const SafetyFilter filter(p);
  VecU desired = 0.5 * p.limits.u_max;
  VecU u;
  EXPECT_FALSE(filter.Filter(p.x_neutral(), desired, &u));
  EXPECT_EQ(u, desired);
}

TEST(SafetyFilter, BrakesBeforeThePositionLimit) {
  // Rail at 1 m/s, 0.5 m before its end: stopping needs 1 / (2 * 1.078) = 0.46 m; pushing on must be
  // refused within a few samples, and the axis comes to rest before q_max.
  const CmsParameters p = DefaultParameters();
  const SafetyFilter filter(p);
  VecX x = p.x_neutral();
  x[0] = p.limits.q_max[0] - 0.5;
  x[kNumAxes] = 1.0;
  VecU push = VecU::Zero();
  push[0] = p.limits.u_max[0];
  for (int step = 0; step < 500; ++step) {
    VecU u;
    filter.Filter(x, push, &u);
    VecX next;
    AxisStage(p.sample_time, 1, x.data(), u.data(), next.data());
    x = next;
    ASSERT_LE(x[0], p.limits.q_max[0] + kLimitTolerance);
  }
  EXPECT_NEAR(x[kNumAxes], 0.0, p.sample_time * p.limits.u_max[0]);  // at rest at the limit
}

TEST(SafetyFilter, BeyondRecoveryBrakesAtFullDeceleration) {
  // An estimate already past the limit and moving outwards: brake as hard as allowed.
  const CmsParameters p = DefaultParameters();
  const SafetyFilter filter(p);
  VecX x = p.x_neutral();
  x[0] = p.limits.q_max[0] + 0.01;
  x[kNumAxes] = 1.0;
  VecU u;
  filter.Filter(x, VecU::Constant(1.0), &u);
  EXPECT_DOUBLE_EQ(u[0], -p.limits.u_max[0]);
  EXPECT_FALSE(filter.IsRecoverable(x));
}

}  // namespace
}  // namespace cms
