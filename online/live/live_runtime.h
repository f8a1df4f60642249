// The live runtime (docs/live.md): the RTI controller driving the robot in real time. The robot's
// datagram is the clock. On each one the cycle
//   parses it (RobotLink), turns the measured positions into model units, reads the reference
//   (ReferenceSource), runs the control cycle (online/control_cycle.h: measurement guard, estimate,
//   supervisor, Feedback or braking, safety filter), answers with the absolute correction, pushes the
//   cycle's record to the logger (online/live/live_log.h), and then prepares the next cycle.
// Nothing in the cycle allocates, blocks on I/O or waits for a lock; the answer latency (datagram arrived,
// by the kernel's time stamp, to answer sent), the preparation and the feedback time of every cycle are
// measured and logged.
//
// Session: the robot's first datagram fixes its pose; the supervisor starts in startup (state tracking
// to x_neut, no cueing) unless the robot already stands there, then cues. At the end of the reference,
// on a stop request or when the vehicle link falls silent it washes out to x_neut and holds; on a fault
// it brakes to rest and holds. After hold_time_s in a hold state the session ends. If the robot's first
// pose is outside the limits, the runtime never moves it: it answers with the first pose (no correction).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "core/parameters.h"
#include "io/trajectory.h"
#include "online/control_cycle.h"
#include "online/live/reference_source.h"
#include "online/live/robot_link.h"
#include "online/live/rsi_protocol.h"

namespace cms::live {

struct LiveOptions {
  ControlCycleOptions cycle;
  RobotLinkOptions robot;
  RsiAxisMapping mapping;
  std::string log_path;           // empty: no log
  double connect_timeout_s = 60.0;  // wait this long for the robot's first datagram
  double robot_timeout_s = 1.0;   // a session ends when the robot has been silent this long
  double hold_time_s = 0.5;       // answer this long in hold / fault_hold, then end the session
  bool realtime = false;          // mlockall, SCHED_FIFO and CPU affinity for the cycle's thread, wake-up latency held
  int realtime_priority = 80;
  int cpu = 1;                    // CPU for the cycle's thread with realtime
  int worker_cpu = 0;             // CPU for the second plan's worker thread with realtime (two plans, parallel)
  // With realtime: the CPUs' wake-up latency held at 0 us there for the session (CpuWakeupLatencyHold;
  // empty: not touched).
  std::string cpu_latency_path = "/dev/cpu_dma_latency";
  bool progress = true;           // a line a second on stderr
  std::size_t log_ring_capacity = 1 << 14;
  // An offline solution of the replayed recording: cueing starts on its plan (not owned).
  const Trajectory* warm_start = nullptr;
  // Tests: the calling thread's allocation count (tests/common/allocation_counter.h), read before the
  // first cycle and after the last; LiveSummary::cycle_allocations is the difference.
  std::int64_t (*allocation_count)() = nullptr;
};

enum class LiveEnd {
  kWashedOut,     // hold after a washout: end of the reference or a stop request
  kStaleReference,  // hold after the vehicle link fell silent
  kFaultStop,     // fault_hold
  kRobotSilent,   // the robot stopped sending before the session ended
  kNoRobot,       // no robot datagram within connect_timeout_s
  kOutsideLimits, // the robot's first pose is outside the limits: never moved
};
const char* ToString(LiveEnd end);

struct LiveSummary {
  LiveEnd end = LiveEnd::kNoRobot;
  long cycles = 0;
  long overruns = 0;              // cycles whose next datagram arrived before the cycle was done
  std::uint64_t robot_delay = 0;  // the robot's own count of late answers (last Delay seen)
  std::uint64_t records_lost = 0;
  // Two plans (ControlCycle): plans exchanged, second plans started on the mirror way, and, in parallel,
  // second plans not ready by the next cycle's step (not compared in that cycle).
  long alternative_swaps = 0, alternative_restarts = 0, alternative_late = 0;
  SupervisorState final_state = SupervisorState::kStartup;
  TransitionReason fault_reason = TransitionReason::kNone;
  std::vector<SupervisorTransition> transitions;
  RobotLinkCounters robot_link;
  std::vector<double> latency_s, preparation_s, feedback_s;  // per cycle
  std::string realtime_report;  // what --realtime got
  std::int64_t cycle_allocations = -1;  // with LiveOptions::allocation_count: allocations in the cycles
};

// Runs one session. `stop` is polled every cycle (set it from a signal handler). Throws InputError on
// bad options and std::runtime_error if a socket cannot be opened.
LiveSummary RunLive(const CmsParameters& params, bool augmented_model, const LiveOptions& options,
                    ReferenceSource* reference, const std::atomic<bool>* stop);

}  // namespace cms::live
