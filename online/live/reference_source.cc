#include "online/live/reference_source.h"

#include <algorithm>
#include <cmath>

#include "io/errors.h"

namespace cms::live {

RecordingReplay::RecordingReplay(const CmsParameters& params, const Recording& recording)
    : recording_(recording), params_(params), N_(params.horizon) {
  if (std::abs(recording.sample_time - params.sample_time) > 1e-9) {
    throw InputError("reference sample time " + std::to_string(recording.sample_time) +
                     " s is not the controller's t_s = " + std::to_string(params.sample_time) + " s");
  }
  if (recording.time.size() < 2) throw InputError("reference has fewer than 2 samples");
}

double RecordingReplay::Fill(long index, double, std::vector<VecY>* preview) {
  const long n = static_cast<long>(recording_.time.size());
  for (int k = 0; k <= N_; ++k) {
    const long i = std::clamp(index + static_cast<long>(params_.stage_offset(k)), 0L, n - 1);  // past the end: held
    (*preview)[k] << recording_.specific_force.row(i).transpose(),
        recording_.angular_velocity.row(i).transpose();
  }
  return 0.0;
}

VehicleStream::VehicleStream(const CmsParameters& params, const std::string& local_host, int port,
                             const std::string& vehicle_host)
    : vehicle_host_(UdpAddress::Parse(vehicle_host, 0)) {
  socket_.Open(UdpAddress::Parse(local_host, port));
  present_ << params.rest_specific_force(), Vec3::Zero();
}

double VehicleStream::Fill(long, double now_s, std::vector<VecY>* preview) {
  // Bounded: at most 256 datagrams a cycle (a vehicle simulator sends about one).
  for (int n = 0; n < 256; ++n) {
    std::size_t size = 0;
    UdpAddress from;
    const UdpReceiveStatus status = socket_.Receive(buffer_, sizeof(buffer_), &size, &from, 0.0);
    if (status == UdpReceiveStatus::kTimeout || status == UdpReceiveStatus::kError) break;
    ++counters_.received;
    if (!from.SameHost(vehicle_host_)) {
      ++counters_.foreign;
      continue;
    }
    VehicleDatagram d;
    if (status == UdpReceiveStatus::kTruncated || ParseVehicle(buffer_, size, &d) != VehicleParseStatus::kOk) {
      ++counters_.malformed;
      continue;
    }
    if (started_ && d.sequence <= last_sequence_) {
      ++counters_.out_of_order;
      continue;
    }
    ++counters_.accepted;
    started_ = true;
    last_sequence_ = d.sequence;
    last_arrival_s_ = now_s;
    present_ = d.reference;
    if (d.flags & kVehicleFlagEndOfSession) end_of_session_ = true;
  }
  for (auto& y : *preview) y = present_;
  return started_ ? now_s - last_arrival_s_ : 0.0;
}

}  // namespace cms::live
