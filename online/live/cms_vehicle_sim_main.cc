// cms_vehicle_sim: the vehicle side of the vehicle link (docs/live.md). Replays a Recording (or the
// bundled real one) at real time, one datagram (online/live/vehicle_protocol.h) per sample, sent at
// absolute times of CLOCK_MONOTONIC, to the controller.
//   cms_vehicle_sim [--reference=REC.h5] [--controller_host=127.0.0.1 --controller_port=49153]
//                   [--start_delay=S] [--end_flag=true] [--repeat_last=S] [--silence_at=T:S]
// Exit codes (io/cli.h): 0 done (or SIGINT/SIGTERM), 2 bad input.
#include <gflags/gflags.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "io/cli.h"
#include "io/errors.h"
#include "io/imu_import.h"
#include "io/recording.h"
#include "online/live/periodic_clock.h"
#include "online/live/udp_socket.h"
#include "online/live/vehicle_protocol.h"

DEFINE_string(reference, "", "Recording to replay (.h5 or .csv); default: the bundled real recording");
DEFINE_string(controller_host, "127.0.0.1", "address of the controller");
DEFINE_int32(controller_port, 49153, "the controller's vehicle port");
DEFINE_string(local_host, "127.0.0.1", "local address to send from");
DEFINE_int32(local_port, 0, "local port to send from (0: any free port)");
DEFINE_double(start_delay, 0.0, "seconds to wait before the first datagram");
DEFINE_bool(end_flag, true, "set the end-of-session flag in the last datagram");
DEFINE_double(repeat_last, 0.0, "keep sending the last sample for this many seconds after the recording");
DEFINE_string(silence_at, "", "T:S[,T:S...]: send nothing for S seconds from session time T");
DEFINE_double(sample_time, 0.012, "sample time of the bundled recording [s] (a file has its own)");

namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "cms_vehicle_sim: %s\n", message.c_str());
  return cms::cli::kExitBadInput;
}

struct Silence {
  double start = 0.0, length = 0.0;
};

std::vector<Silence> ParseSilences(const std::string& text) {
  std::vector<Silence> silences;
  std::stringstream stream(text);
  std::string item;
  while (!text.empty() && std::getline(stream, item, ',')) {
    const std::size_t colon = item.find(':');
    char* end1 = nullptr;
    char* end2 = nullptr;
    const std::string a = item.substr(0, colon), b = colon == std::string::npos ? "" : item.substr(colon + 1);
    Silence s{std::strtod(a.c_str(), &end1), std::strtod(b.c_str(), &end2)};
    if (colon == std::string::npos || a.empty() || b.empty() || *end1 != '\0' || *end2 != '\0' ||
        !std::isfinite(s.start) || !std::isfinite(s.length) || s.start < 0.0 || s.length < 0.0) {
      throw cms::InputError("--silence_at: '" + item + "' is not T:S with T, S >= 0");
    }
    silences.push_back(s);
  }
  return silences;
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "cms_vehicle_sim [--reference=REC.h5] [--controller_host=H --controller_port=P] [--start_delay=S] "
      "[--end_flag=true] [--repeat_last=S] [--silence_at=T:S]");
  if (!cms::cli::ParseFlags("cms_vehicle_sim", &argc, &argv)) return cms::cli::kExitBadInput;

  cms::Recording recording;
  std::vector<Silence> silences;
  cms::live::UdpAddress controller, local;
  try {
    if (!(FLAGS_start_delay >= 0.0) || !std::isfinite(FLAGS_start_delay)) return Fail("--start_delay must be >= 0");
    if (!(FLAGS_repeat_last >= 0.0) || !std::isfinite(FLAGS_repeat_last)) return Fail("--repeat_last must be >= 0");
    silences = ParseSilences(FLAGS_silence_at);
    controller = cms::live::UdpAddress::Parse(FLAGS_controller_host, FLAGS_controller_port);
    local = cms::live::UdpAddress::Parse(FLAGS_local_host, FLAGS_local_port);
    recording = FLAGS_reference.empty() ? cms::LoadBundledRecording(FLAGS_sample_time)
                                        : cms::ReadRecording(FLAGS_reference);
  } catch (const cms::InputError& e) {
    return Fail(e.what());
  } catch (const std::invalid_argument& e) {
    return Fail(e.what());
  }
  cms::live::UdpSocket socket;
  try {
    socket.Open(local);
  } catch (const std::exception& e) {
    return Fail(e.what());
  }
  cms::live::InstallStopSignals();

  const double ts = recording.sample_time;
  const long long ts_ns = std::llround(ts * 1e9);
  const long samples = static_cast<long>(recording.size());
  const long repeats = static_cast<long>(std::llround(FLAGS_repeat_last / ts));
  const long total = samples + repeats;

  timespec next = cms::live::AddNanoseconds(cms::live::MonotonicNow(), std::llround(FLAGS_start_delay * 1e9));
  long sent = 0, silent = 0, failed = 0;
  unsigned char buffer[cms::live::kVehicleDatagramSize];
  for (long i = 0; i < total; ++i) {
    if (!cms::live::SleepUntil(next)) break;
    next = cms::live::AddNanoseconds(next, ts_ns);
    const double t = i * ts;  // session time
    bool quiet = false;
    for (const Silence& s : silences) quiet = quiet || (t >= s.start - 1e-9 && t < s.start + s.length - 1e-9);
    if (quiet) {
      ++silent;
      continue;
    }
    const long row = i < samples ? i : samples - 1;
    cms::live::VehicleDatagram datagram;
    datagram.sequence = static_cast<std::uint64_t>(i);
    datagram.time = recording.time(0) + t;
    datagram.reference = recording.Output(row);
    if (FLAGS_end_flag && i == total - 1) datagram.flags = cms::live::kVehicleFlagEndOfSession;
    const int size = cms::live::FormatVehicle(datagram, buffer, sizeof(buffer));
    if (size < 0) return Fail("sample " + std::to_string(row) + " is not finite");
    if (socket.Send(buffer, static_cast<std::size_t>(size), controller)) {
      ++sent;
    } else {
      ++failed;
    }
  }
  std::printf("cms_vehicle_sim: %ld datagrams sent, %ld silent, %ld failed%s\n", sent, silent, failed,
              cms::live::StopRequested() ? " (interrupted)" : "");
  return 0;
}
