// The last line of defence before a command reaches the robot: whatever the controller proposes, the
// acceleration applied over the next sample t_s keeps every axis within Table II's acceleration,
// velocity and position limits from the current state, and leaves it in a state from which it can
// still stop before its position limits at full deceleration.
//
// Per axis, with the one-sample dynamics q+ = q + t_s v + t_s^2 u, v+ = v + t_s u (eq. 5):
//   |u| <= u_max,   |v+| <= v_max,
//   braking: from v+ >= 0, braking at u_max gives the velocities max(v+ - j t_s u_max, 0), j >= 1, each
//   held for one sample, so the axis still covers D(v+) = t_s sum_j max(v+ - j t_s u_max, 0) (the
//   discrete scheme's own distance, below the continuous v+^2 / (2 u_max) by about t_s v+ / 2). We need
//   q+ + D(v+) <= q_max, i.e. v+ <= w(q_max - q) with w the inverse of g(v) = t_s v + D(v), which is
//   convex and piecewise affine (safety_filter.cc), and the mirror image for the lower limit. The bound
//   is exact: from v+ = w(d), full braking stops on the limit. The set of states with q + D(v) <= q_max
//   is invariant (braking keeps q + D(v) constant), so some admissible acceleration always exists.
// If the current state is already beyond recovery (a state estimate outside the limits, say), the
// filter brakes as hard as the acceleration limit allows.
#pragma once

#include "core/parameters.h"
#include "core/types.h"

namespace cms {

class SafetyFilter {
 public:
  // resolution: per axis, the resolution with which the command reaches the robot (e.g. the decimals of
  // a text protocol), in axis units. A command sequence rounded to it differs from the filtered one by at
  // most resolution in position, resolution / t_s in velocity and 2 resolution / t_s^2 in acceleration,
  // so the filter keeps these margins inside Table II's limits. Zero: no margin.
  explicit SafetyFilter(const CmsParameters& params, const VecAxes& resolution = VecAxes::Zero())
      : limits_(params.limits), sample_time_(params.sample_time) {
    const double ts = params.sample_time;
    limits_.q_min += resolution;
    limits_.q_max -= resolution;
    limits_.v_max = (limits_.v_max - resolution / ts).cwiseMax(0.0);
    limits_.u_max = (limits_.u_max - 2.0 * resolution / (ts * ts)).cwiseMax(0.0);
  }

  // Writes the admissible acceleration closest to u_desired (per axis) into *u_safe; returns true
  // if any axis was changed. A non-finite u_desired entry is treated as a request to hold velocity
  // (u = 0) before filtering. Never allocates.
  bool Filter(const VecX& x, const VecU& u_desired, VecU* u_safe) const;

  // The admissible interval [lo, hi] of axis i from (q, v); lo > hi never happens: when the state
  // is beyond recovery the interval collapses onto the strongest braking.
  void AdmissibleInterval(int axis, double q, double v, double* lo, double* hi) const;

  // True if (q, v) satisfies the limits and can still stop before the position limits (q + D(|v|)
  // within them, D as above).
  bool IsRecoverable(const VecX& x, double tolerance = 1e-9) const;

 private:
  AxisLimits limits_;
  double sample_time_;
};

}  // namespace cms
