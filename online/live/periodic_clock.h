// Timing and stopping for the live programs (docs/live.md): absolute deadlines on CLOCK_MONOTONIC, so a
// period of t_s never drifts with the work done in a cycle (clock_nanosleep with TIMER_ABSTIME), and
// SIGINT / SIGTERM as a stop request that ends the waits.
#pragma once

#include <ctime>
#include <string>

namespace cms::live {

timespec MonotonicNow();
timespec AddNanoseconds(timespec t, long long nanoseconds);
// Seconds from now to `deadline` (negative once it has passed).
double SecondsUntil(const timespec& deadline);

// Makes SIGINT and SIGTERM set the stop flag (without SA_RESTART, so that waits end with EINTR).
void InstallStopSignals();
bool StopRequested();

// Sleeps until the absolute CLOCK_MONOTONIC time `deadline`; returns false, early, on a stop request.
bool SleepUntil(const timespec& deadline);

// Holds the CPUs' wake-up latency at 0 us while it lives (Linux PM QoS: a request written to
// /dev/cpu_dma_latency holds while the file stays open), so a CPU idle between two cycles waits in its
// shallowest idle state (polling) and the cycle's work after a datagram does not start with a deep
// idle state's exit. Power-hungry by design: for the session only. A failure is a warning in report(),
// never an error (docs/live.md, "Speed").
class CpuWakeupLatencyHold {
 public:
  explicit CpuWakeupLatencyHold(const std::string& path = "/dev/cpu_dma_latency");
  ~CpuWakeupLatencyHold();
  CpuWakeupLatencyHold(const CpuWakeupLatencyHold&) = delete;
  CpuWakeupLatencyHold& operator=(const CpuWakeupLatencyHold&) = delete;

  bool held() const { return fd_ >= 0; }
  const std::string& report() const { return report_; }

 private:
  int fd_ = -1;
  std::string report_;
};

}  // namespace cms::live
