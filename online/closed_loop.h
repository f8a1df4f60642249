// Closed-loop simulation of a recording (docs/formats.md): at every sample t_s the RTI controller gets the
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
#include "online/control_cycle.h"
#include "online/kalman_filter.h"
#include "online/plant.h"
#include "online/rti_controller.h"
#include "online/supervisor.h"

namespace cms {

enum class ControllerModel { kSm, kAm };
// "sm" / "am" (any case); throws InputError on anything else.
ControllerModel ParseControllerModel(const std::string& text);
const char* ToString(ControllerModel model);  // "SM" / "AM"

// Faults the closed-loop simulation can inject (cms_online --fault=KIND@TIME[:COUNT]); each lasts COUNT
// consecutive samples from the first sample at or after TIME (docs/online.md, "Fault injection").
enum class FaultKind {
  kNanMeasurement = 1,     // every measured position and velocity is NaN
  kMeasurementJump = 2,    // every measured position is off by kInjectedJump (m or rad)
  kQpFailure = 3,          // the QP's result is refused as if the solver had failed
  kStaleReference = 4,     // the reference stops updating (the preview of the last fresh sample is held)
  kNonFiniteSolution = 5,  // the QP's solution carries a NaN
};
constexpr double kInjectedJump = 0.25;
const char* ToString(FaultKind kind);  // "nan_measurement", ...

struct FaultInjection {
  FaultKind kind = FaultKind::kQpFailure;
  int step = 0;   // first sample
  int count = 1;  // consecutive samples
};
// "KIND@TIME[:COUNT]" with TIME in seconds from the start of the recording (>= 0) and COUNT >= 1
// (default 1). Throws InputError naming the text on anything else.
FaultInjection ParseFaultInjection(const std::string& text, double sample_time);

struct ClosedLoopOptions {
  ControllerModel model = ControllerModel::kSm;
  RtiOptions rti;
  PlantOptions plant;
  // The simulated plant's own parameters (its vibration model and delays, e.g. from a plant config
  // that differs from the controller's model); null: the controller's parameters. Not owned.
  const CmsParameters* plant_params = nullptr;
  // The run starts at rest in a known state (x_neut or the warm start's x_0), so the filter's prior
  // is as tight as the sensors (a wide prior makes the first seconds' estimates, and so the commands,
  // noisy: on the bundled recording that doubled the f_y error of the first 15 s).
  KalmanOptions kalman = TightPrior();
  // Measurement guard, supervisor, braking and failed-QP dumps (the control cycle's options; its rti
  // and kalman members are taken from the two above).
  ControlCycleOptions cycle;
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
  // Faults to inject.
  std::vector<FaultInjection> faults;
  // > 0: each step starts this long [s] after the previous one's start (on the steady clock, as the
  // live runtime's cycles follow the robot's datagrams), the next preparation right after it, so that
  // a second plan prepared on the worker thread has the rest of the cycle to finish, as it has live
  // (docs/online.md, "Two plans"); one not ready by the next step is late. 0: the cycles run back to
  // back, each step once the second plan is done: the one-thread arithmetic, never late. The
  // arithmetic is the same either way when no second plan is late.
  double cycle_period_s = 0.0;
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
  // The supervisor at the end: its state, the reason of the first fault (kNone if none), the
  // transitions in order; the guard's replacements.
  SupervisorState final_state = SupervisorState::kCueing;
  TransitionReason fault_reason = TransitionReason::kNone;
  std::vector<SupervisorTransition> transitions;
  long measurements_replaced = 0;
  long qp_failures = 0;  // steps whose QP result was refused
  std::vector<std::string> qp_dumps;  // files written
  bool ended_in_fault() const { return IsFault(final_state); }
};

// Per-step record of the supervision, for the run file's /supervisor group (docs/formats.md).
struct SupervisorTrace {
  Eigen::VectorXd state;                 // SupervisorState code per step
  Eigen::VectorXd measurement_replaced;  // 1 where the guard replaced the measurement
  Eigen::VectorXd fault_injected;        // FaultKind code injected at the step (0: none; the largest
                                         // code if several)
  Eigen::VectorXd reference_age;         // [s]
  Eigen::VectorXd rti_status;            // RtiStatus code per step
  std::vector<SupervisorTransition> transitions;
  std::vector<FaultInjection> faults;
};

// Writes run (a Trajectory) with a /supervisor group from trace: state, measurement_replaced,
// fault_injected, reference_age, rti_status (n), transitions (k x 4: time, from, to, reason), faults
// (m x 3: kind, time, count), each code's names as a string attribute. Throws InputError.
void WriteRunWithSupervisor(const Trajectory& run, const SupervisorTrace& trace, double sample_time,
                            const std::string& path);

// Applies the preset `name` (online/presets.h: its core keys to *params, its rti.* and kalman.* keys to
// options->rti and options->kalman, the members RunClosedLoop takes over those of options->cycle).
// Throws InputError for an unknown preset.
void ApplyPreset(const std::string& name, CmsParameters* params, ClosedLoopOptions* options);

// Runs the closed loop over the whole recording. Throws InputError if the recording's sample time is
// not t_s, it is shorter than one stage, or the warm start does not fit.
Trajectory RunClosedLoop(const CmsParameters& params, const Recording& reference,
                         const ClosedLoopOptions& options, ClosedLoopSummary* summary = nullptr,
                         SupervisorTrace* trace = nullptr);

// Checks that an offline solution fits a reference as a warm start: at least 2 finite rows, a first state
// within the limits, the controller's stage time, the reference's span. Throws InputError.
void CheckWarmStart(const CmsParameters& params, const Recording& reference, const Trajectory& warm_start);
// An offline plan (stage time m t_s) as a working trajectory on the online stage grid of params: its
// states at the starts of stages 0..N (interpolated, held past its end) and its inputs there.
// Allocates: build it outside the real-time path.
template <typename Model>
struct PlanStart {
  std::vector<typename Model::State> x;
  std::vector<VecU> u;
};
template <typename Model>
PlanStart<Model> PlanAsWorkingTrajectory(const Trajectory& plan, const CmsParameters& params);
// Starts the controller's working trajectory on an offline plan (PlanAsWorkingTrajectory).
template <typename Model>
void StartOnPlan(const Trajectory& plan, RtiController<Model>* controller) {
  const PlanStart<Model> start = PlanAsWorkingTrajectory<Model>(plan, controller->params());
  controller->SetWorkingTrajectory(start.x, start.u);
}

// Median, 99th percentile and maximum of a sample (nearest-rank percentiles).
struct TimingStats {
  double median = 0.0, p99 = 0.0, max = 0.0;
};
TimingStats ComputeTimingStats(std::vector<double> samples);

}  // namespace cms
