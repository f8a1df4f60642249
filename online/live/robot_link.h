// The controller's end of the robot link (docs/live.md, "The robot link"): a UDP server that receives
// the robot's RSI datagrams, keeps to one session (only the configured robot host may start it; then only
// the host and port of its first datagram), drops what cannot be used, and answers each usable datagram
// with the absolute correction and the datagram's IPOC.
//
// Receive() never allocates; what it drops is counted by class:
//   foreign     from another host, or another host:port once the session has started;
//   oversized   longer than kMaxDatagramSize;
//   malformed   not parsed (any RsiParseStatus but kOk), see RsiParser;
//   out_of_order an IPOC not above the last accepted one (a duplicate or a late arrival).
// A malformed or oversized datagram from the session's robot is handed on as `unusable`; if its IPOC can
// still be read it is `answerable`, and the cycle answers it with the safe command: the robot is never
// left unanswered when an answer can be formed.
#pragma once

#include <cstdint>
#include <string>

#include "online/live/rsi_protocol.h"
#include "online/live/udp_socket.h"

namespace cms::live {

struct RobotLinkOptions {
  std::string local_host = "127.0.0.1";
  int local_port = 49152;
  std::string robot_host = "127.0.0.1";  // the only host that may start a session
};

enum class RobotEvent {
  kDatagram,  // a usable datagram: datagram() holds it
  kUnusable,  // from the session's robot but unusable; answerable() if its IPOC was read, and then
              // datagram() holds what was readable (RsiParser::ReadRefused)
  kDropped,   // counted and dropped
  kTimeout,   // nothing within the wait
  kError,     // the socket failed (errno in the log)
};

struct RobotLinkCounters {
  std::uint64_t received = 0, foreign = 0, oversized = 0, malformed = 0, out_of_order = 0,
                unusable_answered = 0, answers = 0, send_failures = 0;
};

class RobotLink {
 public:
  // Binds; throws std::runtime_error naming the address if it cannot.
  explicit RobotLink(const RobotLinkOptions& options);

  // Waits at most timeout_s for a datagram. Never allocates.
  RobotEvent Receive(double timeout_s);

  const RobotDatagram& datagram() const { return datagram_; }
  std::uint64_t last_ipoc() const { return last_ipoc_; }
  bool session_started() const { return session_started_; }
  bool answerable() const { return answerable_; }  // of the last kUnusable
  const RsiParseStatus& last_parse_status() const { return last_status_; }
  // How long the last received datagram had waited in the socket before Receive() read it
  // (UdpSocket::last_queue_time).
  double queue_time() const { return socket_.last_queue_time(); }

  // Sends <Sen> with the correction (robot units, [E1, A1..A6, E2]) and the IPOC of the datagram it
  // answers. False if a value is not finite (nothing is sent) or the send failed.
  bool Answer(const VecAxes& correction, std::uint64_t ipoc);

  const RobotLinkCounters& counters() const { return counters_; }
  int local_port() const { return socket_.local_port(); }

 private:
  RobotLinkOptions options_;
  UdpSocket socket_;
  UdpAddress robot_host_;
  UdpAddress session_;  // host and port of the first datagram
  bool session_started_ = false;
  bool answerable_ = false;
  RsiParser parser_;
  RobotDatagram datagram_;
  RsiParseStatus last_status_ = RsiParseStatus::kOk;
  std::uint64_t last_ipoc_ = 0;
  char buffer_[kMaxDatagramSize + 1];
  char answer_[kMaxDatagramSize];
  RobotLinkCounters counters_;
};

}  // namespace cms::live
