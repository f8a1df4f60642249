// The real-time iteration (RTI) controller of paper Sec. III-D: at every position-controller sample
// t_s one Gauss-Newton QP of problem (11)-(14) is solved around a working trajectory on the stage
// grid t0 + k T (T = m t_s), in two separately timed phases (acados style):
//
//   Prepare():  shifts the working trajectory by t_s (if a feedback has happened since the last
//               preparation), linearises outputs and stage transitions along it (jets) and builds the
//               QP in the increments (dx_k, du_k): Gauss-Newton Hessian blocks
//                 Q_k = 2/N (C_x' W_y C_x + W_x),  S_k = 2/N C_u' W_y C_x,
//                 R_k = 2/N (C_u' W_y C_u + W_u + beta I)        (beta: the Levenberg-Marquardt term),
//               gradients without the reference, the dynamics gaps, the tightened bounds of eq. (14)
//               and the terminal velocity bound |v_N| <= v_max,N.
//   Feedback(x0, reference): adds the reference to the gradients, embeds the initial value
//               dx_0 = x0 - x_bar_0, solves the QP, updates the working trajectory, and returns the
//               position increment Delta = t_s v0 + t_s^2 u0 (eq. 4) at once, after the safety filter.
//
// The shift by t_s on the 48 ms grid (docs/online.md): the new stage k starts at t0 + t_s + k T. Its
// state is the old plan sampled there, x_bar_k <- Phi_ts(x_bar_k, u_bar_k) (one sample of constant
// input, exact for a consistent plan: x_bar_0 becomes the state the plant reaches under the command
// just sent), and its input is the old plan's average over the new stage window,
// u_bar_k <- ((m - 1) u_bar_k + u_bar_{k+1}) / m (u_bar_N := u_bar_{N-1}); beyond the horizon the
// plan rests (x_bar_N <- Phi_ts(x_bar_N, 0)). The gaps this leaves are closed by the QP's b_k.
//
// Safety: the controller keeps the commanded axis state (q_cmd, v_cmd): the sum of the increments
// sent and the last increment / t_s, which the position controller follows (eq. 2). The increment
// Delta = t_s v0 + t_s^2 u0 of eq. (4) from the estimate x0 is re-expressed as the acceleration it
// commands from (q_cmd, v_cmd) and passed through SafetyFilter there, so whatever the QP returns and
// whatever the estimate says, the command sequence never leaves Table II's limits (and always stays
// able to stop). If the QP does not solve or its result is not finite, the controller follows the
// previous plan (already shifted), braked to the limits by the filter, counts the event, and
// recovers on the next good solve.
//
// Real time: all memory is sized in the constructor; Prepare() and Feedback() never allocate
// (tests/online/rti_controller_test.cc proves it).
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "core/parameters.h"
#include "online/controller_model.h"
#include "online/qp/riccati_ipm_solver.h"
#include "online/safety_filter.h"

namespace cms {

// Where the QP is solved (docs/online.md, "Advanced-step feedback").
enum class FeedbackPhase {
  kQp,         // the paper's RTI: Feedback() embeds the estimate and solves the QP
  kPredictor,  // advanced step: Prepare(x0_predicted, reference) solves the QP for the state the
               // estimator predicts; Feedback() corrects its first input to first order for the
               // estimate and the reference it is given (the solver's tangential predictor)
};
const char* ToString(FeedbackPhase phase);

struct RtiOptions {
  qp::SolverOptions qp;
  // The default: the QP in the preparation (the answer latency is the predictor's, ~0.02 ms against
  // the QP's ~2 ms for AM; the closed-loop cost is the paper's RTI's within 1 %, docs/online.md).
  FeedbackPhase feedback_phase = FeedbackPhase::kPredictor;
  // FeedbackPhase::kPredictor: up to this many Gauss-Newton iterations (linearise, solve) in one
  // preparation, for the same predicted state; a further one starts only if the preparation, with one
  // more iteration as long as the last, stays within preparation_budget_s (deadline-aware: the answer
  // never waits for them, they improve the plan it is taken from).
  int max_sqp_iterations = 1;
  double preparation_budget_s = 0.006;
  // The first plan (PrepareConverged; the closed-loop simulation's preparation before its first
  // sample, where no cycle waits): Gauss-Newton iterations for the same predicted state until the
  // QP's step in every input is at most first_plan_input_step [m/s^2 or rad/s^2], at most
  // first_plan_max_iterations, without a time budget. The cycles after it take max_sqp_iterations
  // each. 1: the first plan is one iteration from the working trajectory, as every other
  // (docs/online.md, "The first plan").
  int first_plan_max_iterations = 1000;
  double first_plan_input_step = 1e-4;
  // ... or once the plan's objective of eq. (11) after the step, J_i, is within this fraction of
  // J_{i-2} and not above J_{i-1}: Gauss-Newton has stalled, or alternates between two iterates (a
  // 2-cycle, where the input step stays large), and stops on the lower one. < 0: never.
  double first_plan_objective_stall = 1e-9;
  // Fault injection for tests of the deadline-aware loop (a slow machine): every Gauss-Newton iteration
  // of the preparation lasts at least this long (busy wait). 0 in operation.
  double injected_iteration_delay_s = 0.0;
  // Accept a QP that stopped at its iteration limit if its residuals are below these (an RTI
  // step needs a good direction, not a converged one); otherwise it is a failure.
  double accept_max_iterations_residual = 1e-4;
  // Track the state reference given with SetStateReference (e.g. an offline solution) instead of
  // x_neutral (the washout of Sec. III-C).
  bool track_state_reference = false;
  // State tracking (TrackingMode::kState: startup and washout to x_neut, paper Sec. III-C): W_y = 0,
  // no tightening, and these state weights (per axis; W_x = diag(w_q, w_v)^2). Unlike the cueing
  // weights, every axis is pulled to x_neut (axis 1 too), and the cabin rail (axis 7, v_max 0.01 m/s)
  // is not held back by its cueing velocity weight of 5000 (with it, 4.6 cm of axis 7 take minutes).
  VecAxes state_tracking_w_q = (VecAxes() << 1, 1, 1, 1, 1, 1, 1, 100).finished();
  VecAxes state_tracking_w_v = (VecAxes() << 1, 1, 1, 1, 1, 1, 1, 100).finished();
  // Braking (Brake()): the deceleration towards rest, as a fraction of each axis' u_max. The safety
  // filter brakes harder where a position limit needs it.
  double brake_deceleration_fraction = 0.5;
  // Resolution of the command on its way to the robot, per axis in axis units (SafetyFilter): the
  // filter keeps the margins that rounding to it needs. Zero in simulation.
  VecAxes command_resolution = VecAxes::Zero();

  RtiOptions();
  bool IsValid(std::string* why) const;
};

enum class RtiStatus {
  kNotStarted,      // no feedback yet
  kOk,              // QP solved; its plan is applied
  kFallback,        // QP failed or not finite; previous plan followed, braked to the limits
  kNonFiniteInput,  // the estimate, the reference or the working trajectory was not finite: no QP was
                    // built or solved, and the command brakes (Brake())
  kBraking,         // Brake(): no QP; every axis decelerates to rest
};

// What the QP tracks (paper Sec. III-C: "switch between output, state and input tracking without
// restarting the controller, by changing the weighting matrices").
enum class TrackingMode {
  kOutput,  // cueing: W_y, W_x, W_u of Table III, tightening of eq. (14)
  kState,   // startup / washout: W_y = 0, RtiOptions::state_tracking_w_*, no tightening
};
const char* ToString(RtiStatus status);

// Statistics of one step.
struct RtiStepStats {
  RtiStatus status = RtiStatus::kNotStarted;
  qp::SolverStatus qp_status = qp::SolverStatus::kNotSolved;
  int qp_iterations = 0;
  double preparation_time_s = 0.0;
  double feedback_time_s = 0.0;
  double qp_objective = 0.0;
  bool command_limited = false;  // the safety filter changed the QP's acceleration
  // FeedbackPhase::kPredictor: the QP was solved in the preparation and Feedback() only corrected it
  // (false when Feedback() had to solve it: no prediction, or the weights changed since).
  bool predicted = false;
  int sqp_iterations = 0;  // Gauss-Newton iterations of the QP that fed back
};

struct RtiSummary {
  long steps = 0;
  long fallbacks = 0;         // steps that followed the previous plan
  long non_finite_inputs = 0; // steps refused because an input was not finite
  long braking_steps = 0;     // Brake() calls
  long limited_commands = 0;  // steps whose command the safety filter changed
  long qp_iteration_total = 0;  // of the steps' preparations and feedbacks, the first plan's not
  // PrepareConverged(): its Gauss-Newton iterations and their QP iterations.
  long first_plan_sqp_iterations = 0;
  long first_plan_qp_iterations = 0;
  std::string BriefReport() const;
};

// What Feedback() sends to the position controller.
struct RtiCommand {
  VecAxes increment;     // Delta, for the position controller
  VecU acceleration;     // u0 with Delta = t_s v0 + t_s^2 u0 from the estimate's v0 (eq. 4): the
                         // input of model (2) for the state estimator
  VecU command_acceleration;  // (Delta - t_s v_cmd) / t_s^2: the acceleration of the command
                              // sequence, within the limits
};

// Faults that tests inject into the next Feedback() to exercise the fallback path.
enum class InjectedFault { kNone, kQpFailure, kNonFiniteSolution };

template <typename Model>
class RtiController {
 public:
  static constexpr int NX = Model::kStateSize;
  using State = typename Model::State;
  using Qp = qp::OcpQp<NX, kNu>;
  using QpSolution = qp::OcpQpSolution<NX, kNu>;

  // Sizes every buffer for params.horizon; throws std::invalid_argument on invalid options.
  RtiController(const CmsParameters& params, const RtiOptions& options = RtiOptions());

  // Working trajectory at rest in x0 (u = 0), the state reference x_neutral, and the commanded
  // state x0's axis part. Allocation-free.
  void Reset(const State& x0);
  // Re-synchronises the commanded axis state (e.g. with the robot's reported command after a
  // stop). Throws std::invalid_argument if it is not finite.
  void SetCommandState(const VecX& x_command);
  const VecX& command_state() const { return x_command_; }
  // Working trajectory from a plan (N + 1 states, N inputs), e.g. an offline solution.
  void SetWorkingTrajectory(const std::vector<State>& x, const std::vector<VecU>& u);
  // The state reference x_hat_k at the N + 1 stage times (used with track_state_reference). The
  // caller fills it before Prepare(); its size is N + 1.
  std::vector<VecX>& mutable_state_reference() { return x_reference_; }

  void Prepare();
  // FeedbackPhase::kPredictor: Prepare(), then the QP for the initial state whose axis part is
  // x0_axes_predicted (the estimator's prediction for the next sample; the vibration state is the
  // shifted plan's) and the reference y_hat at the N + 1 stage times. With FeedbackPhase::kQp, or if
  // an input is not finite, it is Prepare() alone. Allocation-free.
  void Prepare(const VecX& x0_axes_predicted, const std::vector<VecY>& reference);
  // Prepare(x0_axes_predicted, reference) with up to options().first_plan_max_iterations Gauss-Newton
  // iterations and no time budget, ending once the QP's step in every input is at most
  // options().first_plan_input_step: a plan converged for one state and reference before the cycles
  // start (RTI's one iteration a cycle then follows it). Returns the iterations taken (0 if no QP was
  // solved). Allocation-free.
  int PrepareConverged(const VecX& x0_axes_predicted, const std::vector<VecY>& reference);
  // reference: y_hat at the N + 1 stage times t0 + k T (size N + 1). If x0_estimate, the reference or
  // the working trajectory is not finite, no QP is solved: the step's status is kNonFiniteInput and
  // the command is Brake()'s.
  RtiCommand Feedback(const State& x0_estimate, const std::vector<VecY>& reference);
  // True if x0_estimate, reference[0..N] and the working trajectory are finite (the controller guard).
  bool InputsAreFinite(const State& x0_estimate, const std::vector<VecY>& reference) const;
  // A braking step without a QP: each axis' commanded velocity goes to 0 at
  // brake_deceleration_fraction * u_max, through the safety filter, from the commanded state. The
  // working trajectory becomes the state the command reaches, at rest with u = 0, so that a later
  // Reset() or Feedback() starts from where the robot is, not from the stale plan. x0_estimate
  // gives RtiCommand::acceleration (for the estimator); if it is not finite the command state stands in.
  RtiCommand Brake(const State& x0_estimate);
  // True if every axis of the commanded state is at rest (|v_cmd| <= tolerance).
  bool CommandAtRest(double tolerance = 1e-9) const;
  // Switches the QP's weights (takes effect at the next Prepare()). Allocation-free.
  void SetTrackingMode(TrackingMode mode);
  TrackingMode tracking_mode() const { return mode_; }

  void InjectFault(InjectedFault fault) { fault_ = fault; }
  // Tests: every Gauss-Newton iteration of the preparation takes at least this long (a slow machine).
  void InjectIterationDelay(double seconds) { iteration_delay_s_ = seconds; }

  // Two plans (docs/online.md, "Two plans"). The plan and all that was prepared for it (working
  // trajectory, QP, its solution, the solver's factorisation, the prediction) exchanged with `other`'s;
  // the last step's QP figures (status, iterations, objective) go with it; the commanded state, the
  // tracking mode, the weights, the state reference, the timings and the summary stay.
  // Both must have the same parameters. Allocation-free.
  void SwapPlanWith(RtiController& other);
  // True if Prepare() solved the QP for a predicted state and accepted it (the advanced step).
  bool prepared_step_accepted() const { return prepared_ && predicted_ && predicted_accepted_; }
  // The objective of eq. (11) of the plan the next Feedback() starts from (the working trajectory plus
  // the step of the QP solved in Prepare(), if one was accepted there) for `reference` (y_hat at the
  // N + 1 stage times), with the present tracking mode's weights, without the Levenberg-Marquardt
  // term: (1/N) sum_k l_k + l_N, each stage weighted by its length as in Prepare(). Allocation-free.
  double PlanObjective(const std::vector<VecY>& reference) const;

  // Moves the working trajectory on by t_s (see the top of this file). Prepare() calls it after every
  // Feedback(); call it directly only to skip a step. Allocation-free.
  void ShiftWorkingTrajectory();
  // The working trajectory the next Prepare() linearises at: the plan shifted by t_s if a Feedback()
  // has been applied since the last Prepare(), else the plan as it is. x and u must have N + 1 and N
  // elements. Allocation-free; the controller is not changed.
  void PlanToPrepare(std::vector<State>* x, std::vector<VecU>* u) const;

  const RtiStepStats& last_step() const { return last_; }
  const RtiSummary& summary() const { return summary_; }
  const std::vector<State>& working_states() const { return x_bar_; }
  const std::vector<VecU>& working_inputs() const { return u_bar_; }
  const Qp& qp() const { return qp_; }
  const QpSolution& qp_solution() const { return solution_; }  // of the last solve
  const qp::SolverSummary& qp_summary() const { return solver_.summary(); }
  const Model& model() const { return model_; }
  const CmsParameters& params() const { return params_; }
  const RtiOptions& options() const { return options_; }
  int horizon() const { return N_; }

 private:
  // The command for the safety-filtered acceleration u_safe from the commanded state; updates it.
  RtiCommand Command(const VecU& u_desired, const State& x0_estimate);
  // The shift of ShiftWorkingTrajectory() applied to the plan (x, u) in place.
  void ShiftPlan(std::vector<State>* x, std::vector<VecU>* u) const;
  // Fills the QP's gradients for the reference, embeds x0, warm-starts and solves; returns whether the
  // solution is accepted and finite. Consumes an injected fault.
  bool SolveQp(const State& x0, const std::vector<VecY>& reference);
  // Applies the accepted solution (plus du0 on u_0) or falls back, then forms the command from x0.
  RtiCommand Apply(bool accepted, const State& x0_estimate, const VecU& du0);
  void WaitInjectedDelay(std::chrono::steady_clock::time_point since) const;
  // Prepare(x0_axes_predicted, reference) with up to max_iterations Gauss-Newton iterations, a further
  // one only while the time so far plus the last iteration's stays within budget_s, ending
  // early once the QP's step in every input is at most input_step (< 0: never) or the objective has
  // stalled by objective_stall (RtiOptions::first_plan_objective_stall; < 0: never). Returns the
  // iterations taken (0 if no QP was solved).
  // *last_qp_iterations (if not null): the QP iterations of the last solve alone.
  int PrepareIterations(const VecX& x0_axes_predicted, const std::vector<VecY>& reference,
                        int max_iterations, double budget_s, double input_step, double objective_stall,
                        int* last_qp_iterations = nullptr);
  // PlanObjective's sum for the working trajectory, plus the last QP's step if `step`.
  double Objective(const std::vector<VecY>& reference, bool step) const;
  // The largest input increment of the last solved QP, max_k |du_k|_inf.
  double LargestInputStep() const;
  // Prepare()'s state bounds, relaxed where x0 cannot reach them (SolveQp): those of the nodes closer
  // than one stage, and every node's along the path of full braking from x0 where it leaves the limits.
  void RelaxBoundsForReach(const State& x0);

  CmsParameters params_;
  RtiOptions options_;
  Model model_;
  SafetyFilter safety_;
  int N_;
  int m_;
  std::vector<State> x_bar_;
  std::vector<VecU> u_bar_;
  std::vector<VecX> x_reference_;
  VecX x_command_;  // (q_cmd, v_cmd): what the position controller has been told
  // Per stage: d(gradient)/d(reference) = -2/N [C_x; C_u]' W_y, applied in Feedback().
  std::vector<Eigen::Matrix<double, NX, kNy>> gain_x_;
  std::vector<Eigen::Matrix<double, kNu, kNy>> gain_u_;
  std::vector<Eigen::Matrix<double, NX, 1>> q_base_;
  std::vector<VecU> r_base_;
  Qp qp_;
  QpSolution solution_;
  qp::RiccatiIpmSolver<NX, kNu> solver_;
  LinearizedStage<NX> lin_;
  TrackingMode mode_ = TrackingMode::kOutput;
  // The weights Prepare() uses, per the tracking mode.
  VecY w_y_;
  VecAxes w_q_, w_v_;
  int tightening_steps_;
  bool prepared_ = false;
  bool needs_shift_ = false;
  bool duals_valid_ = false;  // solution_'s multipliers belong to the present plan
  // FeedbackPhase::kPredictor: the preparation's QP, for x0_predicted_ and predicted_reference_.
  bool predicted_ = false;           // a prediction belongs to the present preparation
  bool predicted_accepted_ = false;  // its QP was accepted
  bool predictor_usable_ = true;     // the solver's last factorisation belongs to it
  State x0_predicted_ = State::Zero();
  std::vector<VecY> predicted_reference_;
  std::vector<VecX> bound_lower_, bound_upper_;  // Prepare()'s state bounds of nodes 1..N, before relaxing
  int near_nodes_ = 1;  // nodes 1 .. near_nodes_ - 1 are closer than one stage T
  std::vector<Eigen::Matrix<double, NX, 1>> dq_;  // gradient changes for a changed reference
  std::vector<VecU> dr_;
  InjectedFault fault_ = InjectedFault::kNone;
  double iteration_delay_s_ = 0.0;
  RtiStepStats last_;
  RtiSummary summary_;
};

using SmRtiController = RtiController<PlainStageModel>;
using AmRtiController = RtiController<AugmentedStageModel>;

extern template class RtiController<PlainStageModel>;
extern template class RtiController<AugmentedStageModel>;

}  // namespace cms
