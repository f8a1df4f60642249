#include "online/live/live_runtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <thread>

#include "io/errors.h"
#include "online/closed_loop.h"
#include "online/live/live_log.h"
#include "online/live/periodic_clock.h"
#include "online/safety_filter.h"

namespace cms::live {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0, Clock::time_point t) {
  return std::chrono::duration<double>(t - t0).count();
}

// What --realtime asks for; each failure is a warning, and the runtime goes on without it.
std::string EnterRealtime(const LiveOptions& o) {
  std::string report;
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    report += "mlockall ok";
  } else {
    report += std::string("mlockall not permitted (") + std::strerror(errno) + ")";
  }
  sched_param sp{};
  sp.sched_priority = o.realtime_priority;
  const int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp);
  report += rc == 0 ? "; SCHED_FIFO " + std::to_string(o.realtime_priority)
                    : std::string("; SCHED_FIFO not permitted (") + std::strerror(rc) + ")";
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(o.cpu, &set);
  const int ra = ::pthread_setaffinity_np(::pthread_self(), sizeof(set), &set);
  report += ra == 0 ? "; CPU " + std::to_string(o.cpu)
                    : std::string("; CPU affinity not permitted (") + std::strerror(ra) + ")";
  return report;
}

// The progress line's numbers, written by the cycle and read by the monitor thread.
struct Progress {
  std::atomic<long> cycles{0};
  std::atomic<int> state{0};
  std::atomic<double> latency_p99{0.0};
  std::atomic<std::uint64_t> robot_delay{0};
  std::atomic<long> overruns{0};
  std::atomic<bool> done{false};
};

template <typename Model>
LiveSummary Run(const CmsParameters& params, const LiveOptions& options, ReferenceSource* reference,
                const std::atomic<bool>* stop) {
  const double ts = params.sample_time;
  const int N = params.horizon;
  LiveSummary summary;
  RobotLink link(options.robot);

  // The monitor prints the progress line once a second, outside the cycle.
  Progress progress;
  std::thread monitor;
  if (options.progress) {
    monitor = std::thread([&progress] {
      auto next = Clock::now() + std::chrono::seconds(1);
      while (!progress.done.load()) {
        std::this_thread::sleep_until(std::min(next, Clock::now() + std::chrono::milliseconds(50)));
        if (Clock::now() < next) continue;
        next += std::chrono::seconds(1);
        std::fprintf(stderr, "cms_live: %s, cycle %ld, answer latency p99 %.3f ms, late answers %llu, overruns %ld\n",
                     ToString(static_cast<SupervisorState>(progress.state.load())), progress.cycles.load(),
                     1e3 * progress.latency_p99.load(),
                     static_cast<unsigned long long>(progress.robot_delay.load()), progress.overruns.load());
      }
    });
  }
  struct MonitorStop {
    Progress* p;
    std::thread* t;
    ~MonitorStop() {
      p->done = true;
      if (t->joinable()) t->join();
    }
  } monitor_stop{&progress, &monitor};

  // Everything that allocates or touches files happens before the robot's first datagram: the cycle
  // (restarted at the robot's pose once it is known), the logger, the per-cycle figures.
  ControlCycleOptions cycle_options = options.cycle;
  // The wire carries six decimals of degrees and millimetres: the safety filter keeps that much margin,
  // so that the rounded command sequence the robot follows stays within the limits too.
  for (int i = 0; i < kNumAxes; ++i) {
    cycle_options.rti.command_resolution[i] = std::max(cycle_options.rti.command_resolution[i],
                                                       kRsiResolution / RsiAxisMapping::Scale(i));
  }
  ControlCycle<Model> cycle(params, cycle_options, params.x_neutral());
  std::unique_ptr<LiveLogger> logger;
  if (!options.log_path.empty()) {
    LiveLogOptions lo;
    lo.path = options.log_path;
    lo.model = Model::kName;
    lo.stage_time = params.stage_time();
    lo.sample_time = ts;
    lo.params = params;
    lo.ring_capacity = options.log_ring_capacity;
    for (int i = 0; i < kNumSupervisorStates; ++i) lo.state_names.push_back(ToString(static_cast<SupervisorState>(i)));
    for (int i = 0; i < kNumTransitionReasons; ++i) lo.reason_names.push_back(ToString(static_cast<TransitionReason>(i)));
    logger = std::make_unique<LiveLogger>(lo);
  }
  // Per-cycle figures, sized for 6 hours at t_s; beyond that only the log keeps them.
  const std::size_t capacity = static_cast<std::size_t>(6 * 3600 / ts);
  summary.latency_s.reserve(capacity);
  summary.preparation_s.reserve(capacity);
  summary.feedback_s.reserve(capacity);
  std::unique_ptr<CpuWakeupLatencyHold> wakeup_hold;  // released when the session ends
  if (options.realtime) {
    summary.realtime_report = EnterRealtime(options);
    if (!options.cpu_latency_path.empty()) {
      wakeup_hold = std::make_unique<CpuWakeupLatencyHold>(options.cpu_latency_path);
      summary.realtime_report += "; " + wakeup_hold->report();
    }
    if (PlanWorker* worker = cycle.plan_worker()) {
      // The second plan's worker at the cycle's priority, on its own CPU.
      summary.realtime_report += "; second plan's worker: " +
                                 worker->EnterRealtime(options.realtime_priority, options.worker_cpu);
    }
    std::fprintf(stderr, "cms_live: realtime: %s\n", summary.realtime_report.c_str());
  }

  // Wait for the robot's first datagram.
  const auto connect_start = Clock::now();
  RobotEvent event = RobotEvent::kTimeout;
  Clock::time_point received = connect_start;
  while (SecondsSince(connect_start, Clock::now()) < options.connect_timeout_s && !(stop && stop->load())) {
    event = link.Receive(0.05);
    received = Clock::now();
    if (event == RobotEvent::kDatagram) break;
  }
  if (event != RobotEvent::kDatagram) {
    summary.end = LiveEnd::kNoRobot;
    if (logger) logger->Close(ToString(summary.end));
    return summary;
  }

  // The pose the robot adds the corrections to: its setpoint (ASPos/ESPos) where it reports one (the
  // commanded position it stands at), else the measured position of its first datagram.
  const VecAxes first_robot =
      link.datagram().has_setpoint ? link.datagram().setpoint_values : link.datagram().robot_values;
  VecAxes q_first;
  options.mapping.FromRobot(first_robot, &q_first);
  VecX x_initial = VecX::Zero();
  x_initial.head<kNumAxes>() = q_first;
  const bool inside = q_first.allFinite() && SafetyFilter(params).IsRecoverable(x_initial);
  const bool at_neutral =
      inside && (q_first - params.q_neutral).cwiseAbs().maxCoeff() <= cycle_options.neutral_position_tolerance;
  if (inside) cycle.Restart(x_initial, at_neutral ? SupervisorState::kCueing : SupervisorState::kStartup);

  std::vector<VecY> preview(N + 1);
  std::vector<VecY> preview_next(N + 1);  // the next cycle's, for the advanced step's preparation
  const PlanStart<Model> plan = options.warm_start != nullptr
                                    ? PlanAsWorkingTrajectory<Model>(*options.warm_start, params)
                                    : PlanStart<Model>();
  std::array<double, 128> last_second{};
  int in_second = 0;
  long cueing_index = 0;
  std::uint64_t last_delay = link.datagram().delay;  // late answers the commanded state has followed
  std::uint64_t seen_delay = last_delay;             // late answers the robot has reported
  double hold_since = -1.0;
  double preparation_s = 0.0;
  const auto t0 = Clock::now();
  cycle.Prepare();
  const std::int64_t allocations_before = options.allocation_count ? options.allocation_count() : 0;
  for (long c = 0;; ++c) {
    const double time = c * ts;
    const bool usable = event == RobotEvent::kDatagram;
    cycle.mutable_supervisor().OnRobotDatagram(usable, time);
    const AxisKalmanFilter& kf = cycle.kalman();
    CycleInput in;
    in.time = time;
    // The robot reports positions only: the velocity "measurements" of axes 0 and 7 are the filter's
    // prediction, so they carry no information and the filter infers velocities from positions.
    in.v_measured_axes_0_7 = Eigen::Vector2d(kf.state()[kNumAxes], kf.state()[2 * kNumAxes - 1]);
    if (usable && inside) {
      options.mapping.FromRobot(link.datagram().robot_values, &in.q_measured);
    } else {
      in.q_measured.setConstant(std::numeric_limits<double>::quiet_NaN());  // the guard rejects it
    }
    // A refused datagram whose IPOC was read (answerable) still tells its Delay and setpoint, if they
    // were readable: a hold of the robot is followed even while its positions are unusable.
    const bool readable = usable || (event == RobotEvent::kUnusable && link.answerable());
    const bool robot_counted_late = readable && link.datagram().delay > seen_delay;
    if (robot_counted_late) seen_delay = link.datagram().delay;
    if (readable && link.datagram().delay > last_delay) {
      // The robot missed an answer and held its position: the commanded state follows the robot, to
      // its setpoint where it reports one (ASPos/ESPos), else to the measured position, at rest. Until
      // a datagram tells where the robot holds, the hold stays pending (last_delay is not advanced).
      VecX x_command = VecX::Zero();
      if (link.datagram().has_setpoint) {
        VecAxes q_setpoint;
        options.mapping.FromRobot(link.datagram().setpoint_values, &q_setpoint);
        x_command.head<kNumAxes>() = q_setpoint;
      } else {
        x_command.head<kNumAxes>() = in.q_measured;
      }
      if (inside && x_command.allFinite()) {
        cycle.controller().SetCommandState(x_command);
        last_delay = link.datagram().delay;
      }
    }
    const bool cueing = cycle.supervisor().state() == SupervisorState::kCueing;
    if (cueing && cueing_index == 0 && options.warm_start != nullptr) {
      // Cueing starts on the offline plan; the commanded state stays where the robot is.
      const VecX x_command = cycle.controller().command_state();
      cycle.controller().SetWorkingTrajectory(plan.x, plan.u);  // same sizes: no allocation
      cycle.controller().SetCommandState(x_command);
    }
    in.reference_age_s = reference->Fill(cueing_index, SecondsSince(t0, received), &preview);
    in.preview = &preview;
    if (cueing && reference->Ended(cueing_index)) cycle.EndOfReference(time);
    if (stop != nullptr && stop->load()) cycle.RequestStop(time);
    const CycleOutput out = inside ? cycle.Step(in) : CycleOutput();
    const long reference_index = cueing && out.qp_ran && out.state == SupervisorState::kCueing ? cueing_index : -1;
    if (cueing) ++cueing_index;

    // Answer: the absolute correction of the commanded position from the first pose.
    VecAxes q_command = inside ? VecAxes(cycle.controller().command_state().template head<kNumAxes>()) : q_first;
    VecAxes robot_command;
    options.mapping.ToRobot(q_command, &robot_command);
    const VecAxes correction = inside ? VecAxes(robot_command - first_robot) : VecAxes(VecAxes::Zero());
    link.Answer(correction, link.last_ipoc());
    const auto answered = Clock::now();
    const double latency = SecondsSince(received, answered);
    // A late cycle: this answer left late, or the robot counted an earlier one late. Several in a row
    // are a fault stop (braking from the next cycle).
    cycle.mutable_supervisor().OnAnswer(latency, robot_counted_late, time);

    const RtiStepStats& last = cycle.controller().last_step();
    // The feedback phase: the plans' comparison and exchange the step made (two plans), then the
    // controller's feedback.
    const double feedback = out.qp_ran ? last.feedback_time_s + cycle.last_exchange_time_s() : 0.0;
    if (summary.latency_s.size() < capacity) {
      summary.latency_s.push_back(latency);
      summary.preparation_s.push_back(preparation_s);
      summary.feedback_s.push_back(feedback);
    }
    if (logger) {
      LiveRecord r;
      r.time = time;
      r.ipoc = link.last_ipoc();
      r.robot_delay = link.datagram().delay;
      r.q = kf.state().head<kNumAxes>();
      r.v = kf.state().tail<kNumAxes>();
      r.u = out.command.command_acceleration;
      r.q_measured = in.q_measured;
      r.q_commanded = q_command;
      r.increment = out.command.increment;
      r.y_reference = preview[0];
      typename Model::State x_model = cycle.controller().working_states()[0];
      x_model.template head<kNx>() = cycle.controller().command_state();
      r.y_model = cycle.controller().model().Output(x_model, out.command.command_acceleration);
      r.supervisor_state = static_cast<int>(out.state);
      r.transition_reason = static_cast<int>(out.transition);
      r.qp_status = static_cast<int>(out.qp_status);
      r.qp_iterations = out.qp_iterations;
      r.measurement_replaced = out.verdict != MeasurementVerdict::kAccepted;
      r.reference_index = reference_index;
      r.latency_answer_s = latency;
      r.preparation_s = preparation_s;
      r.feedback_s = feedback;
      logger->Push(r);
    }
    last_second[in_second++] = latency;
    if (in_second == static_cast<int>(std::lround(1.0 / ts)) || in_second == static_cast<int>(last_second.size())) {
      const int rank = std::max(0, static_cast<int>(std::ceil(0.99 * in_second)) - 1);
      std::nth_element(last_second.begin(), last_second.begin() + rank, last_second.begin() + in_second);
      progress.latency_p99 = last_second[rank];
      in_second = 0;
    }
    progress.cycles = c + 1;
    progress.state = static_cast<int>(cycle.supervisor().state());
    progress.robot_delay = last_delay;
    summary.cycles = c + 1;

    // The session ends after hold_time_s in a hold state (or, with the first pose outside the limits,
    // after hold_time_s of answering with no correction).
    const SupervisorState state = cycle.supervisor().state();
    if (!inside || state == SupervisorState::kHold || state == SupervisorState::kFaultHold) {
      if (hold_since < 0.0) hold_since = time;
      if (time - hold_since >= options.hold_time_s) break;
    } else {
      hold_since = -1.0;
    }

    // Prepare the next cycle, then wait for its datagram.
    const auto prepare_start = Clock::now();
    reference->Fill(cueing_index, SecondsSince(t0, prepare_start), &preview_next);
    cycle.Prepare(&preview_next);
    const auto prepared = Clock::now();
    preparation_s = SecondsSince(prepare_start, prepared);
    // The cycle overran if answering and preparing took longer than t_s: the next datagram then waits
    // (counted; it is a fault only if answers become late, OnAnswer). A datagram that is already waiting
    // is no sign of it by itself: the robot's own clock jitters.
    if (SecondsSince(received, prepared) > ts) {
      ++summary.overruns;
      progress.overruns = summary.overruns;
    }
    event = RobotEvent::kTimeout;
    const auto wait_start = Clock::now();
    while (SecondsSince(wait_start, Clock::now()) < options.robot_timeout_s) {
      event = link.Receive(options.robot_timeout_s);
      // The datagram's arrival, from the kernel's time stamp: a datagram that waited for the end of a
      // long preparation counts its wait in the answer latency.
      received = Clock::now() - std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(link.queue_time()));
      if (event == RobotEvent::kDatagram || event == RobotEvent::kError) break;
      if (event == RobotEvent::kUnusable) {
        if (link.answerable()) break;
        // Unusable and unanswerable: counted by the supervisor, and the wait goes on.
        cycle.mutable_supervisor().OnRobotDatagram(false, time);
      }
    }
    if (event != RobotEvent::kDatagram && event != RobotEvent::kUnusable) {
      summary.end = LiveEnd::kRobotSilent;
      break;
    }
  }

  if (options.allocation_count) summary.cycle_allocations = options.allocation_count() - allocations_before;
  const Supervisor& sup = cycle.supervisor();
  summary.final_state = sup.state();
  summary.fault_reason = sup.fault_reason();
  summary.transitions.assign(sup.transitions().begin(), sup.transitions().begin() + sup.num_transitions());
  summary.robot_link = link.counters();
  summary.robot_delay = last_delay;
  summary.alternative_swaps = cycle.alternative_swaps();
  summary.alternative_restarts = cycle.alternative_restarts();
  summary.alternative_late = cycle.alternative_late();
  if (summary.end != LiveEnd::kRobotSilent || summary.final_state == SupervisorState::kHold ||
      summary.final_state == SupervisorState::kFaultHold) {
    if (!inside) {
      summary.end = LiveEnd::kOutsideLimits;
    } else if (summary.final_state == SupervisorState::kFaultHold) {
      summary.end = LiveEnd::kFaultStop;
    } else if (summary.final_state == SupervisorState::kHold) {
      const bool stale = !summary.transitions.empty() &&
                         std::any_of(summary.transitions.begin(), summary.transitions.end(), [](const auto& t) {
                           return t.reason == TransitionReason::kReferenceStale;
                         });
      summary.end = stale ? LiveEnd::kStaleReference : LiveEnd::kWashedOut;
    }
  }
  if (logger) {
    std::string status = ToString(summary.end);
    if (summary.end == LiveEnd::kFaultStop) status += std::string(": ") + ToString(summary.fault_reason);
    logger->Close(status);
    summary.records_lost = logger->records_lost();
  }
  return summary;
}

}  // namespace

const char* ToString(LiveEnd end) {
  switch (end) {
    case LiveEnd::kWashedOut: return "washed_out";
    case LiveEnd::kStaleReference: return "reference_stale";
    case LiveEnd::kFaultStop: return "fault_stop";
    case LiveEnd::kRobotSilent: return "robot_silent";
    case LiveEnd::kNoRobot: return "no_robot";
    case LiveEnd::kOutsideLimits: return "outside_limits";
  }
  return "unknown";
}

LiveSummary RunLive(const CmsParameters& params, bool augmented_model, const LiveOptions& options,
                    ReferenceSource* reference, const std::atomic<bool>* stop) {
  std::string why;
  if (!options.cycle.IsValid(&why)) throw InputError("live options: " + why);
  if (!(options.hold_time_s >= 0.0) || !(options.robot_timeout_s > 0.0) || !(options.connect_timeout_s > 0.0)) {
    throw InputError("live options: hold_time, robot_timeout and connect_timeout must be positive");
  }
  if (augmented_model) return Run<AugmentedStageModel>(params, options, reference, stop);
  return Run<PlainStageModel>(params, options, reference, stop);
}

}  // namespace cms::live
