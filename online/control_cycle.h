// One control cycle of the online controller, shared by the closed-loop simulation and the live runtime
// (docs/online.md, "The control cycle"): every sample t_s
//
//   1. the measurement guard checks the measurement against the Kalman filter's prediction and, if it is
//      usable, updates the filter with it (online/measurement_guard.h);
//   2. the supervisor sees the guard's verdict and the reference's age (online/supervisor.h);
//   3. in the states that run the controller (startup, cueing, washout) the controller guard checks the
//      estimate, the reference and the working trajectory, and the RTI controller feeds back
//      (cueing: output tracking; startup, washout: state tracking to x_neut); a QP that fails is counted
//      by the supervisor and, if a dump directory is set, kept for writing to HDF5;
//   4. in the other states (hold, fault_braking, fault_hold) the controller brakes, with no QP;
//   5. the filter predicts with the command's acceleration.
// Prepare() runs the controller's preparation for the next cycle (with the advanced step, the QP for the
// filter's prediction; Step() then only corrects it, docs/online.md).
//
// Real time: Prepare() and Step() never allocate (tests/online/control_cycle_test.cc). Writing a kept
// QP (WritePendingQpDump) allocates and does file I/O: call it outside the cycle.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/parameters.h"
#include "online/kalman_filter.h"
#include "online/measurement_guard.h"
#include "online/plan_worker.h"
#include "online/rti_controller.h"
#include "online/supervisor.h"

namespace cms {

// Two plans (docs/online.md, "Two plans"). The robot reaches one cabin rotation by turning the wrist
// (axes 4-6) one way or the mirror way, and the RTI plan follows the way it started on, which its horizon
// may misjudge. With `enabled`, a second RTI plan is kept, started on the plan's mirror way (axes 4 and 6
// reflected about their present positions), prepared every cycle for the same predicted state and
// reference and stepped from the plan's x0 (with AM the plan's vibration state, the one the commands sent
// make: the vibration is not measured, and after an exchange the next step's x0 keeps it); when its
// objective of eq. (11) is lower than the plan's by more than `margin` (a fraction) the two are exchanged,
// and the next command comes from it; they are also exchanged whenever the plan's prepared QP was
// refused and the second plan's accepted, so that a refused QP reaches the supervisor (and its fault stop
// after supervisor.max_consecutive_qp_failures) only when no accepted plan stands in for it. Every
// `check_interval` samples the second plan is started again on the mirror way if it no longer is another
// way (axis 4 nowhere on the horizon `distinct_wrist` [rad] from the plan's) or costs more than
// `useless_ratio` times the plan (with `wait_for_distinct_mirror`, only once the mirror is another way
// itself). Cueing only, with the advanced step (rti.advanced_step = 1); it doubles the preparation's work.
// With `parallel` the second plan is prepared on a worker thread (online/plan_worker.h) while the cycle's
// thread prepares the plan. The preparation waits for it up to `preparation_wait` [s] from its start and
// compares it there if it is ready; otherwise the comparison is left to the start of the next Step(),
// before its feedback, where it is made if the second plan is ready by then (without waiting: the
// worker has the whole cycle, the cycle's thread none of its time). One not ready then is late: not
// used in that cycle (counted in ControlCycle::alternative_late()); it takes the step it missed at the
// next preparation, or, if it still runs when that begins, right after the plan's preparation, and if
// it is not done by then either it is started again on the mirror way in the cycle after. Without
// `parallel` it is prepared after the plan on the cycle's thread, without a deadline: the same
// arithmetic (the commands are the same when none is late), and independent of the machine's load,
// which simulations want.
// The built-in values are the default's (docs/online.md, "Presets"): two plans, the second on the worker.
struct AlternativePlanOptions {
  bool enabled = true;
  bool parallel = true;
  double preparation_wait = 0.0;  // [s], with `parallel`
  double margin = 0.02;
  // An exchange on a small lead waits until the second plan has been lower by `margin` in this many
  // compared cycles in a row (1: at the first); one lower by `immediate_margin` (a fraction) or more,
  // and by `margin`, is taken at once. Right after a start on the mirror way the second plan's
  // objective falls fast and can dip a few per cent below the plan's for some cycles before it settles
  // above it (docs/gap.md, "The exchange's confirmations").
  int confirmations = 1;
  double immediate_margin = 0.2;
  int check_interval = 21;
  double distinct_wrist = 0.2;
  double useless_ratio = 3.0;
  // A start on the mirror way waits until the mirror is another way: until the plan turns axis 4 by at
  // least distinct_wrist / 2 somewhere on its horizon (the mirror then differs from it by distinct_wrist).
  // Meanwhile the second plan is not prepared: the cycle runs one plan.
  bool wait_for_distinct_mirror = true;
  // The Levenberg-Marquardt term beta of the second plan while it is the second (in its QP's R_k, as
  // levenberg_marquardt is the plan's); < 0: the plan's own. An exchange swaps the plans, not the
  // controllers: the plan sent to the robot is prepared with the plan's beta. Damped like the plan, the
  // second plan found the other way less often (docs/gap.md, "The Levenberg-Marquardt term").
  double levenberg_marquardt = 0.01;
  // The second plan's Gauss-Newton iterations per preparation and their budget [s] (as
  // rti.max_sqp_iterations and rti.preparation_budget, for the second plan's controller only; each
  // 0: the plan's own). On the worker the second plan has the whole cycle, and its iterations never delay an
  // answer: they only bring it closer to its way's optimum before it is compared.
  int max_sqp_iterations = 0;
  double preparation_budget = 0.0;
};

struct ControlCycleOptions {
  AlternativePlanOptions alternative;
  RtiOptions rti;
  KalmanOptions kalman;
  MeasurementGuardOptions guard;
  SupervisorOptions supervisor;
  SupervisorState initial_state = SupervisorState::kCueing;
  // Startup and washout end when every axis of the commanded state is this close to x_neut [m or rad]
  // and at rest (|v| <= rest_velocity_tolerance [m/s or rad/s]).
  double neutral_position_tolerance = 1e-3;
  double rest_velocity_tolerance = 1e-4;
  // Failed QPs (the solver's own failures, not injected ones) are written to this directory as
  // qp_failure_<time>s.h5 (docs/qp.md layout, replayable with LoadOcpQpData), at most one per
  // qp_dump_min_interval_s and qp_dump_max_files in all. Empty: none are kept.
  std::string qp_dump_directory;
  double qp_dump_min_interval_s = 1.0;
  int qp_dump_max_files = 10;

  bool IsValid(std::string* why) const;
};

// Reads the optional keys supervisor.max_consecutive_qp_failures,
// supervisor.max_consecutive_rejected_measurements, supervisor.max_consecutive_overruns,
// supervisor.max_consecutive_bad_datagrams, supervisor.late_answer_latency, supervisor.reference_timeout, guard.* (measurement guard),
// kalman.* (state estimator), cycle.neutral_position_tolerance, cycle.rest_velocity_tolerance,
// rti.brake_deceleration_fraction, rti.state_tracking_w_q (8), rti.state_tracking_w_v (8),
// rti.command_resolution (8), rti.advanced_step (0: FeedbackPhase::kQp, 1: kPredictor),
// rti.max_sqp_iterations, rti.preparation_budget (s), rti.injected_iteration_delay (s, tests: a slow machine),
// rti.first_plan_max_iterations, rti.first_plan_input_step, rti.first_plan_objective_stall,
// rti.qp_warm_start (0 cold, 1 primal, 2 primal-dual),
// qp_dump.min_interval, qp_dump.max_files, alternative_plan.enabled (0 or 1), alternative_plan.parallel
// (0 or 1), alternative_plan.wait_for_distinct_mirror (0 or 1), alternative_plan.margin
// ([0, 1)), alternative_plan.check_interval (samples), alternative_plan.distinct_wrist (rad),
// alternative_plan.useless_ratio (> 1), alternative_plan.levenberg_marquardt (>= 0),
// alternative_plan.confirmations (>= 1), alternative_plan.immediate_margin ([0, 1)),
// alternative_plan.preparation_wait (s, >= 0), alternative_plan.max_sqp_iterations (>= 0),
// alternative_plan.preparation_budget (s, >= 0). Throws ConfigError
// naming the key.
void ApplyControlCycleConfig(ConfigFile& config, ControlCycleOptions* options);

struct CycleInput {
  double time = 0.0;  // [s] of this sample
  VecAxes q_measured = VecAxes::Zero();
  Eigen::Vector2d v_measured_axes_0_7 = Eigen::Vector2d::Zero();
  // y_hat at the N + 1 stage times (perfect preview), or the present value held over the horizon.
  const std::vector<VecY>* preview = nullptr;
  double reference_age_s = 0.0;  // how old the newest reference sample is
};

struct CycleOutput {
  RtiCommand command;
  SupervisorState state = SupervisorState::kCueing;        // after this cycle
  TransitionReason transition = TransitionReason::kNone;   // the last transition of this cycle
  MeasurementVerdict verdict = MeasurementVerdict::kAccepted;
  RtiStatus rti_status = RtiStatus::kNotStarted;
  qp::SolverStatus qp_status = qp::SolverStatus::kNotSolved;
  int qp_iterations = 0;
  bool qp_ran = false;
};

template <typename Model>
class ControlCycle {
 public:
  using State = typename Model::State;
  using Controller = RtiController<Model>;

  // x_initial: the axis state the robot starts in (the filter's prior and the controller's rest plan).
  // Throws std::invalid_argument on invalid options.
  ControlCycle(const CmsParameters& params, const ControlCycleOptions& options, const VecX& x_initial);
  ControlCycle(const ControlCycle&) = delete;  // the worker thread of two plans refers to this object
  ControlCycle& operator=(const ControlCycle&) = delete;

  // Starts again at rest in x_initial with the supervisor in `initial` (e.g. once the robot's first
  // pose is known): the controller's plan, the filter, the guard's and the supervisor's counts. Never
  // allocates; throws std::invalid_argument if x_initial is not finite.
  void Restart(const VecX& x_initial, SupervisorState initial);

  // The controller's preparation for the next cycle. preview: that cycle's reference (as
  // CycleInput::preview), for the advanced step (FeedbackPhase::kPredictor), which solves the QP here
  // for the filter's prediction; without it the QP waits for Step(). Startup and washout track the
  // rest reference either way.
  void Prepare(const std::vector<VecY>* preview = nullptr);
  // The next Prepare() that solves the plan's QP converges it (RtiController::PrepareConverged: up to
  // rti.first_plan_max_iterations Gauss-Newton iterations, no time budget) instead of taking
  // rti.max_sqp_iterations within the budget: for the plan prepared before the first cycle, where
  // nothing waits for it (the closed-loop simulation's start), never inside a running cycle.
  void ConvergeNextPlan() { converge_next_plan_ = true; }
  // With two plans that preparation converges the plan's mirror way too, for the same state and
  // reference, and keeps the way whose converged objective of eq. (11) is lower by the exchange's
  // margin (both converged: a comparison of two ways, not of two iterates).
  // The Gauss-Newton iterations the converged plan took (0 before one was prepared), its mirror's (0
  // if none was converged: one plan, or the plan keeps the wrist within distinct_wrist / 2), and
  // whether the mirror was taken.
  int first_plan_iterations() const { return first_plan_iterations_; }
  int first_mirror_iterations() const { return first_mirror_iterations_; }
  bool first_plan_mirrored() const { return first_plan_mirrored_; }
  // The objectives of eq. (11) of the two converged ways for sample 0, before the choice: the plan
  // converged from the rest plan, and its mirror (NaN where none was converged).
  double first_plan_objective() const { return first_plan_objective_; }
  double first_mirror_objective() const { return first_mirror_objective_; }
  CycleOutput Step(const CycleInput& input);

  // Supervisor events from outside the cycle (allocation-free).
  void RequestStop(double time) { supervisor_.OnStopRequest(time); }
  void EndOfReference(double time) { supervisor_.OnEndOfReference(time); }
  // Explicit recovery from hold or fault_hold: the plan restarts from the commanded state (with its
  // velocity, at most cycle.rest_velocity_tolerance in hold, kept so that the next command is filtered
  // from where the robot moves), and the supervisor enters startup (or cueing at x_neut). False if the
  // supervisor is in another state.
  bool Reset(double time);

  // Writes the kept failed QP, if any; returns its path, or "" if none was pending. Allocates.
  std::string WritePendingQpDump();

  // The controller whose plan the commands follow (with two plans, the better one: the plans are
  // exchanged between it and alternative(), the controller stays).
  Controller& controller() { return controller_; }
  const Controller& controller() const { return controller_; }
  const Controller& alternative() const { return alternative_; }
  // Tests: the second plan, e.g. for InjectIterationDelay(). With `parallel`, touch it only while
  // plan_worker() is idle (before the first Prepare(), or after a Step() of a cycle that compared it).
  Controller& mutable_alternative() { return alternative_; }
  long alternative_swaps() const { return alternative_swaps_; }      // plans exchanged
  long alternative_restarts() const { return alternative_restarts_; }  // second plan started on the mirror way
  long alternative_late() const { return alternative_late_; }  // parallel: not ready by the next Step()
  long alternative_waits() const { return alternative_waits_; }  // cycles waiting for a distinct mirror
  // The worker thread that prepares the second plan (two plans, parallel), or nullptr.
  PlanWorker* plan_worker() { return worker_.get(); }
  // The wall time of the last Prepare() (both plans with two plans; in parallel, the second plan's
  // only as far as the preparation waited for it) [s].
  double last_preparation_time_s() const { return last_preparation_s_; }
  // The wall time the last Step() took before its feedback to compare the plans and exchange them, a
  // comparison the preparation left to it (parallel two plans), else 0 [s]: part of the answer's time.
  double last_exchange_time_s() const { return last_exchange_s_; }
  const Supervisor& supervisor() const { return supervisor_; }
  Supervisor& mutable_supervisor() { return supervisor_; }
  const MeasurementGuard& guard() const { return guard_; }
  const AxisKalmanFilter& kalman() const { return kalman_; }
  AxisKalmanFilter& mutable_kalman() { return kalman_; }
  const ControlCycleOptions& options() const { return options_; }
  int qp_dumps_written() const { return dumps_written_; }

 private:
  bool CommandAtNeutral() const;
  // Two plans: the second plan set up for this cycle's preparation and, in parallel, started on the
  // worker (false if it is not prepared in this cycle), its preparation finished or waited for and the
  // comparison (Prepare), its step (Step).
  bool BeginAlternative(const std::vector<VecY>& preview);
  // mirror_x_, mirror_u_: the plan as the next preparation moves it on, the wrist turned the mirror way.
  void MirrorPlan();
  // The plan's largest turn of axis 4 from its present position on the horizon.
  double WristTurn() const;
  // ConvergeNextPlan() with two plans: the mirror converged and the lower of the two kept.
  void ConvergeMirrorAndChoose(const std::vector<VecY>& preview);
  void RunAlternativeJob();  // everything done to the second plan in a cycle (on the worker with `parallel`)
  void FinishAlternative(const std::vector<VecY>& preview, std::chrono::steady_clock::time_point start);
  void CompareAlternative(double j_plan);  // the second plan prepared: exchange, or check it is useful
  void WaitForWorker();

  CmsParameters params_;
  ControlCycleOptions options_;
  Controller controller_;
  Controller alternative_;  // two plans: the second one
  std::vector<State> mirror_x_;  // the plan on the mirror way, before it becomes the second plan
  std::vector<VecU> mirror_u_;
  bool alternative_prepared_ = false;       // prepared in this cycle's Prepare(): Step() steps it
  bool alternative_restart_pending_ = true;  // start it on the mirror way at the next Prepare()
  bool alternative_late_in_flight_ = false;  // parallel: this cycle's preparation of it was late
  bool alternative_compare_pending_ = false;  // parallel: not ready within the wait, Step() compares
  bool converge_next_plan_ = false;
  int first_plan_iterations_ = 0;
  int first_mirror_iterations_ = 0;
  bool first_plan_mirrored_ = false;
  double first_plan_objective_ = std::numeric_limits<double>::quiet_NaN();
  double first_mirror_objective_ = std::numeric_limits<double>::quiet_NaN();
  bool alternative_retry_ = false;            // parallel: a late job ran on at the preparation's start
  double pending_j_plan_ = 0.0;               // the plan's objective for that comparison
  bool alternative_step_deferred_ = false;   // Step() kept its step for the next preparation:
  State deferred_x0_ = State::Zero();        // the plan's x0: the estimate and the vibration state (AM),
  VecX deferred_x_command_ = VecX::Zero();   // the commanded state before the feedback,
  std::vector<VecY> alternative_step_preview_;  // the reference
  // The job's inputs (set by BeginAlternative, read by RunAlternativeJob) and outputs.
  bool job_step_ = false;
  State job_x0_ = State::Zero();        // the step's x0, commanded state and reference
  VecX job_x_command_ = VecX::Zero();
  std::vector<VecY> job_step_preview_;
  bool job_restart_ = false;
  VecX job_command_state_ = VecX::Zero();
  bool job_broken_ = false;
  double job_objective_ = 0.0;
  int samples_since_check_ = 0;
  long alternative_swaps_ = 0;
  long alternative_restarts_ = 0;
  long alternative_late_ = 0;
  long alternative_waits_ = 0;
  // AM: the vibration state the robot has, the plan's node 0 before an exchange in this cycle; x0 takes
  // it in the step after the exchange (the plan taken in predicted its own motion's vibration).
  bool exchanged_ = false;
  State exchanged_vibration_ = State::Zero();
  int alternative_lower_count_ = 0;  // compared cycles in a row with the second plan lower by the margin
  VecX alternative_x0_ = VecX::Zero();    // the job's copies of the predicted state
  std::vector<VecY> alternative_preview_;  // and of the reference (the caller's may change meanwhile)
  double last_preparation_s_ = 0.0;
  double last_exchange_s_ = 0.0;
  AxisKalmanFilter kalman_;
  MeasurementGuard guard_;
  Supervisor supervisor_;
  std::vector<VecY> rest_preview_;  // (f0, 0) at every stage: the reference of state tracking
  typename Controller::Qp failed_qp_;
  typename Controller::QpSolution failed_solution_;
  qp::SolverStatus failed_status_ = qp::SolverStatus::kNotSolved;
  double failed_time_ = 0.0;
  double last_dump_time_ = -1e300;
  bool dump_pending_ = false;
  int dumps_written_ = 0;
  std::unique_ptr<PlanWorker> worker_;  // last: destroyed (joined) before what its job uses
};

using SmControlCycle = ControlCycle<PlainStageModel>;
using AmControlCycle = ControlCycle<AugmentedStageModel>;
extern template class ControlCycle<PlainStageModel>;
extern template class ControlCycle<AugmentedStageModel>;

}  // namespace cms
