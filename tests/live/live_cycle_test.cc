// The live runtime's cycle in-process: RunLive against a robot thread that speaks RSI on loopback. Every
// cycle (parse, reference, control cycle, answer, log record, Prepare, wait) runs without a single heap
// allocation, SM and AM, with a log and the progress monitor on.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <thread>

#include "core/parameters.h"
#include "io/imu_import.h"
#include "online/live/live_runtime.h"
#include "online/live/periodic_clock.h"
#include "online/live/rsi_protocol.h"
#include "online/live/udp_socket.h"
#include "tests/common/recording_util.h"
#include "tests/common/allocation_counter.h"

namespace cms::live {
namespace {

using cms::testing::FirstSeconds;

constexpr int kRobotCycles = 200;  // 2.4 s


// An ideal robot: it goes exactly to first position + correction and reports that back, every 12 ms.
void RobotThread(int port, std::atomic<int>* answered) {
  const CmsParameters p = DefaultParameters();
  UdpSocket socket;
  socket.Open(UdpAddress::Parse("127.0.0.1", 0));
  const UdpAddress controller = UdpAddress::Parse("127.0.0.1", port);
  RsiAxisMapping mapping;
  RsiParser parser;
  VecAxes first, commanded;
  mapping.ToRobot(p.q_neutral, &first);
  commanded = first;
  char out[kMaxDatagramSize + 1], in[kMaxDatagramSize + 1];
  timespec next = MonotonicNow();
  for (int cycle = 0; cycle < kRobotCycles; ++cycle) {
    RobotDatagram d;
    d.robot_values = commanded;
    d.setpoint_values = commanded;
    d.has_setpoint = true;
    d.ipoc = 1000 + 12 * cycle;
    d.has_delay = true;
    const int size = FormatRobot(d, out, sizeof(out));
    ASSERT_GT(size, 0);
    socket.Send(out, size, controller);
    next = AddNanoseconds(next, 12000000);
    // Bounded: at most the rest of this cycle.
    for (int reads = 0; reads < 100; ++reads) {
      std::size_t n = 0;
      UdpAddress from;
      timespec now = MonotonicNow();
      const double remaining = (next.tv_sec - now.tv_sec) + 1e-9 * (next.tv_nsec - now.tv_nsec);
      if (remaining <= 0) break;
      if (socket.Receive(in, sizeof(in) - 1, &n, &from, remaining) != UdpReceiveStatus::kDatagram) continue;
      CorrectionDatagram c;
      if (parser.ParseCorrection(in, n, &c) == RsiParseStatus::kOk && c.ipoc == d.ipoc) {
        commanded = first + c.correction;
        ++*answered;
        break;
      }
    }
    SleepUntil(next);
  }
}

void ExpectCyclesNeverAllocate(bool augmented) {
  const CmsParameters p = DefaultParameters();
  const int port = 30000 + static_cast<int>(::getpid() % 15000) * 2 + (augmented ? 1 : 0);
  LiveOptions options;
  options.robot.local_port = port;
  options.progress = true;  // the monitor thread prints; its allocations are not the cycle's
  options.hold_time_s = 0.05;
  options.robot_timeout_s = 0.3;
  options.connect_timeout_s = 10.0;
  options.log_path = "/tmp/cms_live_cycle_" + std::to_string(::getpid()) + (augmented ? "_am" : "_sm") + ".h5";
  options.allocation_count = &cms::testing::ThreadAllocationCount;
  // This test is about allocations, not timing: late cycles on a shared test machine (ctest runs two
  // tests at once beside the robot, logger and monitor threads) are left to the benchmark, as in the
  // end-to-end tests.
  options.cycle.supervisor.max_consecutive_overruns = 1000;
  RecordingReplay reference(p, FirstSeconds(LoadBundledRecording(p.sample_time), 1.0));
  std::atomic<int> answered{0};
  std::thread robot(RobotThread, port, &answered);
  const LiveSummary summary = RunLive(p, augmented, options, &reference, nullptr);
  robot.join();
  std::remove(options.log_path.c_str());
  EXPECT_GT(summary.cycles, kRobotCycles / 2);
  EXPECT_GT(answered.load(), kRobotCycles / 2);
  EXPECT_EQ(summary.cycle_allocations, 0) << summary.cycles << " cycles";
  EXPECT_EQ(summary.records_lost, 0u);
  ASSERT_FALSE(summary.transitions.empty());
  EXPECT_EQ(summary.transitions[0].reason, TransitionReason::kEndOfReference);
}

TEST(LiveCycle, NeverAllocatesSm) { ExpectCyclesNeverAllocate(false); }
TEST(LiveCycle, NeverAllocatesAm) { ExpectCyclesNeverAllocate(true); }

}  // namespace
}  // namespace cms::live
