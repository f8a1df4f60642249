// The live runtime's logger (docs/live.md): every cycle's record goes from the real-time cycle through a
// preallocated single-producer single-consumer lock-free ring buffer to a writer thread, which appends it
// to chunked, extendable HDF5 datasets and flushes the file every second. The file is a Trajectory
// (the layout of docs/formats.md: /time, /q, /v, /u, /y_reference, /y_model, /timing/preparation,
// /timing/feedback, root attributes model, stage_time, status, objective) plus a /live group with the
// per-cycle link data and a /supervisor group with the supervisor's states and transitions, so that
// cms_compare and h5py read it after a normal end, SIGINT or SIGTERM. Records lost to a full ring are
// counted, and the count is written to the file (/live attribute records_lost); the target is zero.
//
// Push() is the only call the cycle makes: wait-free, no allocation, no lock, no system call.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/parameters.h"
#include "core/types.h"

namespace cms::live {

// One cycle of the live runtime. Plain data, copied into the ring.
struct LiveRecord {
  double time = 0.0;            // [s] since the session's first robot datagram (cycle * t_s)
  std::uint64_t ipoc = 0;       // the robot's cycle counter
  std::uint64_t robot_delay = 0;  // the robot's Delay count
  VecAxes q = VecAxes::Zero();  // estimated axis positions used by the controller (/q)
  VecAxes v = VecAxes::Zero();  // estimated axis velocities (/v)
  VecU u = VecU::Zero();        // acceleration of the command over this cycle (/u)
  VecAxes q_measured = VecAxes::Zero();   // from the robot's datagram, model units (m, rad)
  VecAxes q_commanded = VecAxes::Zero();  // commanded position after this cycle's increment
  VecAxes increment = VecAxes::Zero();    // Delta sent (model units)
  VecY y_reference = VecY::Zero();
  VecY y_model = VecY::Zero();
  int supervisor_state = 0;       // cms::SupervisorState as an integer
  int transition_reason = 0;      // cms::TransitionReason of a transition in this cycle, 0 if none
  int qp_status = 0;              // cms::qp::SolverStatus as an integer
  int qp_iterations = 0;
  bool measurement_replaced = false;  // the guard replaced this cycle's measurement by the prediction
  // The reference sample this cycle cued (a recording's row, or the count of cueing cycles of a
  // stream); -1 in startup, washout, hold and the fault states.
  std::int64_t reference_index = -1;
  double latency_answer_s = 0.0;  // datagram arrived (kernel time stamp) -> answer sent
  double preparation_s = 0.0;     // Prepare() of the previous cycle (for this answer)
  double feedback_s = 0.0;        // Feedback()
};

struct LiveLogOptions {
  std::string path;               // the HDF5 file to create (replaced if it exists)
  std::string model = "SM";       // root attribute model
  double stage_time = 0.048;      // root attribute stage_time [s]
  double sample_time = 0.012;     // root attribute sample_time [s]
  std::size_t ring_capacity = 1 << 14;  // records (about 3 minutes at 12 ms)
  std::size_t chunk_rows = 256;   // HDF5 chunk size in rows
  double flush_interval_s = 1.0;
  // Names of the integer codes, written as attributes of /supervisor/state and
  // /supervisor/transitions so that a reader can decode them.
  std::vector<std::string> state_names, reason_names;
  // Weights and neutral state of the stage cost (eq. 12) behind the objective attribute; x_hat is
  // params.x_neutral() (washout), as cms_online and cms_compare use it.
  CmsParameters params = DefaultParameters();
  // The writer thread's sleep when the ring is empty [s]. The producer never waits on it.
  double poll_interval_s = 0.002;
  // Tests only: the writer thread starts draining this long after construction (or at Close, if
  // that comes first) [s], to fill a small ring on purpose.
  double writer_start_delay_s = 0.0;
};

class LiveLogger {
 public:
  // Creates the file and its datasets and starts the writer thread. Throws InputError naming the path
  // if the file cannot be created.
  explicit LiveLogger(const LiveLogOptions& options);
  ~LiveLogger();  // Close() if not closed
  LiveLogger(const LiveLogger&) = delete;
  LiveLogger& operator=(const LiveLogger&) = delete;

  // From the real-time thread only. Returns false (and counts it) if the ring is full.
  bool Push(const LiveRecord& record);

  // Drains the ring, writes the final root attributes (status, objective: the mean stage cost of
  // eq. 12 over the records, as cms_online reports it) and closes the file. Safe to call from a signal-
  // free context after a signal has been received; idempotent. Call it after the last Push. Throws
  // InputError naming the file if a write failed (the records from then on are counted as lost); the
  // file is closed all the same. A file that is never closed reads as status "running".
  void Close(const std::string& status);

  std::uint64_t records_written() const;
  std::uint64_t records_lost() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cms::live
