// Where the live runtime's reference y_hat comes from (docs/live.md, "References"):
//   RecordingReplay: a recording file with perfect preview (the paper's experiment): at cueing sample i
//                    the controller sees the recording at its next N + 1 stage times (i + k m on the
//                    uniform grid);
//   VehicleStream:   a vehicle simulator over the vehicle link (online/live/vehicle_protocol.h), which
//                    sends only the present value; it is held over the horizon (no predictor). To plug a
//                    predictor in, derive from ReferenceSource and fill the preview from the history.
// Fill() runs inside the cycle: it never allocates and never blocks.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/parameters.h"
#include "io/recording.h"
#include "online/live/udp_socket.h"
#include "online/live/vehicle_protocol.h"

namespace cms::live {

class ReferenceSource {
 public:
  virtual ~ReferenceSource() = default;
  // Fills preview (N + 1 values) for cueing sample `index` (0 when cueing starts) at monotonic time
  // now_s; returns the age of the newest reference sample [s] (0 for a recording).
  virtual double Fill(long index, double now_s, std::vector<VecY>* preview) = 0;
  // True once the reference is over: past a recording's last sample, or the vehicle's end-of-session.
  virtual bool Ended(long index) const = 0;
};

class RecordingReplay : public ReferenceSource {
 public:
  // Throws InputError if the recording's sample time is not t_s or it has fewer than 2 samples.
  RecordingReplay(const CmsParameters& params, const Recording& recording);
  double Fill(long index, double now_s, std::vector<VecY>* preview) override;
  bool Ended(long index) const override { return index >= static_cast<long>(recording_.time.size()); }

 private:
  Recording recording_;
  CmsParameters params_;
  int N_;
};

struct VehicleStreamCounters {
  std::uint64_t received = 0, accepted = 0, foreign = 0, malformed = 0, out_of_order = 0;
};

class VehicleStream : public ReferenceSource {
 public:
  // Binds local_host:port and accepts datagrams from vehicle_host only. Throws std::runtime_error.
  VehicleStream(const CmsParameters& params, const std::string& local_host, int port,
                const std::string& vehicle_host);
  // Drains every datagram waiting, keeps the newest in order, holds it over the horizon. Before the
  // first datagram the reference is the rest value (f0, 0) with age 0 (the simulator has not started);
  // after it, the age is the time since the newest accepted datagram arrived.
  double Fill(long index, double now_s, std::vector<VecY>* preview) override;
  bool Ended(long) const override { return end_of_session_; }
  const VehicleStreamCounters& counters() const { return counters_; }
  int local_port() const { return socket_.local_port(); }

 private:
  UdpSocket socket_;
  UdpAddress vehicle_host_;
  VecY present_;
  bool started_ = false, end_of_session_ = false;
  std::uint64_t last_sequence_ = 0;
  double last_arrival_s_ = 0.0;
  unsigned char buffer_[kVehicleDatagramSize + 8];
  VehicleStreamCounters counters_;
};

}  // namespace cms::live
