#include "online/safety_filter.h"

#include <algorithm>
#include <cmath>

namespace cms {
namespace {

// Largest velocity after the step from which the axis can stop within distance d >= 0 (see header).
double BrakingVelocity(double d, double u_max, double ts) {
  if (d <= 0.0) return 0.0;
  if (u_max <= 0.0) return 0.0;
  return u_max * (-ts + std::sqrt(ts * ts + 2.0 * d / u_max));
}

}  // namespace

void SafetyFilter::AdmissibleInterval(int i, double q, double v, double* lo, double* hi) const {
  const double ts = sample_time_;
  const double u_max = limits_.u_max[i];
  const double v_max = limits_.v_max[i];
  // Velocity after the step: v+ in [v_lo, v_hi].
  double v_hi = std::min(v_max, BrakingVelocity(limits_.q_max[i] - q, u_max, ts));
  double v_lo = std::max(-v_max, -BrakingVelocity(q - limits_.q_min[i], u_max, ts));
  // Position after the step also within limits when moving away from a limit (covered by w >= 0:
  // q+ = q + t_s v+ <= q_max  <=  v+ <= w(q_max - q) since w(d) <= d / t_s).
  double a_lo = std::max(-u_max, (v_lo - v) / ts);
  double a_hi = std::min(u_max, (v_hi - v) / ts);
  if (a_lo > a_hi) {
    // Beyond recovery: brake against the direction of motion as hard as allowed.
    const double brake = v > 0.0 ? -u_max : (v < 0.0 ? u_max : 0.0);
    const double toward_rest = std::clamp(-v / ts, -u_max, u_max);
    const double u = std::abs(toward_rest) < std::abs(brake) ? toward_rest : brake;
    a_lo = a_hi = u;
  }
  *lo = a_lo;
  *hi = a_hi;
}

bool SafetyFilter::Filter(const VecX& x, const VecU& u_desired, VecU* u_safe) const {
  bool changed = false;
  for (int i = 0; i < kNumAxes; ++i) {
    double lo, hi;
    AdmissibleInterval(i, x[i], x[kNumAxes + i], &lo, &hi);
    const double desired = std::isfinite(u_desired[i]) ? u_desired[i] : 0.0;
    const double u = std::clamp(desired, lo, hi);
    if (u != u_desired[i]) changed = true;
    (*u_safe)[i] = u;
  }
  return changed;
}

bool SafetyFilter::IsRecoverable(const VecX& x, double tolerance) const {
  for (int i = 0; i < kNumAxes; ++i) {
    const double q = x[i], v = x[kNumAxes + i];
    if (q < limits_.q_min[i] - tolerance || q > limits_.q_max[i] + tolerance) return false;
    if (std::abs(v) > limits_.v_max[i] + tolerance) return false;
    const double stop = v * v / (2.0 * limits_.u_max[i]);
    if (v > 0.0 && q + stop > limits_.q_max[i] + tolerance) return false;
    if (v < 0.0 && q - stop < limits_.q_min[i] - tolerance) return false;
  }
  return true;
}

}  // namespace cms
