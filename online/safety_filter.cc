#include "online/safety_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cms {
namespace {

// Largest velocity v+ after the step with which the axis, d >= 0 from its limit before the step, can
// still stop before the limit at deceleration u_max (see header): the inverse of the distance covered
// by the step and the braking after it, g(v) = t_s v + D(v), D(v) = t_s sum_{j>=1} max(v - j t_s u_max, 0)
// (the velocities after each braking step, eq. 5, each held for t_s). On v in
// [n t_s u_max, (n+1) t_s u_max] g is affine, g(v) = t_s (n+1) (v - t_s u_max n / 2), with slopes
// growing in n, so g is convex, it is the maximum of these affine pieces, and its inverse is the
// minimum of theirs: w(d) = min_n [d / (t_s (n+1)) + t_s u_max n / 2]. The minimising n is the piece
// holding d, n = floor((sqrt(1 + 8 d / (t_s^2 u_max)) - 1) / 2); its neighbours are taken too, so that
// a rounding of that floor can only lower w (the safe side).
double BrakingVelocity(double d, double u_max, double ts) {
  if (d <= 0.0) return 0.0;
  if (u_max <= 0.0) return 0.0;
  const double step = ts * u_max;  // velocity lost per sample at full deceleration
  const double n = std::floor((std::sqrt(1.0 + 8.0 * d / (ts * step)) - 1.0) / 2.0);
  double w = std::numeric_limits<double>::infinity();
  for (double k = std::max(0.0, n - 1.0); k <= n + 1.0; k += 1.0) {
    w = std::min(w, d / (ts * (k + 1.0)) + step * k / 2.0);
  }
  return w;
}

// D(v) above for v >= 0: the distance still covered when braking from velocity v at u_max.
double StoppingDistance(double v, double u_max, double ts) {
  if (v <= 0.0) return 0.0;
  if (u_max <= 0.0) return std::numeric_limits<double>::infinity();
  const double step = ts * u_max;
  const double n = std::floor(v / step);
  return ts * (n * v - step * n * (n + 1.0) / 2.0);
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
    const double stop = StoppingDistance(std::abs(v), limits_.u_max[i], sample_time_);
    if (v > 0.0 && q + stop > limits_.q_max[i] + tolerance) return false;
    if (v < 0.0 && q - stop < limits_.q_min[i] - tolerance) return false;
  }
  return true;
}

}  // namespace cms
