// cms_live: the RTI controller driving the robot in real time over the RSI link (docs/live.md).
//   cms_live --robot_port=49152 (--reference=REC.h5 | --vehicle_port=PORT) [--model=sm|am]
//            [--log=LIVE.h5] [--config=FILE] [--warm_start=SOL.h5] [--realtime]
// --reference replays a recording with perfect preview (the paper's experiment) and ends by itself after
// the reference and the washout; --vehicle_port takes the present reference from a vehicle simulator.
// Exit codes: 0 a normal end or a stop request (SIGINT, SIGTERM, the vehicle's end-of-session), washed
// out; 1 the session ended otherwise (a fault stop, the vehicle link fell silent, the robot stopped
// sending or never came, its first pose outside the limits); 2 bad input, unknown flags included.
#include <gflags/gflags.h>
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "core/config.h"
#include "io/cli.h"
#include "io/errors.h"
#include "io/imu_import.h"
#include "io/recording.h"
#include "io/trajectory.h"
#include "online/closed_loop.h"
#include "online/live/live_runtime.h"
#include "online/presets.h"

DEFINE_int32(robot_port, 49152, "UDP port the robot's RSI datagrams come to");
DEFINE_string(bind, "127.0.0.1", "local address the controller binds to (both links)");
DEFINE_string(robot_host, "127.0.0.1", "the only host that may start a robot session");
DEFINE_string(reference, "", "recording to replay with perfect preview (.h5 or .csv)");
DEFINE_int32(vehicle_port, 0, "UDP port of the vehicle link (instead of --reference)");
DEFINE_string(vehicle_host, "127.0.0.1", "the only host the vehicle link accepts");
DEFINE_string(model, "sm", "controller model: sm (plain) or am (with the vibration model)");
DEFINE_string(log, "", "the session's log (HDF5: the Trajectory layout plus /live and /supervisor)");
DEFINE_string(config, "",
              "parameter file (core keys, kalman.*, guard.*, supervisor.*, cycle.*, rti.*, rsi.sign, rsi.offset)");
DEFINE_string(warm_start, "", "offline solution of the --reference recording to start cueing on");
DEFINE_string(preset, "default", "controller setup before --config: default, two_plans, one_plan48, one_plan or paper (docs/online.md, \"Presets\")");
DEFINE_bool(realtime, false, "mlockall, SCHED_FIFO and a CPU affinity for the cycle, the CPUs' wake-up latency held at 0 us (warns if not permitted)");
DEFINE_int32(cpu, 1, "CPU of the cycle's thread with --realtime");
DEFINE_int32(worker_cpu, 0, "CPU of the second plan's worker thread with --realtime (alternative_plan.parallel = 1)");
DEFINE_string(cpu_latency_device, "/dev/cpu_dma_latency",
              "with --realtime, the PM QoS device where the CPUs' wake-up latency is held at 0 us for the session (empty: not touched)");
DEFINE_double(connect_timeout, 60.0, "seconds to wait for the robot's first datagram");
DEFINE_double(robot_timeout, 1.0, "a session ends when the robot has been silent this many seconds");
DEFINE_double(hold_time, 0.5, "seconds to keep answering once washed out or stopped, before ending");

namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void OnSignal(int) { g_stop.store(true); }

int Fail(const std::string& message) {
  std::fprintf(stderr, "cms_live: %s\n", message.c_str());
  return cms::cli::kExitBadInput;
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "cms_live --robot_port=49152 (--reference=REC.h5 | --vehicle_port=PORT) [--model=sm|am] "
      "[--log=LIVE.h5] [--config=FILE] [--warm_start=SOL.h5] [--realtime]");
  if (!cms::cli::ParseFlags("cms_live", &argc, &argv)) return cms::cli::kExitBadInput;
  if (FLAGS_reference.empty() == (FLAGS_vehicle_port == 0)) {
    return Fail("give exactly one of --reference=REC.h5 and --vehicle_port=PORT");
  }
  if (FLAGS_robot_port <= 0 || FLAGS_robot_port > 65535 || FLAGS_vehicle_port < 0 || FLAGS_vehicle_port > 65535) {
    return Fail("--robot_port and --vehicle_port must be in [1, 65535]");
  }
  if (!FLAGS_warm_start.empty() && FLAGS_reference.empty()) return Fail("--warm_start needs --reference");

  cms::CmsParameters params = cms::DefaultParameters();
  cms::live::LiveOptions options;
  std::unique_ptr<cms::live::ReferenceSource> source;
  cms::Recording recording;
  cms::Trajectory warm_start;
  bool augmented = false;
  try {
    options.cycle.kalman = cms::ClosedLoopOptions::TightPrior();
    cms::ApplyPreset(FLAGS_preset, &params, &options.cycle);
    if (!FLAGS_config.empty()) {
      cms::ConfigFile config = cms::ConfigFile::Load(FLAGS_config);
      cms::ApplyConfig(config, &params);
      cms::ApplyControlCycleConfig(config, &options.cycle);
      cms::live::ApplyRsiConfig(config, &options.mapping);
      config.CheckAllUsed();
    }
    augmented = cms::ParseControllerModel(FLAGS_model) == cms::ControllerModel::kAm;
    options.robot.local_host = FLAGS_bind;
    options.robot.local_port = FLAGS_robot_port;
    options.robot.robot_host = FLAGS_robot_host;
    options.log_path = FLAGS_log;
    options.realtime = FLAGS_realtime;
    options.cpu = FLAGS_cpu;
    options.worker_cpu = FLAGS_worker_cpu;
    options.cpu_latency_path = FLAGS_cpu_latency_device;
    options.connect_timeout_s = FLAGS_connect_timeout;
    options.robot_timeout_s = FLAGS_robot_timeout;
    options.hold_time_s = FLAGS_hold_time;
    options.progress = cms::cli::ProgressEnabled();  // the runtime's own line, once a second
    if (!(FLAGS_connect_timeout > 0) || !(FLAGS_robot_timeout > 0) || !(FLAGS_hold_time >= 0)) {
      return Fail("--connect_timeout and --robot_timeout must be > 0, --hold_time >= 0");
    }
    const cms::AlternativePlanOptions& two_plans = options.cycle.alternative;
    if (FLAGS_realtime && two_plans.enabled && two_plans.parallel && FLAGS_worker_cpu == FLAGS_cpu) {
      // Both at SCHED_FIFO on one CPU, the cycle's wait for the second plan would keep it from running.
      return Fail("--worker_cpu must differ from --cpu with --realtime and two plans in parallel "
                  "(alternative_plan.parallel = 1, as in --preset=default)");
    }
    if (two_plans.enabled && two_plans.parallel && std::thread::hardware_concurrency() < 2) {
      // The second plan would share the cycle's CPU: mostly late, and then the run is one plan's on the
      // two plans' long grid (docs/online.md, "Two plans").
      std::fprintf(stderr,
                   "cms_live: warning: two plans in parallel (alternative_plan.parallel = 1, --preset=default) need "
                   "a second core and this machine reports %u; --preset=one_plan48 is the setup for one core\n",
                   std::thread::hardware_concurrency());
    }
    if (!FLAGS_reference.empty()) {
      recording = cms::ReadRecording(FLAGS_reference);
      source = std::make_unique<cms::live::RecordingReplay>(params, recording);
      if (!FLAGS_warm_start.empty()) {
        warm_start = cms::ReadTrajectory(FLAGS_warm_start);
        cms::CheckWarmStart(params, recording, warm_start);
        options.warm_start = &warm_start;
      }
    } else {
      source = std::make_unique<cms::live::VehicleStream>(params, FLAGS_bind, FLAGS_vehicle_port,
                                                          FLAGS_vehicle_host);
    }
  } catch (const cms::ConfigError& e) {
    return Fail(e.what());
  } catch (const cms::InputError& e) {
    return Fail(e.what());
  } catch (const std::exception& e) {
    return Fail(e.what());
  }

  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a signal wakes the wait for the robot
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  cms::live::LiveSummary summary;
  try {
    summary = cms::live::RunLive(params, augmented, options, source.get(), &g_stop);
  } catch (const cms::InputError& e) {
    return Fail(e.what());
  } catch (const std::exception& e) {
    return Fail(e.what());
  }

  const cms::TimingStats latency = cms::ComputeTimingStats(summary.latency_s);
  const cms::TimingStats prep = cms::ComputeTimingStats(summary.preparation_s);
  const cms::TimingStats feed = cms::ComputeTimingStats(summary.feedback_s);
  std::printf("session: %s after %ld cycles; supervisor %s\n", cms::live::ToString(summary.end), summary.cycles,
              cms::ToString(summary.final_state));
  for (const cms::SupervisorTransition& t : summary.transitions) {
    std::printf("  t = %.3f s: %s -> %s (%s)\n", t.time, cms::ToString(t.from), cms::ToString(t.to),
                cms::ToString(t.reason));
  }
  std::printf("answer latency ms: median %.3f p99 %.3f max %.3f; preparation p99 %.3f; feedback p99 %.3f\n",
              1e3 * latency.median, 1e3 * latency.p99, 1e3 * latency.max, 1e3 * prep.p99, 1e3 * feed.p99);
  const cms::live::RobotLinkCounters& c = summary.robot_link;
  std::printf("robot link: %llu received, %llu answered, %llu foreign, %llu oversized, %llu malformed "
              "(%llu answered with the safe command), %llu out of order; robot Delay %llu; overruns %ld; "
              "log records lost %llu\n",
              (unsigned long long)c.received, (unsigned long long)c.answers, (unsigned long long)c.foreign,
              (unsigned long long)c.oversized, (unsigned long long)c.malformed,
              (unsigned long long)c.unusable_answered, (unsigned long long)c.out_of_order,
              (unsigned long long)summary.robot_delay, summary.overruns,
              (unsigned long long)summary.records_lost);
  if (options.cycle.alternative.enabled) {
    std::printf("two plans: %ld exchanged, %ld second plans started on the mirror way, %ld second plans late\n",
                summary.alternative_swaps, summary.alternative_restarts, summary.alternative_late);
  }
  if (!FLAGS_log.empty()) std::printf("wrote %s\n", FLAGS_log.c_str());
  if (summary.end == cms::live::LiveEnd::kWashedOut) return cms::cli::kExitOk;
  std::fprintf(stderr, "cms_live: the session ended: %s%s%s\n", cms::live::ToString(summary.end),
               summary.end == cms::live::LiveEnd::kFaultStop ? ": " : "",
               summary.end == cms::live::LiveEnd::kFaultStop ? cms::ToString(summary.fault_reason) : "");
  return cms::cli::kExitFailed;
}
