// The live programs' wake-up latency hold (online/live/periodic_clock.h): what it writes, that it lets
// go when it ends, that a missing device is a warning, and the kernel's own view while it holds.
#include "online/live/periodic_clock.h"

#include <fcntl.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace cms::live {
namespace {

namespace fs = std::filesystem;

int OpenFileDescriptors() {
  int n = 0;
  for (auto it = fs::directory_iterator("/proc/self/fd"); it != fs::directory_iterator(); ++it) ++n;
  return n;
}

TEST(CpuWakeupLatencyHold, WritesZeroMicrosecondsAndClosesWhenItEnds) {
  const std::string path = ::testing::TempDir() + "/cpu_latency_request_" + std::to_string(::getpid());
  std::ofstream(path).close();
  const int before = OpenFileDescriptors();
  {
    const CpuWakeupLatencyHold hold(path);
    EXPECT_TRUE(hold.held()) << hold.report();
    EXPECT_EQ(hold.report(), "wake-up latency 0 us held (" + path + ")");
    EXPECT_EQ(OpenFileDescriptors(), before + 1);  // the request holds while the file is open
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(bytes, std::string(4, '\0'));  // a binary s32 of 0 us
  }
  EXPECT_EQ(OpenFileDescriptors(), before);
  fs::remove(path);
}

TEST(CpuWakeupLatencyHold, AMissingDeviceIsAWarningThatNamesIt) {
  const std::string path = ::testing::TempDir() + "/no_such_dir/cpu_dma_latency";
  const CpuWakeupLatencyHold hold(path);
  EXPECT_FALSE(hold.held());
  EXPECT_NE(hold.report().find("not held (" + path + ": No such file or directory)"), std::string::npos)
      << hold.report();
}

// The kernel's aggregate request (read back from the device) is 0 while the hold lives.
TEST(CpuWakeupLatencyHold, TheKernelsLatencyTargetIsZeroWhileHeld) {
  const char* device = "/dev/cpu_dma_latency";
  if (::access(device, W_OK) != 0) GTEST_SKIP() << device << " is not writable here (not root, or no PM QoS)";
  const CpuWakeupLatencyHold hold(device);
  ASSERT_TRUE(hold.held()) << hold.report();
  const int fd = ::open(device, O_RDONLY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  std::int32_t target = -1;
  ASSERT_EQ(::read(fd, &target, sizeof(target)), static_cast<ssize_t>(sizeof(target)));
  ::close(fd);
  EXPECT_EQ(target, 0);
}

}  // namespace
}  // namespace cms::live
