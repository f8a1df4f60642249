#include "online/live/periodic_clock.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstring>

namespace cms::live {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnStopSignal(int) { g_stop = 1; }

}  // namespace

timespec MonotonicNow() {
  timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  return now;
}

timespec AddNanoseconds(timespec t, long long nanoseconds) {
  const long long total = static_cast<long long>(t.tv_nsec) + nanoseconds;
  long long seconds = total / 1000000000LL, rest = total % 1000000000LL;
  if (rest < 0) rest += 1000000000LL, --seconds;
  t.tv_sec += static_cast<time_t>(seconds);
  t.tv_nsec = static_cast<long>(rest);
  return t;
}

double SecondsUntil(const timespec& deadline) {
  const timespec now = MonotonicNow();
  return static_cast<double>(deadline.tv_sec - now.tv_sec) + 1e-9 * (deadline.tv_nsec - now.tv_nsec);
}

void InstallStopSignals() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool StopRequested() { return g_stop != 0; }

bool SleepUntil(const timespec& deadline) {
  while (!g_stop) {
    const int result = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr);
    if (result == 0) return true;
    if (result != EINTR) return !g_stop;
  }
  return false;
}

CpuWakeupLatencyHold::CpuWakeupLatencyHold(const std::string& path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) {
    report_ = "wake-up latency not held (" + path + ": " + std::strerror(errno) + ")";
    return;
  }
  const std::int32_t microseconds = 0;  // the kernel reads a binary s32
  if (::write(fd_, &microseconds, sizeof(microseconds)) != static_cast<ssize_t>(sizeof(microseconds))) {
    report_ = "wake-up latency not held (" + path + ": " + std::strerror(errno) + ")";
    ::close(fd_);
    fd_ = -1;
    return;
  }
  report_ = "wake-up latency 0 us held (" + path + ")";
}

CpuWakeupLatencyHold::~CpuWakeupLatencyHold() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace cms::live
