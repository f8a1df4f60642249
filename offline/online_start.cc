#include "offline/online_start.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "io/errors.h"
#include "online/closed_loop.h"

namespace cms {
namespace {

// A run's sample time and a recording's may differ by rounding in a file, not more.
constexpr double kSampleTimeTolerance = 1e-9;

}  // namespace

OfflineSolution WarmStartFromRun(const CmsParameters& params, const Trajectory& run, int stage_steps,
                                 int stages, OfflineModel model) {
  const int n = static_cast<int>(run.time.size());
  if (n < 1 || run.q.rows() != n || run.v.rows() != n || run.u.rows() != n) {
    throw InputError("the run to start from is empty or its /q, /v, /u and /time differ in length");
  }
  if (n >= 2 && std::abs((run.time(1) - run.time(0)) - params.sample_time) > kSampleTimeTolerance) {
    throw InputError("the run to start from is not sampled at t_s = " + std::to_string(params.sample_time) + " s");
  }
  if (stage_steps < 1 || stages < 1) throw InputError("a warm start needs stage_steps >= 1 and stages >= 1");
  OfflineSolution w;
  w.model = model;
  w.stage_steps = stage_steps;
  w.sample_time = params.sample_time;
  w.stage_time = stage_steps * params.sample_time;
  w.time = Eigen::VectorXd::LinSpaced(stages + 1, 0.0, stages * w.stage_time);
  w.q.resize(stages + 1, kNumAxes);
  w.v.setZero(stages + 1, kNumAxes);
  w.u.setZero(stages + 1, kNumAxes);
  w.w.setZero(stages + 1, 6);
  for (int k = 0; k <= stages; ++k) {
    const int i = k * stage_steps;
    w.q.row(k) = run.q.row(std::min(i, n - 1));
    if (i >= n) continue;  // at rest where the run left the robot
    w.v.row(k) = run.v.row(i);
    if (k == stages) continue;  // there is no u_K (eq. 11)
    const int end = std::min(i + stage_steps, n);
    w.u.row(k) = run.u.middleRows(i, end - i).colwise().sum() / stage_steps;
  }
  return w;
}

Trajectory OnlineRunForStart(const CmsParameters& params, const Recording& recording, OfflineModel model) {
  if (std::abs(recording.sample_time - params.sample_time) > kSampleTimeTolerance) {
    throw InputError("the online start needs the recording sampled at t_s = " + std::to_string(params.sample_time) +
                     " s (it is sampled at " + std::to_string(recording.sample_time) + " s)");
  }
  CmsParameters online = params;
  ClosedLoopOptions o;
  ApplyPreset("default", &online, &o);
  o.model = model == OfflineModel::kAm ? ControllerModel::kAm : ControllerModel::kSm;
  o.plant.kind = model == OfflineModel::kAm ? PlantKind::kVibration : PlantKind::kIdeal;
  o.plant.imu_force_noise = o.plant.imu_rate_noise = 0.0;
  return RunClosedLoop(online, recording, o);
}

OfflineSolution SolveOfflineFromTwoStarts(const CmsParameters& params, const Recording& recording,
                                          const OfflineOptions& options, const OfflineSolution* warm_start,
                                          TwoStartsReport* report) {
  OfflineSolution first = SolveOffline(params, recording, options, warm_start);
  const auto run_start = std::chrono::steady_clock::now();
  const Trajectory run = OnlineRunForStart(params, recording, options.model);
  const double run_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
  const int m = options.stage_steps > 0 ? options.stage_steps : params.stage_steps;
  const OfflineSolution warm = WarmStartFromRun(params, run, m, first.num_stages(), options.model);
  OfflineSolution second = SolveOffline(params, recording, options, &warm);
  const bool first_ok = Converged(first.summary.status), second_ok = Converged(second.summary.status);
  const bool take_second =
      second_ok && (!first_ok || second.summary.objective < first.summary.objective);
  if (report != nullptr) {
    report->first = first.summary;
    report->online = second.summary;
    report->online_run_wall_time = run_time;
    report->online_start_taken = take_second;
  }
  const double total = first.summary.wall_time + run_time + second.summary.wall_time;
  OfflineSolution& taken = take_second ? second : first;
  taken.summary.wall_time = total;  // the whole call
  return std::move(taken);
}

}  // namespace cms
