// Model and controller constants of the CyberMotion Simulator: paper Tables I-IV and the project's
// conventions (docs/model.md). Constants live here, apart from every buffer (Pinocchio's Model/Data split).
// Defaults are compiled in; a config file (core/config.h) may override any of them.
#pragma once

#include <array>
#include <string>

#include "core/types.h"

namespace cms {

// One row of Table I (standard Denavit-Hartenberg): T_i^{i-1} = Rz(theta) Tz(d) Tx(a) Rx(alpha).
// Revolute: theta = theta_sign * q_i + theta_offset, d constant.  Prismatic: d = d_offset + q_i,
// theta = theta_offset.
struct DhRow {
  double a = 0.0;
  double d = 0.0;  // constant d, or the offset added to q_i for a prismatic axis
  double alpha = 0.0;
  double theta_offset = 0.0;
  double theta_sign = 1.0;
  bool prismatic = false;
};

// Axis limits, Table II.
struct AxisLimits {
  VecAxes q_min, q_max;     // position
  VecAxes v_max;            // |v| <= v_max
  VecAxes v_max_terminal;   // |v_N| <= v_max,N at the end of the horizon
  VecAxes u_max;            // |u| <= u_max (average acceleration, eq. 3)
};

// One channel of Table IV: H(s) = exp(-delay s) (b2 s^2 + b1 s + b0) / (s^2 + a1 s + a0).
struct VibrationChannel {
  double delay = 0.0;
  double b2 = 0.0, b1 = 0.0, b0 = 0.0;
  double a1 = 0.0, a0 = 0.0;
};

struct CmsParameters {
  // docs/model.md: timing.
  double sample_time = 0.012;  // t_s
  int stage_steps = 4;         // m, stage length T = m t_s
  // N. The default grid (docs/online.md, "The stage grid" and "Presets"): 48 stages of 12 ms, 48 of
  // 48 ms, 60 of 96 ms, an 8.64 s horizon, for two plans (online/control_cycle.h,
  // AlternativePlanOptions); one plan's is 4.8 s (horizon = 116, coarse_stages = 20: --preset=one_plan48);
  // the paper's is N = 60 uniform stages of 48 ms (2.88 s).
  int horizon = 156;
  // docs/online.md, "The stage grid" (online only): the first fine_stages of the N stages are one
  // sample t_s long, the last coarse_stages are coarse_stage_steps samples long, the others m t_s;
  // fine_stages = coarse_stages = 0 is the paper's uniform grid t0 + k T.
  int fine_stages = 48;
  int coarse_stages = 60;
  int coarse_stage_steps = 8;

  // docs/model.md, "Frames and signs": kinematics.
  std::array<DhRow, kNumDhAxes> dh;  // Table I
  Vec3 head_offset;                  // p, head point in flange frame 6 [m]
  Mat3 head_rotation;                // R_H6: columns are X_H, Y_H, Z_H in frame 6
  double cabin_radius = 0.504;       // radius of the cabin's curved rail (axis 7) [m]
  double cabin_zero = 1.55;          // q7 at which the cabin pitch phi is 0 [m]
  Vec3 gravity;                      // g_W [m/s^2]

  // Table II.
  AxisLimits limits;

  // Table III and docs/model.md: W_u = diag(w_u)^2, W_x = diag([w_q, w_v])^2, W_xN = diag([w_qN, w_vN])^2,
  // W_y = diag(w_y)^2.
  VecAxes w_u, w_q, w_v, w_q_terminal, w_v_terminal;
  VecY w_y;
  VecAxes q_neutral;  // x_neut = [q_neutral; 0]

  // Table IV and docs/model.md: per-channel vibration of the specific force, and the plant's delay of omega_H.
  std::array<VibrationChannel, 3> vibration;
  double angular_velocity_delay = 0.072;

  // docs/model.md, eq. (14) and Sec. III-D (online only). The defaults depart from the paper's
  // alpha = 0.1 and beta = 1 (docs/online.md, "Presets"; docs/gap.md has the measurements): the
  // tightening costs up to 0.16 of gap, and the safety filter, not the tightening, keeps every command
  // within Table II. beta = 0.3 damps the Gauss-Newton step enough that one step a cycle does not
  // overshoot where the reference asks more than the robot can give (with beta = 0.01 the command
  // alternated from sample to sample there), and less than beta = 1, which lags (docs/gap.md, "The
  // Levenberg-Marquardt term").
  int tightening_steps = 8;         // N_tight
  double tightening_alpha = 0.0;    // alpha (paper: 0.1)
  double levenberg_marquardt = 0.3;  // beta (paper: 1)

  // The stage length T = m t_s.
  double stage_time() const { return stage_steps * sample_time; }
  // The online stage grid: samples t_s from the start of stage 0 to the start of stage k (0 <= k <= N),
  // and the samples of stage k.
  int stage_offset(int k) const {
    if (k <= fine_stages) return k;
    const int coarse_start = horizon - coarse_stages;  // the first coarse stage
    if (k <= coarse_start) return fine_stages + (k - fine_stages) * stage_steps;
    return fine_stages + (coarse_start - fine_stages) * stage_steps + (k - coarse_start) * coarse_stage_steps;
  }
  int steps_of_stage(int k) const {
    return k < fine_stages ? 1 : k < horizon - coarse_stages ? stage_steps : coarse_stage_steps;
  }
  // The online prediction horizon, t_s stage_offset(N) [s].
  double horizon_time() const { return stage_offset(horizon) * sample_time; }
  // Upright rest value of the specific force f0 = (0, 0, -|g|) (docs/model.md, "Vibration model").
  Vec3 rest_specific_force() const { return Vec3(0.0, 0.0, -gravity.norm()); }
  // x_neut = [q_neutral; 0].
  VecX x_neutral() const {
    VecX x = VecX::Zero();
    x.head<kNumAxes>() = q_neutral;
    return x;
  }
};

// The paper's values (Tables I-IV) with the project's conventions (docs/model.md).
CmsParameters DefaultParameters();

// Throws ConfigError naming the offending key if a value is non-finite, out of range, or
// inconsistent (min > max, negative weight or limit, ...).
void ValidateParameters(const CmsParameters& params);

}  // namespace cms
