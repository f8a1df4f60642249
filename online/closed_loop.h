// Closed-loop simulation of a recording (SPEC 7, 9): at every sample t_s the RTI controller gets the
// Kalman filter's state estimate and the reference at its next N + 1 stage times (perfect preview, as
// in the paper's experiments), prepares and feeds back; the plant follows the increment and its IMU
// is recorded. The result is a Trajectory at t_s with /y_measured and /timing.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/parameters.h"
#include "io/recording.h"
#include "io/trajectory.h"
#include "online/kalman_filter.h"
#include "online/plant.h"
#include "online/rti_controller.h"

namespace cms {

enum class ControllerModel { kSm, kAm };
// "sm" / "am" (any case); throws InputError on anything else.
ControllerModel ParseControllerModel(const std::string& text);
const char* ToString(ControllerModel model);  // "SM" / "AM"

struct ClosedLoopOptions {
  ControllerModel model = ControllerModel::kSm;
  RtiOptions rti;
  PlantOptions plant;
  // The run starts at rest in a known state (x_neut or the warm start's x_0), so the filter's prior
  // is as tight as the sensors (a wide prior makes the first seconds' estimates, and so the commands,
  // noisy: on the bundled recording that doubled the f_y error of the first 15 s).
  KalmanOptions kalman = TightPrior();
  static KalmanOptions TightPrior() {
    KalmanOptions k;
    k.initial_std_q = 1e-4;
    k.initial_std_v = 1e-3;
    return k;
  }
  // Warm start from an offline solution of the same recording (stage_time must be m t_s): the
  // working trajectory starts on it; with track_warm_start_states the controller tracks its states
  // instead of x_neutral.
  const Trajectory* warm_start = nullptr;
  bool track_warm_start_states = false;
  // Faults to inject at given steps (tests of the fallback path).
  std::vector<std::pair<int, InjectedFault>> faults;
  // Called after every step with (step, total); the callee decides how often to print.
  std::function<void(int, int)> progress;
};

struct ClosedLoopSummary {
  RtiSummary rti;
  double wall_time_s = 0.0;
  // Largest excursion of the plant beyond Table II (position, velocity, applied acceleration), in the
  // axis' units; <= 0 means every limit held.
  double max_limit_violation = 0.0;
  std::vector<double> preparation_time_s, feedback_time_s;  // per step
};

// Runs the closed loop over the whole recording. Throws InputError if the recording's sample time is
// not t_s, it is shorter than one stage, or the warm start does not fit.
Trajectory RunClosedLoop(const CmsParameters& params, const Recording& reference,
                         const ClosedLoopOptions& options, ClosedLoopSummary* summary = nullptr);

// Median, 99th percentile and maximum of a sample (nearest-rank percentiles).
struct TimingStats {
  double median = 0.0, p99 = 0.0, max = 0.0;
};
TimingStats ComputeTimingStats(std::vector<double> samples);

}  // namespace cms
