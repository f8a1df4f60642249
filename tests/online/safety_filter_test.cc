// The safety filter: whatever is asked, the command sequence stays within Table II and able to stop.
#include "online/safety_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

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
