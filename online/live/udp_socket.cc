#include "online/live/udp_socket.h"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>

namespace cms::live {

UdpAddress UdpAddress::Parse(const std::string& host, int port) {
  UdpAddress result;
  result.address.sin_family = AF_INET;
  if (port < 0 || port > 65535) {
    throw std::invalid_argument("port " + std::to_string(port) + " is not in [0, 65535]");
  }
  result.address.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::inet_pton(AF_INET, host.c_str(), &result.address.sin_addr) != 1) {
    throw std::invalid_argument("'" + host + "' is not an IPv4 address");
  }
  return result;
}

std::string UdpAddress::ToString() const {
  char text[INET_ADDRSTRLEN] = {0};
  ::inet_ntop(AF_INET, &address.sin_addr, text, sizeof(text));
  return std::string(text) + ":" + std::to_string(ntohs(address.sin_port));
}

bool UdpAddress::SameHost(const UdpAddress& other) const {
  return address.sin_addr.s_addr == other.address.sin_addr.s_addr;
}

bool UdpAddress::SameHostAndPort(const UdpAddress& other) const {
  return SameHost(other) && address.sin_port == other.address.sin_port;
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpSocket::Open(const UdpAddress& local) {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket(): ") + std::strerror(errno));
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&local.address), sizeof(local.address)) != 0) {
    const int error = errno;
    ::close(fd);
    throw std::runtime_error("cannot bind UDP socket to " + local.ToString() + ": " + std::strerror(error));
  }
  // The kernel's arrival time stamp of each datagram (for last_queue_time); without it the queue time
  // reads 0.
  const int on = 1;
  (void)::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on));
  fd_ = fd;
}

int UdpSocket::local_port() const {
  sockaddr_in address{};
  socklen_t length = sizeof(address);
  if (fd_ < 0 || ::getsockname(fd_, reinterpret_cast<sockaddr*>(&address), &length) != 0) return -1;
  return ntohs(address.sin_port);
}

UdpReceiveStatus UdpSocket::Receive(void* buffer, std::size_t capacity, std::size_t* size,
                                    UdpAddress* from, double timeout_s) {
  if (fd_ < 0) return UdpReceiveStatus::kError;
  for (int attempt = 0; attempt < 2; ++attempt) {
    sockaddr_in source{};
    iovec data{buffer, capacity};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr message{};
    message.msg_name = &source;
    message.msg_namelen = sizeof(source);
    message.msg_iov = &data;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof(control);
    // MSG_TRUNC: the return value is the datagram's real length even if it did not fit.
    const ssize_t n = ::recvmsg(fd_, &message, MSG_TRUNC | MSG_DONTWAIT);
    if (n >= 0) {
      last_queue_time_ = 0.0;
      for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec arrival;
          std::memcpy(&arrival, CMSG_DATA(c), sizeof(arrival));
          timespec now;
          ::clock_gettime(CLOCK_REALTIME, &now);
          const double queued = static_cast<double>(now.tv_sec - arrival.tv_sec) +
                                1e-9 * static_cast<double>(now.tv_nsec - arrival.tv_nsec);
          last_queue_time_ = std::clamp(queued, 0.0, 1.0);
        }
      }
      if (size != nullptr) *size = static_cast<std::size_t>(n);
      if (from != nullptr) from->address = source;
      return static_cast<std::size_t>(n) > capacity ? UdpReceiveStatus::kTruncated
                                                     : UdpReceiveStatus::kDatagram;
    }
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return UdpReceiveStatus::kError;
    if (attempt == 1 || !(timeout_s > 0.0)) return UdpReceiveStatus::kTimeout;
    // Wait for the socket to become readable, at most timeout_s (ppoll: nanosecond resolution).
    pollfd descriptor{fd_, POLLIN, 0};
    const double seconds = std::floor(timeout_s);
    timespec wait{static_cast<time_t>(seconds), static_cast<long>((timeout_s - seconds) * 1e9)};
    const int ready = ::ppoll(&descriptor, 1, &wait, nullptr);
    if (ready == 0 || (ready < 0 && errno == EINTR)) return UdpReceiveStatus::kTimeout;
    if (ready < 0) return UdpReceiveStatus::kError;
  }
  return UdpReceiveStatus::kTimeout;
}

bool UdpSocket::Send(const void* data, std::size_t size, const UdpAddress& to) {
  if (fd_ < 0) return false;
  const ssize_t n = ::sendto(fd_, data, size, MSG_DONTWAIT | MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&to.address), sizeof(to.address));
  return n >= 0 && static_cast<std::size_t>(n) == size;
}

bool UdpSourceFilter::Accept(const UdpAddress& from) {
  if (locked_) {
    if (from.SameHostAndPort(peer_)) return true;
  } else if (from.SameHost(allowed_)) {
    peer_ = from;
    locked_ = true;
    return true;
  }
  ++refused_;
  return false;
}

}  // namespace cms::live
