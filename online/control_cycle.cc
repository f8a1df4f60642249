#include "online/control_cycle.h"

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
}

template <typename Model>
ControlCycle<Model>::ControlCycle(const CmsParameters& params, const ControlCycleOptions& options,
                                  const VecX& x_initial)
    : params_(params),
      options_(options),
      controller_(params, options.rti),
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
  kalman_.Reset(x_initial);
  guard_ = MeasurementGuard(options_.guard);
  supervisor_ = Supervisor(options_.supervisor, initial);
  dump_pending_ = false;
}

template <typename Model>
void ControlCycle<Model>::Prepare(const std::vector<VecY>* preview) {
  const bool cueing = supervisor_.state() == SupervisorState::kCueing;
  const TrackingMode mode = cueing ? TrackingMode::kOutput : TrackingMode::kState;
  if (controller_.tracking_mode() != mode) controller_.SetTrackingMode(mode);
  if (!RunsController(supervisor_.state())) return;
  if (options_.rti.feedback_phase == FeedbackPhase::kPredictor && (!cueing || preview != nullptr)) {
    // The filter has predicted the next sample at the end of Step(): the QP is solved for it.
    controller_.Prepare(kalman_.state(), cueing ? *preview : rest_preview_);
    return;
  }
  controller_.Prepare();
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
    out.command = controller_.Feedback(x0, *preview);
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
