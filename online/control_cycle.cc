#include "online/control_cycle.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "io/errors.h"
#include "online/qp/qp_hdf5.h"

namespace cms {

bool ControlCycleOptions::IsValid(std::string* why) const {
  if (!rti.IsValid(why) || !kalman.IsValid(why) || !guard.IsValid(why) || !supervisor.IsValid(why)) {
    return false;
  }
  if (!(neutral_position_tolerance > 0.0) || !(rest_velocity_tolerance > 0.0) ||
      !std::isfinite(neutral_position_tolerance) || !std::isfinite(rest_velocity_tolerance)) {
    if (why) *why = "neutral_position_tolerance and rest_velocity_tolerance must be finite and > 0";
    return false;
  }
  if (!(qp_dump_min_interval_s >= 0.0) || qp_dump_max_files < 0) {
    if (why) *why = "qp_dump_min_interval_s and qp_dump_max_files must be >= 0";
    return false;
  }
  const AlternativePlanOptions& a = alternative;
  if (!(a.margin >= 0.0 && a.margin < 1.0) || a.check_interval < 1 || a.confirmations < 1 ||
      !(a.immediate_margin >= 0.0 && a.immediate_margin < 1.0) || !(a.distinct_wrist > 0.0) ||
      !(a.preparation_wait >= 0.0) || !std::isfinite(a.preparation_wait) || a.max_sqp_iterations < 0 ||
      !(a.preparation_budget >= 0.0) || !std::isfinite(a.preparation_budget) ||
      !std::isfinite(a.distinct_wrist) || !(a.useless_ratio > 1.0) || !std::isfinite(a.levenberg_marquardt)) {
    if (why) {
      *why = "alternative plan: margin must be in [0, 1), check_interval >= 1, confirmations >= 1, "
             "immediate_margin in [0, 1), distinct_wrist finite and > 0, useless_ratio > 1, "
             "preparation_wait finite and >= 0, max_sqp_iterations >= 0, preparation_budget finite and >= 0, "
             "levenberg_marquardt finite";
    }
    return false;
  }
  if (a.enabled && rti.feedback_phase != FeedbackPhase::kPredictor) {
    if (why) *why = "two plans (alternative_plan.enabled = 1) need the advanced step (rti.advanced_step = 1)";
    return false;
  }
  return true;
}

void ApplyControlCycleConfig(ConfigFile& config, ControlCycleOptions* options) {
  const auto positive = [&](const std::string& key, double* out) {
    if (!config.Has(key)) return;
    const double v = config.TakeScalar(key);
    if (!(v > 0.0)) throw ConfigError(config.Where(key) + ": key '" + key + "' must be > 0");
    *out = v;
  };
  const auto count = [&](const std::string& key, int minimum, int* out) {
    if (!config.Has(key)) return;
    const double v = config.TakeScalar(key);
    if (v != std::floor(v) || v < minimum || v > 1e6) {
      throw ConfigError(config.Where(key) + ": key '" + key + "' must be an integer in [" +
                        std::to_string(minimum) + ", 1000000]");
    }
    *out = static_cast<int>(v);
  };
  const auto weights = [&](const std::string& key, VecAxes* out) {
    if (!config.Has(key)) return;
    const std::vector<double> v = config.Take(key, kNumAxes);
    for (int i = 0; i < kNumAxes; ++i) {
      if (v[i] < 0.0) throw ConfigError(config.Where(key) + ": key '" + key + "' must be >= 0");
      (*out)[i] = v[i];
    }
  };
  SupervisorOptions& s = options->supervisor;
  count("supervisor.max_consecutive_qp_failures", 1, &s.max_consecutive_qp_failures);
  count("supervisor.max_consecutive_rejected_measurements", 0, &s.max_consecutive_rejected_measurements);
  count("supervisor.max_consecutive_overruns", 1, &s.max_consecutive_overruns);
  count("supervisor.max_consecutive_bad_datagrams", 1, &s.max_consecutive_bad_datagrams);
  positive("supervisor.late_answer_latency", &s.late_answer_latency_s);
  positive("supervisor.reference_timeout", &s.reference_timeout_s);
  ApplyMeasurementGuardConfig(config, &options->guard);
  ApplyKalmanConfig(config, &options->kalman);
  positive("cycle.neutral_position_tolerance", &options->neutral_position_tolerance);
  positive("cycle.rest_velocity_tolerance", &options->rest_velocity_tolerance);
  const std::string brake = "rti.brake_deceleration_fraction";
  if (config.Has(brake)) {
    const double v = config.TakeScalar(brake);
    if (!(v > 0.0 && v <= 1.0)) throw ConfigError(config.Where(brake) + ": key '" + brake + "' must be in (0, 1]");
    options->rti.brake_deceleration_fraction = v;
  }
  weights("rti.state_tracking_w_q", &options->rti.state_tracking_w_q);
  weights("rti.command_resolution", &options->rti.command_resolution);
  weights("rti.state_tracking_w_v", &options->rti.state_tracking_w_v);
  const std::string advanced = "rti.advanced_step";
  if (config.Has(advanced)) {
    const double v = config.TakeScalar(advanced);
    if (v != 0.0 && v != 1.0) throw ConfigError(config.Where(advanced) + ": key '" + advanced + "' must be 0 or 1");
    options->rti.feedback_phase = v == 1.0 ? FeedbackPhase::kPredictor : FeedbackPhase::kQp;
  }
  count("rti.max_sqp_iterations", 1, &options->rti.max_sqp_iterations);
  count("rti.first_plan_max_iterations", 1, &options->rti.first_plan_max_iterations);
  const std::string first_step = "rti.first_plan_input_step";
  if (config.Has(first_step)) {
    const double v = config.TakeScalar(first_step);
    if (!(v >= 0.0 && std::isfinite(v))) {
      throw ConfigError(config.Where(first_step) + ": key '" + first_step + "' must be finite and >= 0");
    }
    options->rti.first_plan_input_step = v;
  }
  const std::string first_stall = "rti.first_plan_objective_stall";
  if (config.Has(first_stall)) {
    const double v = config.TakeScalar(first_stall);
    if (!std::isfinite(v)) throw ConfigError(config.Where(first_stall) + ": key '" + first_stall + "' must be finite");
    options->rti.first_plan_objective_stall = v;
  }
  const std::string warm = "rti.qp_warm_start";
  if (config.Has(warm)) {
    const double v = config.TakeScalar(warm);
    if (v != 0.0 && v != 1.0 && v != 2.0) {
      throw ConfigError(config.Where(warm) + ": key '" + warm + "' must be 0 (cold), 1 (primal) or 2 (primal-dual)");
    }
    options->rti.qp.warm_start = v == 0.0 ? qp::WarmStart::kCold
                                 : v == 1.0 ? qp::WarmStart::kPrimal
                                            : qp::WarmStart::kPrimalDual;
  }
  const std::string budget = "rti.preparation_budget";
  if (config.Has(budget)) {
    const double v = config.TakeScalar(budget);
    if (!(v >= 0.0)) throw ConfigError(config.Where(budget) + ": key '" + budget + "' must be >= 0");
    options->rti.preparation_budget_s = v;
  }
  const std::string slow = "rti.injected_iteration_delay";
  if (config.Has(slow)) {
    const double v = config.TakeScalar(slow);
    if (!(v >= 0.0 && v <= 1.0)) throw ConfigError(config.Where(slow) + ": key '" + slow + "' must be in [0, 1] s");
    options->rti.injected_iteration_delay_s = v;
  }
  const std::string interval = "qp_dump.min_interval";
  if (config.Has(interval)) {
    const double v = config.TakeScalar(interval);
    if (!(v >= 0.0)) throw ConfigError(config.Where(interval) + ": key '" + interval + "' must be >= 0");
    options->qp_dump_min_interval_s = v;
  }
  count("qp_dump.max_files", 0, &options->qp_dump_max_files);
  AlternativePlanOptions& a = options->alternative;
  const auto flag = [&](const std::string& key, bool* out) {
    if (!config.Has(key)) return;
    const double v = config.TakeScalar(key);
    if (v != 0.0 && v != 1.0) throw ConfigError(config.Where(key) + ": key '" + key + "' must be 0 or 1");
    *out = v == 1.0;
  };
  flag("alternative_plan.enabled", &a.enabled);
  flag("alternative_plan.parallel", &a.parallel);
  flag("alternative_plan.wait_for_distinct_mirror", &a.wait_for_distinct_mirror);
  const std::string margin = "alternative_plan.margin";
  if (config.Has(margin)) {
    const double v = config.TakeScalar(margin);
    if (!(v >= 0.0 && v < 1.0)) throw ConfigError(config.Where(margin) + ": key '" + margin + "' must be in [0, 1)");
    a.margin = v;
  }
  count("alternative_plan.check_interval", 1, &a.check_interval);
  count("alternative_plan.confirmations", 1, &a.confirmations);
  const std::string immediate = "alternative_plan.immediate_margin";
  if (config.Has(immediate)) {
    const double v = config.TakeScalar(immediate);
    if (!(v >= 0.0 && v < 1.0)) {
      throw ConfigError(config.Where(immediate) + ": key '" + immediate + "' must be in [0, 1)");
    }
    a.immediate_margin = v;
  }
  const std::string beta = "alternative_plan.levenberg_marquardt";
  if (config.Has(beta)) {
    const double v = config.TakeScalar(beta);
    if (!(v >= 0.0) || !std::isfinite(v)) {
      throw ConfigError(config.Where(beta) + ": key '" + beta + "' must be finite and >= 0");
    }
    a.levenberg_marquardt = v;
  }
  const std::string wait = "alternative_plan.preparation_wait";
  if (config.Has(wait)) {
    const double v = config.TakeScalar(wait);
    if (!(v >= 0.0 && v <= 1.0)) throw ConfigError(config.Where(wait) + ": key '" + wait + "' must be in [0, 1] s");
    a.preparation_wait = v;
  }
  count("alternative_plan.max_sqp_iterations", 0, &a.max_sqp_iterations);
  const std::string alt_budget = "alternative_plan.preparation_budget";
  if (config.Has(alt_budget)) {
    const double v = config.TakeScalar(alt_budget);
    if (!(v >= 0.0 && v <= 10.0)) {
      throw ConfigError(config.Where(alt_budget) + ": key '" + alt_budget + "' must be in [0, 10] s");
    }
    a.preparation_budget = v;
  }
  positive("alternative_plan.distinct_wrist", &a.distinct_wrist);
  const std::string useless = "alternative_plan.useless_ratio";
  if (config.Has(useless)) {
    const double v = config.TakeScalar(useless);
    if (!(v > 1.0)) throw ConfigError(config.Where(useless) + ": key '" + useless + "' must be > 1");
    a.useless_ratio = v;
  }
}

namespace {
// The second plan's parameters: the plan's, with its own beta if one is set.
CmsParameters AlternativeParameters(const CmsParameters& params, const AlternativePlanOptions& a) {
  CmsParameters p = params;
  if (a.levenberg_marquardt >= 0.0) p.levenberg_marquardt = a.levenberg_marquardt;
  return p;
}
// The second plan's RTI options: the plan's, with its own iterations and budget where they are set (> 0).
RtiOptions AlternativeRtiOptions(const RtiOptions& rti, const AlternativePlanOptions& a) {
  RtiOptions o = rti;
  if (a.max_sqp_iterations > 0) o.max_sqp_iterations = a.max_sqp_iterations;
  if (a.preparation_budget > 0.0) o.preparation_budget_s = a.preparation_budget;
  return o;
}
}  // namespace

template <typename Model>
ControlCycle<Model>::ControlCycle(const CmsParameters& params, const ControlCycleOptions& options,
                                  const VecX& x_initial)
    : params_(params),
      options_(options),
      controller_(params, options.rti),
      alternative_(AlternativeParameters(params, options.alternative),
                   AlternativeRtiOptions(options.rti, options.alternative)),
      mirror_x_(params.horizon + 1, State::Zero()),
      mirror_u_(params.horizon, VecU::Zero()),
      kalman_(params, options.kalman),
      guard_(options.guard),
      supervisor_(options.supervisor, options.initial_state),
      failed_qp_(params.horizon),
      failed_solution_(params.horizon) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ControlCycle: " + why);
  alternative_preview_.assign(params.horizon + 1, VecY::Zero());
  alternative_step_preview_.assign(params.horizon + 1, VecY::Zero());
  job_step_preview_.assign(params.horizon + 1, VecY::Zero());
  if (options_.alternative.enabled && options_.alternative.parallel) {
    worker_ = std::make_unique<PlanWorker>([this] { RunAlternativeJob(); });
  }
  VecY rest;
  rest << params.rest_specific_force(), Vec3::Zero();
  rest_preview_.assign(params.horizon + 1, rest);
  Restart(x_initial, options.initial_state);
}

template <typename Model>
void ControlCycle<Model>::Restart(const VecX& x_initial, SupervisorState initial) {
  if (!x_initial.allFinite()) throw std::invalid_argument("ControlCycle: initial state not finite");
  State x0 = State::Zero();
  x0.template head<kNx>() = x_initial;
  controller_.Reset(x0);
  controller_.SetTrackingMode(initial == SupervisorState::kCueing ? TrackingMode::kOutput
                                                                   : TrackingMode::kState);
  WaitForWorker();
  alternative_.Reset(x0);
  alternative_prepared_ = false;
  alternative_late_in_flight_ = alternative_step_deferred_ = alternative_compare_pending_ = false;
  alternative_restart_pending_ = true;
  samples_since_check_ = 0;
  alternative_lower_count_ = 0;
  exchanged_ = false;
  kalman_.Reset(x_initial);
  guard_ = MeasurementGuard(options_.guard);
  supervisor_ = Supervisor(options_.supervisor, initial);
  dump_pending_ = false;
}

template <typename Model>
void ControlCycle<Model>::Prepare(const std::vector<VecY>* preview) {
  const auto start = std::chrono::steady_clock::now();
  const bool cueing = supervisor_.state() == SupervisorState::kCueing;
  const TrackingMode mode = cueing ? TrackingMode::kOutput : TrackingMode::kState;
  if (controller_.tracking_mode() != mode) controller_.SetTrackingMode(mode);
  alternative_prepared_ = false;
  alternative_late_in_flight_ = false;
  if (alternative_compare_pending_) {
    // Prepared again without a Step() in between: that preparation of the second plan is not compared,
    // and it starts again on the mirror way.
    alternative_compare_pending_ = false;
    alternative_restart_pending_ = true;
    alternative_step_deferred_ = false;
  }
  if (!cueing) {
    alternative_restart_pending_ = true;  // cueing starts again from one plan
    alternative_step_deferred_ = false;
  }
  if (!RunsController(supervisor_.state())) {
    last_preparation_s_ = 0.0;
    return;
  }
  if (options_.rti.feedback_phase == FeedbackPhase::kPredictor && (!cueing || preview != nullptr)) {
    // The filter has predicted the next sample at the end of Step(): the QP is solved for it.
    bool two_plans = cueing && options_.alternative.enabled && BeginAlternative(*preview);
    if (converge_next_plan_) {
      converge_next_plan_ = false;
      first_mirror_iterations_ = 0;
      first_plan_mirrored_ = false;
      first_plan_objective_ = first_mirror_objective_ = std::numeric_limits<double>::quiet_NaN();
      first_plan_iterations_ = controller_.PrepareConverged(kalman_.state(), cueing ? *preview : rest_preview_);
      if (cueing && controller_.prepared_step_accepted()) first_plan_objective_ = controller_.PlanObjective(*preview);
      if (cueing && options_.alternative.enabled && !two_plans && first_plan_iterations_ > 0) {
        ConvergeMirrorAndChoose(*preview);
      }
    } else {
      controller_.Prepare(kalman_.state(), cueing ? *preview : rest_preview_);
    }
    if (alternative_retry_) {
      // A late job was still running when the preparation began and has kept the step it missed: if
      // it is done now, the second plan takes that step and is prepared for this cycle after all (its
      // job then has the rest of the cycle); if not, it starts again on the mirror way.
      two_plans = BeginAlternative(*preview);  // with alternative_retry_ set: no second retry
      alternative_retry_ = false;
    }
    if (two_plans) FinishAlternative(*preview, start);
  } else {
    controller_.Prepare();
    alternative_restart_pending_ = true;  // no prediction: one plan in this cycle
    alternative_step_deferred_ = false;
  }
  last_preparation_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

template <typename Model>
void ControlCycle<Model>::WaitForWorker() {
  if (worker_) worker_->Wait();
}

template <typename Model>
bool ControlCycle<Model>::BeginAlternative(const std::vector<VecY>& preview) {
  const int N = params_.horizon;
  if ((worker_ && worker_->busy()) || static_cast<int>(preview.size()) < N + 1) {
    // Still on a job that was late at the last step, or no reference for the prediction (the plan's
    // QP is not solved either). A late job whose missed step is kept is looked at again after the
    // plan's preparation (Prepare); otherwise this cycle runs one plan, and the next starts the second
    // one again on the mirror way (it has missed a step).
    const bool retry = worker_ && worker_->busy() && alternative_step_deferred_ && !alternative_retry_ &&
                       !alternative_restart_pending_ && static_cast<int>(preview.size()) >= N + 1;
    if (retry) {
      alternative_retry_ = true;
      return false;
    }
    alternative_restart_pending_ = true;
    alternative_step_deferred_ = false;
    return false;
  }
  if (worker_) worker_->Wait();  // done (not busy): rethrows what a late job threw, if anything
  if (alternative_restart_pending_ && options_.alternative.wait_for_distinct_mirror) {
    // The mirror about axis 4's present position differs from the plan by twice the plan's own turn.
    if (2.0 * WristTurn() < options_.alternative.distinct_wrist) {
      alternative_step_deferred_ = false;
      ++alternative_waits_;
      return false;
    }
  }
  job_step_ = alternative_step_deferred_ && !alternative_restart_pending_;
  alternative_step_deferred_ = false;
  if (job_step_) {
    // The job's own copies: Step() may keep the next step while a late job still runs.
    job_x0_ = deferred_x0_;
    job_x_command_ = deferred_x_command_;
    job_step_preview_.swap(alternative_step_preview_);  // same sizes: no allocation
  }
  job_restart_ = alternative_restart_pending_;
  if (job_restart_) {
    MirrorPlan();
    alternative_restart_pending_ = false;
    samples_since_check_ = 0;
    alternative_lower_count_ = 0;
    ++alternative_restarts_;
  }
  if (alternative_.tracking_mode() != TrackingMode::kOutput) alternative_.SetTrackingMode(TrackingMode::kOutput);
  // The same state reference (x_neut, or a tracked warm start's states): same sizes, no allocation.
  alternative_.mutable_state_reference() = controller_.mutable_state_reference();
  job_command_state_ = controller_.command_state();
  alternative_x0_ = kalman_.state();
  std::copy(preview.begin(), preview.begin() + N + 1, alternative_preview_.begin());
  if (worker_) worker_->Start();
  return true;
}

template <typename Model>
double ControlCycle<Model>::WristTurn() const {
  const std::vector<State>& x = controller_.working_states();
  double turn = 0.0;
  for (const State& xk : x) turn = std::max(turn, std::abs(xk[4] - x[0][4]));
  return turn;
}

template <typename Model>
void ControlCycle<Model>::MirrorPlan() {
  // The plan as the next preparation will move it on, with the wrist turned the mirror way: axes 4 and
  // 6 reflected about their present positions, their velocities and accelerations negated after the
  // present state.
  controller_.PlanToPrepare(&mirror_x_, &mirror_u_);  // same sizes: no allocation
  for (std::size_t k = 1; k < mirror_x_.size(); ++k) {
    for (const int axis : {4, 6}) {
      mirror_x_[k][axis] = 2.0 * mirror_x_[0][axis] - mirror_x_[k][axis];
      mirror_x_[k][kNumAxes + axis] = -mirror_x_[k][kNumAxes + axis];
    }
  }
  for (VecU& u : mirror_u_) {
    for (const int axis : {4, 6}) u[axis] = -u[axis];
  }
}

template <typename Model>
void ControlCycle<Model>::ConvergeMirrorAndChoose(const std::vector<VecY>& preview) {
  // The plan was just converged for this state and reference (not shifted since): its mirror, converged
  // for the same, from the same state (the vibration state of x_bar_0 is not reflected).
  if (!controller_.prepared_step_accepted() || 2.0 * WristTurn() < options_.alternative.distinct_wrist) return;
  if (worker_) worker_->Wait();  // no job runs before the first cycle; this keeps it so
  MirrorPlan();
  alternative_.SetWorkingTrajectory(mirror_x_, mirror_u_);
  alternative_.SetCommandState(controller_.command_state());
  if (alternative_.tracking_mode() != TrackingMode::kOutput) alternative_.SetTrackingMode(TrackingMode::kOutput);
  alternative_.mutable_state_reference() = controller_.mutable_state_reference();
  first_mirror_iterations_ = alternative_.PrepareConverged(kalman_.state(), preview);
  if (first_mirror_iterations_ > 0 && alternative_.prepared_step_accepted()) {
    first_mirror_objective_ = alternative_.PlanObjective(preview);
  }
  if (first_mirror_objective_ < (1.0 - options_.alternative.margin) * first_plan_objective_) {
    controller_.SwapPlanWith(alternative_);
    first_plan_mirrored_ = true;
  }
  // The second plan starts again on the mirror of the plan kept, as at every start.
  alternative_restart_pending_ = true;
}

template <typename Model>
void ControlCycle<Model>::RunAlternativeJob() {
  // 1. The step of the last cycle (its feedback from that cycle's estimate and commanded state, its
  //    command not sent); 2. the start on the mirror way; 3. the preparation for this cycle's predicted
  //    state and reference, and its objective of eq. (11).
  job_broken_ = false;
  if (job_step_) {
    // The plan's x0, its vibration state (AM) included: the robot vibrates as the commands it was sent
    // make it, not as the second plan's own motion would.
    const State& x0 = job_x0_;
    alternative_.SetCommandState(job_x_command_);
    if (alternative_.InputsAreFinite(x0, job_step_preview_)) {
      alternative_.Feedback(x0, job_step_preview_);
    } else {
      job_broken_ = !job_restart_;
    }
  }
  if (job_restart_) alternative_.SetWorkingTrajectory(mirror_x_, mirror_u_);
  alternative_.SetCommandState(job_command_state_);
  if (job_broken_) {
    job_objective_ = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  alternative_.Prepare(alternative_x0_, alternative_preview_);
  job_objective_ = alternative_.PlanObjective(alternative_preview_);
}

template <typename Model>
void ControlCycle<Model>::FinishAlternative(const std::vector<VecY>& preview,
                                            std::chrono::steady_clock::time_point start) {
  const double j_plan = controller_.PlanObjective(preview);
  if (!worker_) {
    RunAlternativeJob();
    CompareAlternative(j_plan);
    return;
  }
  const auto wait = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(options_.alternative.preparation_wait));
  if (worker_->WaitUntil(start + wait)) {
    CompareAlternative(j_plan);
  } else {
    alternative_compare_pending_ = true;  // the next Step() compares it, if it is ready by then
    pending_j_plan_ = j_plan;
  }
}

template <typename Model>
void ControlCycle<Model>::CompareAlternative(double j_plan) {
  const AlternativePlanOptions& a = options_.alternative;
  if (job_broken_) {  // its step had inputs that are not finite
    alternative_restart_pending_ = true;
    return;
  }
  alternative_prepared_ = true;
  const double j_alternative = job_objective_;
  // Only a plan whose prepared QP was accepted is taken (the feedback would otherwise fall back); it
  // stands in for a plan whose QP was refused, whatever the objectives, so that one plan's failed QP
  // is no failure while the other's was accepted.
  const bool plan_refused = !controller_.prepared_step_accepted();
  const bool usable = alternative_.prepared_step_accepted() && std::isfinite(j_alternative);
  const bool lower = usable && j_alternative < (1.0 - a.margin) * j_plan;
  alternative_lower_count_ = lower ? alternative_lower_count_ + 1 : 0;
  const bool far_lower = lower && j_alternative < (1.0 - a.immediate_margin) * j_plan;
  if (usable && (plan_refused || far_lower || alternative_lower_count_ >= a.confirmations)) {
    if (!exchanged_) exchanged_vibration_ = controller_.working_states()[0];
    exchanged_ = true;
    controller_.SwapPlanWith(alternative_);
    ++alternative_swaps_;
    alternative_lower_count_ = 0;
    return;
  }
  if (++samples_since_check_ < a.check_interval) return;
  samples_since_check_ = 0;
  double distance = 0.0;
  const std::vector<State>& x = controller_.working_states();
  const std::vector<State>& xa = alternative_.working_states();
  for (std::size_t k = 0; k < x.size(); ++k) distance = std::max(distance, std::abs(xa[k][4] - x[k][4]));
  if (distance < a.distinct_wrist || !(j_alternative < a.useless_ratio * j_plan)) {
    alternative_restart_pending_ = true;
  }
}

template <typename Model>
bool ControlCycle<Model>::CommandAtNeutral() const {
  const VecX& x = controller_.command_state();
  return (x.head<kNumAxes>() - params_.q_neutral).cwiseAbs().maxCoeff() <=
             options_.neutral_position_tolerance &&
         controller_.CommandAtRest(options_.rest_velocity_tolerance);
}

template <typename Model>
CycleOutput ControlCycle<Model>::Step(const CycleInput& in) {
  CycleOutput out;
  const auto note = [&out](TransitionReason r) {
    if (r != TransitionReason::kNone) out.transition = r;
  };
  // 0. Two plans in parallel: the comparison the preparation left, if the second plan is ready now (no
  //    wait; the deadline has passed), before anything uses the plan (x0's vibration state below).
  last_exchange_s_ = 0.0;
  if (alternative_compare_pending_) {
    const auto now = std::chrono::steady_clock::now();
    alternative_compare_pending_ = false;
    if (worker_->WaitUntil(now)) {
      CompareAlternative(pending_j_plan_);
    } else {
      ++alternative_late_;
      alternative_late_in_flight_ = true;  // not compared; its step is kept below
    }
    last_exchange_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - now).count();
  }
  // 1-2. Measurement guard, then what the supervisor makes of it and of the reference's age.
  out.verdict = guard_.Apply(in.q_measured, in.v_measured_axes_0_7, &kalman_);
  note(supervisor_.OnMeasurement(out.verdict == MeasurementVerdict::kAccepted, in.time));
  note(supervisor_.OnReferenceAge(in.reference_age_s, in.time));

  // 3. The estimate; the vibration state (AM) is the controller's own prediction, after an exchange in
  //    this cycle that of the plan the commands came from.
  const State x0 =
      Model::FromAxisState(kalman_.state(), exchanged_ ? exchanged_vibration_ : controller_.working_states()[0]);
  exchanged_ = false;
  const std::vector<VecY>* preview = &rest_preview_;
  if (supervisor_.state() == SupervisorState::kCueing && in.preview != nullptr) preview = in.preview;
  if (RunsController(supervisor_.state()) && !controller_.InputsAreFinite(x0, *preview)) {
    note(supervisor_.OnNonFiniteInput(in.time));
  }
  if (RunsController(supervisor_.state())) {
    // The weights follow the state; a change here (the state changed in this cycle) re-prepares.
    const TrackingMode mode = supervisor_.state() == SupervisorState::kCueing ? TrackingMode::kOutput
                                                                             : TrackingMode::kState;
    if (controller_.tracking_mode() != mode) controller_.SetTrackingMode(mode);
    const VecX x_command_before = controller_.command_state();
    out.command = controller_.Feedback(x0, *preview);
    if ((alternative_prepared_ || alternative_late_in_flight_) && mode == TrackingMode::kOutput) {
      if (static_cast<int>(preview->size()) > params_.horizon) {
        // The second plan's step from the same estimate and commanded state as this feedback: taken
        // at the start of its next preparation (on the worker, with `parallel`).
        deferred_x0_ = x0;
        deferred_x_command_ = x_command_before;
        std::copy(preview->begin(), preview->begin() + params_.horizon + 1, alternative_step_preview_.begin());
        alternative_step_deferred_ = true;
      } else {
        alternative_restart_pending_ = true;  // no reference for its step: it starts again
      }
    }
    alternative_prepared_ = false;
    alternative_late_in_flight_ = false;
    const RtiStepStats& last = controller_.last_step();
    out.qp_ran = true;
    const bool accepted = last.status == RtiStatus::kOk;
    if (!accepted && last.status == RtiStatus::kFallback && last.qp_status != qp::SolverStatus::kSolved &&
        !options_.qp_dump_directory.empty() && !dump_pending_ &&
        dumps_written_ < options_.qp_dump_max_files &&
        in.time - last_dump_time_ >= options_.qp_dump_min_interval_s) {
      failed_qp_ = controller_.qp();  // same sizes: copies without allocation
      failed_solution_ = controller_.qp_solution();
      failed_status_ = last.qp_status;
      failed_time_ = in.time;
      last_dump_time_ = in.time;
      dump_pending_ = true;
    }
    note(supervisor_.OnQpResult(accepted, in.time));
  } else {
    // 4. hold, fault_braking, fault_hold: brake to rest (at rest this holds), no QP.
    out.command = controller_.Brake(x0);
  }
  if (supervisor_.state() == SupervisorState::kFaultBraking &&
      controller_.CommandAtRest(options_.rest_velocity_tolerance)) {
    note(supervisor_.OnAtRest(in.time));
  }
  if ((supervisor_.state() == SupervisorState::kStartup ||
       supervisor_.state() == SupervisorState::kWashout) &&
      CommandAtNeutral()) {
    note(supervisor_.OnAtNeutral(in.time));
  }
  // 5. Time update of the estimator with the acceleration the command applies (eq. 3 on the estimate).
  kalman_.Predict(out.command.acceleration);
  const RtiStepStats& last = controller_.last_step();
  out.rti_status = last.status;
  out.qp_status = last.qp_status;
  out.qp_iterations = last.qp_iterations;
  out.state = supervisor_.state();
  return out;
}

template <typename Model>
bool ControlCycle<Model>::Reset(double time) {
  const bool at_neutral = CommandAtNeutral();
  if (supervisor_.Reset(at_neutral, time) == TransitionReason::kNone) return false;
  // Restart the plan where the robot has been commanded to be, with the commanded velocity as it is:
  // hold begins once the command is at rest to rest_velocity_tolerance, not exactly, and a command
  // state set to rest while the robot still moves would let the next command's acceleration leave
  // u_max by that velocity / t_s.
  State x0 = controller_.working_states()[0];
  x0.template head<kNx>() = controller_.command_state();
  controller_.Reset(x0);
  WaitForWorker();
  alternative_.Reset(x0);
  alternative_prepared_ = false;
  alternative_late_in_flight_ = alternative_step_deferred_ = alternative_compare_pending_ = false;
  alternative_restart_pending_ = true;
  exchanged_ = false;
  return true;
}

template <typename Model>
std::string ControlCycle<Model>::WritePendingQpDump() {
  if (!dump_pending_) return "";
  dump_pending_ = false;
  char name[64];
  std::snprintf(name, sizeof(name), "qp_failure_%09.3fs.h5", failed_time_);
  const std::string path = options_.qp_dump_directory + "/" + name;
  const qp::OcpQpSolutionData solution = qp::ToData(failed_solution_, qp::ToString(failed_status_));
  SaveOcpQp(path, qp::ToData(failed_qp_), &solution);
  ++dumps_written_;
  return path;
}

template class ControlCycle<PlainStageModel>;
template class ControlCycle<AugmentedStageModel>;

}  // namespace cms
