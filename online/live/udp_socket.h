// A POSIX UDP endpoint for the live links: bound to a local address and port, non-blocking receive with
// a bounded wait (poll), send to an address, and a source filter (docs/live.md: only the configured
// host may talk; once a session has started, only the host and port of its first datagram).
// No allocation after Open(); errors of the socket calls are reported, never thrown, inside the cycle.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace cms::live {

struct UdpAddress {
  sockaddr_in address{};  // IPv4
  // "127.0.0.1" and a port; throws std::invalid_argument naming the text if it is not an IPv4 address.
  static UdpAddress Parse(const std::string& host, int port);
  std::string ToString() const;  // "127.0.0.1:49152" (allocates: not for the cycle)
  bool SameHost(const UdpAddress& other) const;
  bool SameHostAndPort(const UdpAddress& other) const;
};

enum class UdpReceiveStatus { kDatagram, kTimeout, kTruncated, kError };

class UdpSocket {
 public:
  UdpSocket() = default;
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // Binds to local (port 0: any free port, see local_port()). Throws std::runtime_error with the
  // address and errno text on failure.
  void Open(const UdpAddress& local);
  int local_port() const;
  int fd() const { return fd_; }

  // Waits at most timeout_s (0: do not wait) for one datagram. kTruncated: it was longer than
  // capacity (its size is still returned in *size, and it must be dropped). A signal that interrupts
  // the wait ends it as kTimeout, so that the caller can look at its stop flag.
  UdpReceiveStatus Receive(void* buffer, std::size_t capacity, std::size_t* size, UdpAddress* from,
                           double timeout_s);
  // Returns false if the datagram could not be sent whole.
  bool Send(const void* data, std::size_t size, const UdpAddress& to);
  // How long the datagram of the last kDatagram or kTruncated Receive() had waited in the socket's
  // queue before it was read: now minus the kernel's arrival time stamp (SO_TIMESTAMPNS), so that a
  // latency can be measured from the datagram's arrival rather than from the read. 0 where the kernel
  // gives no time stamp; clamped to [0, 1] s (the stamp is of the wall clock, which may be stepped).
  // Linux enables arrival stamps lazily once the first socket on the machine asks for them: datagrams
  // of the first moments after that may be stamped at the read and read about 0 (a latency then counts
  // from the read, as without stamps).
  double last_queue_time() const { return last_queue_time_; }

 private:
  int fd_ = -1;
  double last_queue_time_ = 0.0;
};

// Who may talk (docs/live.md): datagrams from hosts other than the configured one are refused; the
// first accepted datagram locks the filter to its host and port until Reset().
class UdpSourceFilter {
 public:
  explicit UdpSourceFilter(const UdpAddress& allowed_host) : allowed_(allowed_host) {}
  // True if `from` may talk; counts a refusal otherwise.
  bool Accept(const UdpAddress& from);
  bool locked() const { return locked_; }
  const UdpAddress& peer() const { return peer_; }  // valid once locked()
  std::uint64_t refused() const { return refused_; }
  void Reset() { locked_ = false; }

 private:
  UdpAddress allowed_;
  UdpAddress peer_;
  bool locked_ = false;
  std::uint64_t refused_ = 0;
};

}  // namespace cms::live
