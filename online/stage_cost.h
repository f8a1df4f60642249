// The stage cost of the optimal control problem (paper eq. 12, docs/model.md) evaluated on data, to compare a
// closed-loop run with an offline solution (cms_compare):
//   l(x, u) = ||y - y_hat||^2_{W_y} + ||x - x_hat||^2_{W_x} + ||u||^2_{W_u},
//   W_y = diag(w_y)^2, W_x = diag([w_q; w_v])^2, W_u = diag(w_u)^2, reference input u_hat = 0.
//
// Comparing on the same footing: a closed-loop run is sampled at t_s, an offline solution at the stage
// length T = m t_s. Their objectives are not comparable (the run has none; the offline one sums N
// stages of length T plus a terminal cost). The mean stage cost below is the average of l over the
// rows of a uniformly sampled trajectory, i.e. (1 / duration) * integral of l dt up to the sampling,
// which does not depend on the sample time. The terminal cost l_N is not included.
#pragma once

#include <array>
#include <limits>

#include "core/parameters.h"
#include "core/types.h"
#include "io/trajectory.h"

namespace cms {

// eq. (12) with u_hat = 0.
double StageCost(const CmsParameters& params, const VecY& y, const VecY& y_reference, const VecX& x,
                 const VecX& x_reference, const VecU& u);

// Which output of a trajectory enters the stage cost.
enum class OutputSource {
  kModel,     // /y_model: the output of the model the controller used
  kMeasured,  // /y_measured: the plant's IMU (closed-loop runs only)
};
const char* ToString(OutputSource source);

// Mean of StageCost over the rows i of `trajectory` with t_begin <= time(i) <= t_end, with y the chosen
// output, y_hat = /y_reference, x = [/q; /v], u = /u and the constant state reference x_reference
// (x_neut for washout, docs/model.md). Throws InputError if kMeasured is asked of a trajectory without
// /y_measured or if no row falls in the window.
double MeanStageCost(const CmsParameters& params, const Trajectory& trajectory, const VecX& x_reference,
                     OutputSource source = OutputSource::kModel,
                     double t_begin = -std::numeric_limits<double>::infinity(),
                     double t_end = std::numeric_limits<double>::infinity());

// The tracking part of eq. (12), ||y - y_hat||^2_{W_y}, averaged like MeanStageCost over the rows in
// [t_begin, t_end]: the weighted output error the person feels, without the state and input terms
// (which differ between a plan and a run only by how each washes out). Same errors as MeanStageCost.
double MeanOutputCost(const CmsParameters& params, const Trajectory& trajectory,
                      OutputSource source = OutputSource::kModel,
                      double t_begin = -std::numeric_limits<double>::infinity(),
                      double t_end = std::numeric_limits<double>::infinity());

// The state and input part of eq. (12), ||x - x_hat||^2_{W_x} + ||u||^2_{W_u}, averaged like MeanStageCost
// over the rows in [t_begin, t_end]: with MeanOutputCost over the same rows it is MeanStageCost. Apart,
// it compares a run's own stage cost with an optimum's when the run's output is its aligned IMU
// (ImuAlignedWithReference keeps no state). Throws InputError if no row falls in the window.
double MeanStateInputCost(const CmsParameters& params, const Trajectory& trajectory, const VecX& x_reference,
                          double t_begin = -std::numeric_limits<double>::infinity(),
                          double t_end = std::numeric_limits<double>::infinity());

// The run's IMU aligned with the reference: channel c of row i is the IMU (/y_measured) at row i + d_c,
// d_c the plant's pure delay of that channel in samples (PlantSimulator::delay_samples(); docs/model.md,
// "Vibration model": 8, 6, 6 for f and 6 for omega_H at 12 ms, none on the ideal plant), as the paper's
// Table V shifts its measurements by the identified delay. The pure delay is part of the identified
// response from command to measurement; no controller here models it, and an offline optimum (a
// model's output) has none, so the unaligned IMU would count 72-96 ms of lag as tracking error. The
// result has /time, /y_reference and /y_measured of the first n - max d_c rows (the last have no
// aligned IMU), for MeanOutputCost(..., OutputSource::kMeasured). Throws InputError if a delay is
// negative, the run has no /y_measured or /y_reference row per /time, or it is not longer than the
// largest delay.
Trajectory ImuAlignedWithReference(const Trajectory& run, const std::array<int, kNy>& delay);

// The command's chatter: the largest over the axes of the RMS of (u_{i+1} - 2 u_i + u_{i-1}) / 4 over the
// rows of /u (m/s^2 or rad/s^2). For u_i = s_i + a (-1)^i about a smooth s it is a: the amplitude of an
// acceleration that alternates from sample to sample (a period of 2 t_s, 41.7 Hz at 12 ms), which the
// person feels as vibration and the optimum never makes. A smooth command gives the RMS of its own
// second difference / 4 (t_s^2 |u''| / 4, about 1e-3 on the test signals). 0 for fewer than 3 rows.
// *axis (optional) gets the axis (0-based) of the largest.
double CommandChatter(const Trajectory& trajectory, int* axis = nullptr);

// A plan on the stage grid (an offline solution: rows at t0 + k T, input u_k held over stage k) as
// the motion the robot would really make, sampled at t_s: K m + 1 rows, states simulated sample by
// sample (eq. 5), y_model from the plan's model (SM: y of eq. 10; AM: y_v of eq. 16 with w simulated
// from 0), y_reference = the first K m + 1 rows of y_reference_at_ts (a closed-loop run's reference of
// the same recording). The mean stage cost of this trajectory and of a closed-loop run measure both on
// the same t_s grid; at the stage times alone an offline plan looks better than the motion it makes,
// because the reference changes inside a stage. Throws InputError if the plan's stage_time is not a
// multiple of t_s or the reference has fewer rows.
Trajectory SamplePlanAtSampleTime(const CmsParameters& params, const Trajectory& plan,
                                  const Eigen::MatrixXd& y_reference_at_ts);

}  // namespace cms
