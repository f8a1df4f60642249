// UDP endpoints of the live links (online/live/udp_socket.h) on 127.0.0.1: send and receive, the
// bounded wait, truncation, and the source filter.
#include "online/live/udp_socket.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace cms::live {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// A wait of 50 ms must end within this (a loaded machine, 2 cores shared).
constexpr double kWaitSlack = 0.5;

UdpAddress Loopback(int port) { return UdpAddress::Parse("127.0.0.1", port); }

// Receives one datagram, waiting at most 2 s.
UdpReceiveStatus ReceiveWithin(UdpSocket& socket, char* buffer, std::size_t capacity, std::size_t* size,
                               UdpAddress* from) {
  return socket.Receive(buffer, capacity, size, from, 2.0);
}

TEST(UdpSocketTest, AddressParsing) {
  const UdpAddress a = UdpAddress::Parse("127.0.0.1", 49152);
  EXPECT_EQ(a.ToString(), "127.0.0.1:49152");
  EXPECT_TRUE(a.SameHost(UdpAddress::Parse("127.0.0.1", 1)));
  EXPECT_FALSE(a.SameHostAndPort(UdpAddress::Parse("127.0.0.1", 1)));
  EXPECT_FALSE(a.SameHost(UdpAddress::Parse("127.0.0.2", 49152)));
  EXPECT_THROW(UdpAddress::Parse("localhost", 1), std::invalid_argument);
  EXPECT_THROW(UdpAddress::Parse("::1", 1), std::invalid_argument);
  EXPECT_THROW(UdpAddress::Parse("127.0.0.1", 70000), std::invalid_argument);
}

TEST(UdpSocketTest, SendReceiveTimeoutAndTruncation) {
  UdpSocket receiver, sender;
  receiver.Open(Loopback(0));
  sender.Open(Loopback(0));
  ASSERT_GT(receiver.local_port(), 0);
  char buffer[64];
  std::size_t size = 0;
  UdpAddress from;

  const auto start = Clock::now();
  EXPECT_EQ(receiver.Receive(buffer, sizeof(buffer), &size, &from, 0.05), UdpReceiveStatus::kTimeout);
  const double waited = Seconds(Clock::now() - start);
  EXPECT_GE(waited, 0.045);
  EXPECT_LT(waited, 0.05 + kWaitSlack);
  EXPECT_EQ(receiver.Receive(buffer, sizeof(buffer), &size, &from, 0.0), UdpReceiveStatus::kTimeout);

  ASSERT_TRUE(sender.Send("hello", 5, Loopback(receiver.local_port())));
  ASSERT_EQ(ReceiveWithin(receiver, buffer, sizeof(buffer), &size, &from), UdpReceiveStatus::kDatagram);
  EXPECT_EQ(size, 5u);
  EXPECT_EQ(std::memcmp(buffer, "hello", 5), 0);
  EXPECT_EQ(from.ToString(), "127.0.0.1:" + std::to_string(sender.local_port()));

  const std::string long_datagram(100, 'x');
  ASSERT_TRUE(sender.Send(long_datagram.data(), long_datagram.size(), Loopback(receiver.local_port())));
  EXPECT_EQ(ReceiveWithin(receiver, buffer, sizeof(buffer), &size, &from), UdpReceiveStatus::kTruncated);
  EXPECT_EQ(size, 100u);

  // The answer goes back to the sender's address, as the controller answers the robot.
  ASSERT_TRUE(receiver.Send("back", 4, from));
  ASSERT_EQ(ReceiveWithin(sender, buffer, sizeof(buffer), &size, &from), UdpReceiveStatus::kDatagram);
  EXPECT_EQ(size, 4u);
}

// The queue time is the kernel's arrival stamp to the read: a datagram left waiting 30 ms reads at least
// that, one read at once well under it.
TEST(UdpSocketTest, QueueTimeIsTheWaitBeforeTheRead) {
  UdpSocket receiver, sender;
  receiver.Open(Loopback(0));
  sender.Open(Loopback(0));
  char buffer[16];
  std::size_t size = 0;
  UdpAddress from;
  // Linux turns arrival time stamping on lazily (deferred work) once the first socket asks for it: until
  // then a datagram is stamped when it is read. Wait, bounded, for a probe that shows its queue time.
  bool stamping = false;
  for (int probe = 0; probe < 50 && !stamping; ++probe) {
    ASSERT_TRUE(sender.Send("p", 1, Loopback(receiver.local_port())));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_EQ(ReceiveWithin(receiver, buffer, sizeof(buffer), &size, &from), UdpReceiveStatus::kDatagram);
    stamping = receiver.last_queue_time() >= 0.005;
  }
  ASSERT_TRUE(stamping) << "no datagram in 50 carried its kernel arrival time stamp";
  ASSERT_TRUE(sender.Send("a", 1, Loopback(receiver.local_port())));
  const auto sent = Clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  ASSERT_EQ(ReceiveWithin(receiver, buffer, sizeof(buffer), &size, &from), UdpReceiveStatus::kDatagram);
  const double since_sent = Seconds(Clock::now() - sent);
  EXPECT_GE(receiver.last_queue_time(), 0.025);
  EXPECT_LE(receiver.last_queue_time(), since_sent + 1e-3);
  // Sent while the receiver waits: read within the wake-up time (a loaded machine: kWaitSlack).
  std::thread late_sender([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    sender.Send("b", 1, Loopback(receiver.local_port()));
  });
  ASSERT_EQ(ReceiveWithin(receiver, buffer, sizeof(buffer), &size, &from), UdpReceiveStatus::kDatagram);
  late_sender.join();
  EXPECT_GE(receiver.last_queue_time(), 0.0);
  EXPECT_LT(receiver.last_queue_time(), kWaitSlack);
}

TEST(UdpSocketTest, OpenFailsOnABusyPort) {
  UdpSocket first, second;
  first.Open(Loopback(0));
  EXPECT_THROW(second.Open(Loopback(first.local_port())), std::runtime_error);
}

TEST(UdpSocketTest, SourceFilterLocksOnTheFirstPeer) {
  UdpSocket receiver, robot, intruder;
  receiver.Open(Loopback(0));
  robot.Open(Loopback(0));
  intruder.Open(Loopback(0));
  UdpSourceFilter filter(Loopback(0));
  UdpSourceFilter other_host(UdpAddress::Parse("10.1.2.3", 0));
  char buffer[16];
  std::size_t size;
  UdpAddress from;
  const UdpAddress to = Loopback(receiver.local_port());
  ASSERT_TRUE(robot.Send("r1", 2, to));
  ASSERT_EQ(ReceiveWithin(receiver, buffer, sizeof(buffer), &size, &from), UdpReceiveStatus::kDatagram);
  EXPECT_FALSE(other_host.Accept(from));
  EXPECT_EQ(other_host.refused(), 1u);
  EXPECT_TRUE(filter.Accept(from));
  EXPECT_TRUE(filter.locked());
  EXPECT_EQ(filter.peer().address.sin_port, from.address.sin_port);
  ASSERT_TRUE(intruder.Send("i1", 2, to));
  ASSERT_EQ(ReceiveWithin(receiver, buffer, sizeof(buffer), &size, &from), UdpReceiveStatus::kDatagram);
  EXPECT_FALSE(filter.Accept(from));  // same host, other port: refused once locked
  ASSERT_TRUE(robot.Send("r2", 2, to));
  ASSERT_EQ(ReceiveWithin(receiver, buffer, sizeof(buffer), &size, &from), UdpReceiveStatus::kDatagram);
  EXPECT_TRUE(filter.Accept(from));
  EXPECT_EQ(filter.refused(), 1u);
  filter.Reset();
  EXPECT_FALSE(filter.locked());
}

}  // namespace
}  // namespace cms::live
