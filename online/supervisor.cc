#include "online/supervisor.h"

#include <cmath>
#include <stdexcept>

namespace cms {

const char* ToString(SupervisorState state) {
  switch (state) {
    case SupervisorState::kStartup: return "startup";
    case SupervisorState::kCueing: return "cueing";
    case SupervisorState::kWashout: return "washout";
    case SupervisorState::kHold: return "hold";
    case SupervisorState::kFaultBraking: return "fault_braking";
    case SupervisorState::kFaultHold: return "fault_hold";
  }
  return "unknown";
}

bool RunsController(SupervisorState state) {
  return state == SupervisorState::kStartup || state == SupervisorState::kCueing ||
         state == SupervisorState::kWashout;
}

bool IsFault(SupervisorState state) {
  return state == SupervisorState::kFaultBraking || state == SupervisorState::kFaultHold;
}

const char* ToString(TransitionReason reason) {
  switch (reason) {
    case TransitionReason::kNone: return "none";
    case TransitionReason::kAtNeutral: return "at_neutral";
    case TransitionReason::kEndOfReference: return "end_of_reference";
    case TransitionReason::kStopRequest: return "stop_request";
    case TransitionReason::kReferenceStale: return "reference_stale";
    case TransitionReason::kMeasurementRejected: return "measurements_rejected";
    case TransitionReason::kNonFiniteInput: return "non_finite_controller_input";
    case TransitionReason::kQpFailures: return "qp_failures";
    case TransitionReason::kOverruns: return "overruns";
    case TransitionReason::kBadRobotDatagrams: return "bad_robot_datagrams";
    case TransitionReason::kAtRest: return "at_rest";
    case TransitionReason::kReset: return "reset";
  }
  return "unknown";
}

bool SupervisorOptions::IsValid(std::string* why) const {
  const auto fail = [&](const char* text) {
    if (why) *why = text;
    return false;
  };
  if (max_consecutive_qp_failures < 1) return fail("max_consecutive_qp_failures must be >= 1");
  if (max_consecutive_rejected_measurements < 0) {
    return fail("max_consecutive_rejected_measurements must be >= 0");
  }
  if (max_consecutive_overruns < 1) return fail("max_consecutive_overruns must be >= 1");
  if (max_consecutive_bad_datagrams < 1) return fail("max_consecutive_bad_datagrams must be >= 1");
  if (!(late_answer_latency_s > 0.0) || !std::isfinite(late_answer_latency_s)) {
    return fail("late_answer_latency_s must be finite and > 0");
  }
  if (!(reference_timeout_s > 0.0) || !std::isfinite(reference_timeout_s)) {
    return fail("reference_timeout_s must be finite and > 0");
  }
  return true;
}

Supervisor::Supervisor(const SupervisorOptions& options, SupervisorState initial)
    : options_(options), state_(initial) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("Supervisor: " + why);
}

TransitionReason Supervisor::Enter(SupervisorState to, TransitionReason reason, double time) {
  if (num_transitions_ < kTransitionLogCapacity) log_[num_transitions_] = {time, state_, to, reason};
  ++num_transitions_;
  state_ = to;
  return reason;
}

TransitionReason Supervisor::Fault(TransitionReason reason, double time) {
  if (IsFault(state_)) return TransitionReason::kNone;  // already stopping: the first reason stands
  fault_reason_ = reason;
  return Enter(SupervisorState::kFaultBraking, reason, time);
}

TransitionReason Supervisor::OnMeasurement(bool accepted, double time) {
  rejected_measurements_ = accepted ? 0 : rejected_measurements_ + 1;
  // "More than max in a row": the guard bridges up to max rejected samples with the prediction.
  if (rejected_measurements_ > options_.max_consecutive_rejected_measurements) {
    return Fault(TransitionReason::kMeasurementRejected, time);
  }
  return TransitionReason::kNone;
}

TransitionReason Supervisor::OnQpResult(bool accepted, double time) {
  qp_failures_ = accepted ? 0 : qp_failures_ + 1;
  if (qp_failures_ >= options_.max_consecutive_qp_failures) {
    return Fault(TransitionReason::kQpFailures, time);
  }
  return TransitionReason::kNone;
}

TransitionReason Supervisor::OnNonFiniteInput(double time) {
  return Fault(TransitionReason::kNonFiniteInput, time);
}

TransitionReason Supervisor::OnReferenceAge(double age_s, double time) {
  // A NaN age is as bad as an old one.
  if (state_ == SupervisorState::kCueing && !(age_s <= options_.reference_timeout_s)) {
    return Enter(SupervisorState::kWashout, TransitionReason::kReferenceStale, time);
  }
  return TransitionReason::kNone;
}

TransitionReason Supervisor::OnEndOfReference(double time) {
  if (state_ == SupervisorState::kCueing || state_ == SupervisorState::kStartup) {
    return Enter(SupervisorState::kWashout, TransitionReason::kEndOfReference, time);
  }
  return TransitionReason::kNone;
}

TransitionReason Supervisor::OnStopRequest(double time) {
  if (state_ == SupervisorState::kCueing || state_ == SupervisorState::kStartup) {
    return Enter(SupervisorState::kWashout, TransitionReason::kStopRequest, time);
  }
  return TransitionReason::kNone;
}

TransitionReason Supervisor::OnCycle(bool late, double time) {
  overruns_ = late ? overruns_ + 1 : 0;
  if (overruns_ >= options_.max_consecutive_overruns) return Fault(TransitionReason::kOverruns, time);
  return TransitionReason::kNone;
}

TransitionReason Supervisor::OnAnswer(double latency_s, bool robot_counted_late, double time) {
  return OnCycle(robot_counted_late || !(latency_s <= options_.late_answer_latency_s), time);
}

TransitionReason Supervisor::OnRobotDatagram(bool usable, double time) {
  bad_datagrams_ = usable ? 0 : bad_datagrams_ + 1;
  if (bad_datagrams_ >= options_.max_consecutive_bad_datagrams) {
    return Fault(TransitionReason::kBadRobotDatagrams, time);
  }
  return TransitionReason::kNone;
}

TransitionReason Supervisor::OnAtNeutral(double time) {
  if (state_ == SupervisorState::kStartup) {
    return Enter(SupervisorState::kCueing, TransitionReason::kAtNeutral, time);
  }
  if (state_ == SupervisorState::kWashout) {
    return Enter(SupervisorState::kHold, TransitionReason::kAtNeutral, time);
  }
  return TransitionReason::kNone;
}

TransitionReason Supervisor::OnAtRest(double time) {
  if (state_ == SupervisorState::kFaultBraking) {
    return Enter(SupervisorState::kFaultHold, TransitionReason::kAtRest, time);
  }
  return TransitionReason::kNone;
}

TransitionReason Supervisor::Reset(bool at_neutral, double time) {
  if (state_ != SupervisorState::kFaultHold && state_ != SupervisorState::kHold) {
    return TransitionReason::kNone;
  }
  qp_failures_ = rejected_measurements_ = overruns_ = bad_datagrams_ = 0;
  fault_reason_ = TransitionReason::kNone;
  return Enter(at_neutral ? SupervisorState::kCueing : SupervisorState::kStartup,
               TransitionReason::kReset, time);
}

}  // namespace cms
