// A second start for the offline problem: the online controller's own motion over the recording.
//
// The offline problem (paper eq. 11-13) is not convex: the wrist (axes 4-6) reaches one cabin rotation
// in more than one way, and Ipopt finds the local optimum of its start (at rest in x_neut). The online
// controller, which sees only its horizon, sometimes chooses a better way than that optimum: on the
// battery's lateral doublet of 2 m/s^2, 3 s, Ipopt started from the online run reaches an objective of
// 0.095 against 0.131 from its own start (48 ms stages; 0.049 against 0.069 on 12 ms stages with a 10 s
// hold) (docs/offline.md, "A second start"). SolveOfflineFromTwoStarts
// solves from both and keeps the lower objective.
#pragma once

#include <string>

#include "core/parameters.h"
#include "io/recording.h"
#include "io/trajectory.h"
#include "offline/offline_solution.h"
#include "offline/offline_solver.h"

namespace cms {

// A closed-loop run (a Trajectory sampled at t_s: /q, /v the plant's state, /u the acceleration over
// each sample) as a warm start for the offline problem on the grid of `stage_steps` samples with
// `stages` stages: q_k, v_k at sample k m and u_k the mean of the run's u over samples k m .. k m + m - 1
// (the stage's average acceleration, eq. 3). Past the run's end the robot stays where the run left it,
// at rest. Throws InputError if the run is empty or not sampled at params.sample_time.
OfflineSolution WarmStartFromRun(const CmsParameters& params, const Trajectory& run, int stage_steps,
                                 int stages, OfflineModel model);

// The online controller's closed-loop run over `recording`: the default preset (online/presets.h) on
// params' model and weights, SM on the ideal plant or AM on the vibrating plant (per `model`), no
// sensor noise on the IMU (the run is only a start). Throws InputError if the recording is not sampled
// at params.sample_time.
Trajectory OnlineRunForStart(const CmsParameters& params, const Recording& recording, OfflineModel model);

// What SolveOfflineFromTwoStarts did.
struct TwoStartsReport {
  OfflineSummary first;         // from options' own start (`warm_start`, or at rest)
  OfflineSummary online;        // from the online run
  double online_run_wall_time = 0.0;  // [s] the closed-loop run
  bool online_start_taken = false;    // the returned solution is the one from the online run
};

// Solves the offline problem from `warm_start` (or at rest, as SolveOffline) and again from the online
// controller's run over the same recording, and returns the solution with the lower objective of eq.
// (11) among the converged ones (the first if neither converged; a solution that did not converge is
// taken only if the other did not either); its summary's wall_time is that of the whole call (both
// solves and the run), the report has each. The same errors as SolveOffline and OnlineRunForStart.
OfflineSolution SolveOfflineFromTwoStarts(const CmsParameters& params, const Recording& recording,
                                          const OfflineOptions& options, const OfflineSolution* warm_start,
                                          TwoStartsReport* report = nullptr);

}  // namespace cms
