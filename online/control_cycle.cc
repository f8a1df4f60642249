#include "online/control_cycle.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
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
  if (!(a.margin >= 0.0 && a.margin < 1.0) || a.check_interval < 1 || !(a.distinct_wrist > 0.0) ||
      !std::isfinite(a.distinct_wrist) || !(a.useless_ratio > 1.0)) {
    if (why) {
      *why = "alternative plan: margin must be in [0, 1), check_interval >= 1, distinct_wrist finite and > 0, "
             "useless_ratio > 1";
    }
    return false;
  }
  if (a.enabled && rti.feedback_phase != FeedbackPhase::kPredictor) {
    if (why) *why = "alternative plan: needs the advanced step (rti.advanced_step = 1)";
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
  const std::string enabled = "alternative_plan.enabled";
  if (config.Has(enabled)) {
    const double v = config.TakeScalar(enabled);
    if (v != 0.0 && v != 1.0) throw ConfigError(config.Where(enabled) + ": key '" + enabled + "' must be 0 or 1");
    a.enabled = v == 1.0;
  }
  const std::string margin = "alternative_plan.margin";
  if (config.Has(margin)) {
    const double v = config.TakeScalar(margin);
    if (!(v >= 0.0 && v < 1.0)) throw ConfigError(config.Where(margin) + ": key '" + margin + "' must be in [0, 1)");
    a.margin = v;
  }
  count("alternative_plan.check_interval", 1, &a.check_interval);
  positive("alternative_plan.distinct_wrist", &a.distinct_wrist);
  const std::string useless = "alternative_plan.useless_ratio";
  if (config.Has(useless)) {
    const double v = config.TakeScalar(useless);
    if (!(v > 1.0)) throw ConfigError(config.Where(useless) + ": key '" + useless + "' must be > 1");
    a.useless_ratio = v;
  }
}

template <typename Model>
ControlCycle<Model>::ControlCycle(const CmsParameters& params, const ControlCycleOptions& options,
                                  const VecX& x_initial)
    : params_(params),
      options_(options),
      controller_(params, options.rti),
      alternative_(params, options.rti),
      mirror_x_(params.horizon + 1, State::Zero()),
      mirror_u_(params.horizon, VecU::Zero()),
      kalman_(params, options.kalman),
      guard_(options.guard),
      supervisor_(options.supervisor, options.initial_state),
      failed_qp_(params.horizon),
      failed_solution_(params.horizon) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ControlCycle: " + why);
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
  alternative_.Reset(x0);
  alternative_prepared_ = false;
  alternative_restart_pending_ = true;
  samples_since_check_ = 0;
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
  if (!cueing) alternative_restart_pending_ = true;  // cueing starts again from one plan
  if (!RunsController(supervisor_.state())) {
    last_preparation_s_ = 0.0;
    return;
  }
  if (options_.rti.feedback_phase == FeedbackPhase::kPredictor && (!cueing || preview != nullptr)) {
    // The filter has predicted the next sample at the end of Step(): the QP is solved for it.
    controller_.Prepare(kalman_.state(), cueing ? *preview : rest_preview_);
    if (cueing && options_.alternative.enabled) PrepareAlternative(*preview);
  } else {
    controller_.Prepare();
  }
  last_preparation_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

template <typename Model>
void ControlCycle<Model>::PrepareAlternative(const std::vector<VecY>& preview) {
  const AlternativePlanOptions& a = options_.alternative;
  if (alternative_restart_pending_) {
    // The plan (already moved on to this cycle) with the wrist turned the mirror way: axes 4 and 6
    // reflected about their present positions, their velocities and accelerations negated after the
    // present state.
    const std::vector<State>& x = controller_.working_states();
    const std::vector<VecU>& u = controller_.working_inputs();
    for (std::size_t k = 0; k < x.size(); ++k) {
      mirror_x_[k] = x[k];
      if (k == 0) continue;
      for (const int axis : {4, 6}) {
        mirror_x_[k][axis] = 2.0 * x[0][axis] - x[k][axis];
        mirror_x_[k][kNumAxes + axis] = -x[k][kNumAxes + axis];
      }
    }
    for (std::size_t k = 0; k < u.size(); ++k) {
      mirror_u_[k] = u[k];
      for (const int axis : {4, 6}) mirror_u_[k][axis] = -u[k][axis];
    }
    alternative_.SetWorkingTrajectory(mirror_x_, mirror_u_);  // same sizes: no allocation
    alternative_restart_pending_ = false;
    samples_since_check_ = 0;
    ++alternative_restarts_;
  }
  if (alternative_.tracking_mode() != TrackingMode::kOutput) alternative_.SetTrackingMode(TrackingMode::kOutput);
  alternative_.SetCommandState(controller_.command_state());
  // The same state reference (x_neut, or a tracked warm start's states): same sizes, no allocation.
  alternative_.mutable_state_reference() = controller_.mutable_state_reference();
  alternative_.Prepare(kalman_.state(), preview);
  alternative_prepared_ = true;
  const double j_plan = controller_.PlanObjective(preview);
  const double j_alternative = alternative_.PlanObjective(preview);
  // Only a plan whose prepared QP was accepted is taken (the feedback would otherwise fall back).
  if (alternative_.prepared_step_accepted() && std::isfinite(j_alternative) &&
      j_alternative < (1.0 - a.margin) * j_plan) {
    controller_.SwapPlanWith(alternative_);
    ++alternative_swaps_;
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
void ControlCycle<Model>::StepAlternative(const VecX& x_axes, const std::vector<VecY>& preview,
                                          const VecX& x_command) {
  // The second plan takes its prepared step from the same estimate and the same commanded state as the
  // plan's feedback; its command is not sent.
  const State x0 = Model::FromAxisState(x_axes, alternative_.working_states()[0]);
  alternative_.SetCommandState(x_command);
  if (alternative_.InputsAreFinite(x0, preview)) {
    alternative_.Feedback(x0, preview);
  } else {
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
  // 1-2. Measurement guard, then what the supervisor makes of it and of the reference's age.
  out.verdict = guard_.Apply(in.q_measured, in.v_measured_axes_0_7, &kalman_);
  note(supervisor_.OnMeasurement(out.verdict == MeasurementVerdict::kAccepted, in.time));
  note(supervisor_.OnReferenceAge(in.reference_age_s, in.time));

  // 3. The estimate; the vibration state (AM) is the controller's own prediction.
  const State x0 = Model::FromAxisState(kalman_.state(), controller_.working_states()[0]);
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
    if (alternative_prepared_ && mode == TrackingMode::kOutput) {
      StepAlternative(kalman_.state(), *preview, x_command_before);
    }
    alternative_prepared_ = false;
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
  // Restart the plan at rest where the robot has been commanded to be.
  State x0 = controller_.working_states()[0];
  x0.template head<kNx>() = controller_.command_state();
  x0.template segment<kNumAxes>(kNumAxes).setZero();
  controller_.Reset(x0);
  alternative_.Reset(x0);
  alternative_prepared_ = false;
  alternative_restart_pending_ = true;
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
