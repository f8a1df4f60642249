// Shared helpers of the core tests: seeded random states within the axis limits.
#pragma once

#include <random>

#include "core/parameters.h"
#include "core/types.h"

namespace cms::testing {

// A state uniformly inside Table II's position and velocity limits and an input inside the
// acceleration limits. Axis 1's +-20 rad range is narrowed to one turn: the kinematics are periodic.
inline void RandomState(const CmsParameters& p, std::mt19937* rng, VecX* x, VecU* u) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < kNumAxes; ++i) {
    double lo = p.limits.q_min[i], hi = p.limits.q_max[i];
    if (i == 1) {
      lo = -M_PI;
      hi = M_PI;
    }
    (*x)[i] = 0.5 * (lo + hi) + 0.5 * (hi - lo) * unit(*rng);
    (*x)[kNumAxes + i] = p.limits.v_max[i] * unit(*rng);
    (*u)[i] = p.limits.u_max[i] * unit(*rng);
  }
}

}  // namespace cms::testing
