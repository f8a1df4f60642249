// The supervisor: a small state machine that decides, every sample t_s, what the controller may do,
// shared by the closed-loop simulation and the live runtime (docs/online.md, "Supervisor").
//
//   startup ──at neutral──> cueing ──end of reference / stop request / reference stale──> washout
//                                                                              │
//                                                               at neutral ────┴──> hold
//   any state ──fault──> fault_braking ──at rest──> fault_hold
//   fault_hold / hold ──explicit Reset()──> startup (or cueing, if already at neutral)
//
// - startup, washout: state tracking towards x_neut with no cueing (paper Sec. III-C: W_y = 0, W_x > 0);
// - cueing: output tracking, the paper's controller;
// - hold: at rest in x_neut after a washout;
// - fault_braking: the controller brakes every axis to rest within the limits (the safety filter's
//   braking bound is the last line), with no QP; fault_hold: at rest, holding.
// Faults: more than `max_consecutive_rejected_measurements` measurements in a row rejected by the
// measurement guard, a non-finite value in the controller's inputs (estimate, reference, working
// trajectory), `max_consecutive_qp_failures` QP failures in a row, `max_consecutive_overruns` late cycles
// in a row (live: answers later than `late_answer_latency_s` after their datagram, or counted late by the
// robot), `max_consecutive_bad_datagrams` unusable robot datagrams in a row. A fault state is left only
// by an explicit Reset(). Every transition is kept, with its time and reason, in a fixed-capacity log.
//
// Real time: every call is allocation-free; the log keeps the first `kTransitionLogCapacity` transitions
// and counts the rest.
#pragma once

#include <array>
#include <string>

namespace cms {

// Integer codes are stable: they are written to files (/supervisor/state).
enum class SupervisorState {
  kStartup = 0,
  kCueing = 1,
  kWashout = 2,
  kHold = 3,
  kFaultBraking = 4,
  kFaultHold = 5,
};
constexpr int kNumSupervisorStates = 6;
const char* ToString(SupervisorState state);
// True in the states that run the QP (startup, cueing, washout).
bool RunsController(SupervisorState state);
bool IsFault(SupervisorState state);

// Why a transition happened. Integer codes are stable (/supervisor/transitions); 0 means none.
enum class TransitionReason {
  kNone = 0,
  kAtNeutral = 1,             // startup or washout reached x_neut at rest
  kEndOfReference = 2,        // a recording's last sample, or the vehicle's end-of-session flag
  kStopRequest = 3,           // SIGINT / SIGTERM
  kReferenceStale = 4,        // no fresh reference for reference_timeout_s
  kMeasurementRejected = 5,   // too many measurements in a row rejected by the guard
  kNonFiniteInput = 6,        // estimate, reference or working trajectory not finite
  kQpFailures = 7,            // too many QP failures in a row
  kOverruns = 8,              // too many late cycles in a row
  kBadRobotDatagrams = 9,     // too many unusable robot datagrams in a row
  kAtRest = 10,               // braking reached rest
  kReset = 11,                // explicit reset
};
constexpr int kNumTransitionReasons = 12;
const char* ToString(TransitionReason reason);

struct SupervisorOptions {
  int max_consecutive_qp_failures = 3;
  int max_consecutive_rejected_measurements = 3;
  // Late cycles in a row (OnCycle, OnAnswer): 5, so that one preemption of the machine for two cycles
  // (which makes up to three late cycles) is ridden out; a controller that cannot keep up still stops.
  int max_consecutive_overruns = 5;
  int max_consecutive_bad_datagrams = 3;
  // Live: an answer sent this long after its datagram arrived makes the cycle late (OnAnswer). Half of
  // t_s leaves the other half as margin to the robot's deadline, its next datagram.
  double late_answer_latency_s = 0.006;
  // A reference older than this is stale: cueing gives way to a washout.
  double reference_timeout_s = 0.2;

  bool IsValid(std::string* why) const;
};

struct SupervisorTransition {
  double time = 0.0;
  SupervisorState from = SupervisorState::kStartup;
  SupervisorState to = SupervisorState::kStartup;
  TransitionReason reason = TransitionReason::kNone;
};

class Supervisor {
 public:
  static constexpr int kTransitionLogCapacity = 1024;

  // Throws std::invalid_argument if !options.IsValid().
  explicit Supervisor(const SupervisorOptions& options = SupervisorOptions(),
                      SupervisorState initial = SupervisorState::kCueing);

  SupervisorState state() const { return state_; }
  const SupervisorOptions& options() const { return options_; }

  // Events. Each returns the reason of the transition it caused, or kNone. time: [s] of the sample.
  TransitionReason OnMeasurement(bool accepted, double time);
  TransitionReason OnQpResult(bool accepted, double time);
  TransitionReason OnNonFiniteInput(double time);
  TransitionReason OnReferenceAge(double age_s, double time);
  TransitionReason OnEndOfReference(double time);
  TransitionReason OnStopRequest(double time);
  TransitionReason OnCycle(bool late, double time);
  // Live: the cycle is late if its answer went out more than late_answer_latency_s after the datagram's
  // arrival, or if the robot counted the previous answer late (its Delay grew).
  TransitionReason OnAnswer(double latency_s, bool robot_counted_late, double time);
  TransitionReason OnRobotDatagram(bool usable, double time);
  TransitionReason OnAtNeutral(double time);  // the command state is at x_neut, at rest
  TransitionReason OnAtRest(double time);     // the command state is at rest
  // Explicit recovery from hold or a fault hold; `at_neutral` picks cueing over startup. Returns kNone
  // (and changes nothing) in any other state.
  TransitionReason Reset(bool at_neutral, double time);

  // The reason of the first fault, kNone if none happened.
  TransitionReason fault_reason() const { return fault_reason_; }
  int consecutive_qp_failures() const { return qp_failures_; }
  int consecutive_rejected_measurements() const { return rejected_measurements_; }
  const std::array<SupervisorTransition, kTransitionLogCapacity>& transitions() const { return log_; }
  int num_transitions() const { return num_transitions_ < kTransitionLogCapacity ? num_transitions_ : kTransitionLogCapacity; }
  long transitions_total() const { return num_transitions_; }

 private:
  TransitionReason Enter(SupervisorState to, TransitionReason reason, double time);
  TransitionReason Fault(TransitionReason reason, double time);

  SupervisorOptions options_;
  SupervisorState state_;
  TransitionReason fault_reason_ = TransitionReason::kNone;
  int qp_failures_ = 0;
  int rejected_measurements_ = 0;
  int overruns_ = 0;
  int bad_datagrams_ = 0;
  std::array<SupervisorTransition, kTransitionLogCapacity> log_{};
  long num_transitions_ = 0;
};

}  // namespace cms
