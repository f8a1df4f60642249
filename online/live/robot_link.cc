#include "online/live/robot_link.h"

#include <cmath>

namespace cms::live {

RobotLink::RobotLink(const RobotLinkOptions& options)
    : options_(options), robot_host_(UdpAddress::Parse(options.robot_host, 0)) {
  socket_.Open(UdpAddress::Parse(options.local_host, options.local_port));
}

RobotEvent RobotLink::Receive(double timeout_s) {
  std::size_t size = 0;
  UdpAddress from;
  const UdpReceiveStatus status = socket_.Receive(buffer_, kMaxDatagramSize, &size, &from, timeout_s);
  if (status == UdpReceiveStatus::kTimeout) return RobotEvent::kTimeout;
  if (status == UdpReceiveStatus::kError) return RobotEvent::kError;
  ++counters_.received;
  // Who may talk: the configured robot host; once the session has started, only its first sender.
  if (session_started_ ? !from.SameHostAndPort(session_) : !from.SameHost(robot_host_)) {
    ++counters_.foreign;
    return RobotEvent::kDropped;
  }
  answerable_ = false;
  if (status == UdpReceiveStatus::kTruncated) {
    ++counters_.oversized;
    return session_started_ ? RobotEvent::kUnusable : RobotEvent::kDropped;
  }
  RobotDatagram parsed;
  last_status_ = parser_.ParseRobot(buffer_, size, &parsed);
  if (last_status_ != RsiParseStatus::kOk) {
    ++counters_.malformed;
    // Unusable, but answerable if its IPOC is readable and new: the robot then gets the safe command.
    // datagram() then holds what was readable (NaN positions; Delay and setpoint where readable).
    if (!session_started_) return RobotEvent::kDropped;
    RobotDatagram refused;
    if (parser_.ReadRefused(buffer_, size, &refused) && refused.ipoc > last_ipoc_) {
      last_ipoc_ = refused.ipoc;
      datagram_ = refused;
      answerable_ = true;
      ++counters_.unusable_answered;
    }
    return RobotEvent::kUnusable;
  }
  if (session_started_ && parsed.ipoc <= last_ipoc_) {
    ++counters_.out_of_order;
    return RobotEvent::kDropped;
  }
  if (!session_started_) {
    session_started_ = true;
    session_ = from;
  }
  last_ipoc_ = parsed.ipoc;
  datagram_ = parsed;
  return RobotEvent::kDatagram;
}

bool RobotLink::Answer(const VecAxes& correction, std::uint64_t ipoc) {
  CorrectionDatagram answer;
  answer.correction = correction;
  answer.ipoc = ipoc;
  const int n = FormatCorrection(answer, answer_, sizeof(answer_));
  if (n < 0) return false;
  if (!socket_.Send(answer_, static_cast<std::size_t>(n), session_)) {
    ++counters_.send_failures;
    return false;
  }
  ++counters_.answers;
  return true;
}

}  // namespace cms::live
