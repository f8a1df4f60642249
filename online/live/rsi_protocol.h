// The robot link (docs/live.md): XML datagrams in the dialect of KUKA's Robot Sensor Interface (RSI) in
// IPO mode. The robot is the client and the clock: every t_s it sends a <Rob> datagram with its measured
// axis positions and the cycle counter IPOC; the controller answers each one with a <Sen> datagram that
// carries the absolute corrections AK (arm, degrees) and EK (external axes, mm) and the same IPOC.
//
//   robot -> controller:  <Rob TYPE="KUKA"> <AIPos A1=".." .. A6=".."/> <EIPos E1=".." E2=".."/>
//                          <Delay D="n"/> <IPOC>n</IPOC> </Rob>   (any order; unknown elements ignored)
//   controller -> robot:  <Sen Type="ImFree"><AK A1=".." .. A6=".."/><EK E1=".." E2=".."/>
//                          <IPOC>n</IPOC></Sen>
//
// Axis mapping between the model's axis vector q (SI: m for axes 0 and 7, rad for axes 1-6) and the
// robot's values: robot value = sign_i * q_i' + offset_i, with q_i' in degrees (axes 1-6 -> A1..A6) or
// millimetres (axis 0 -> E1, the linear rail; axis 7 -> E2, the cabin rail).
//
// Parsing uses pugixml on a fixed-capacity arena owned by the parser, so that ParseRobot() and
// ParseCorrection() never allocate after construction (the live cycle's real-time path); formatting
// writes into a caller's fixed buffer.
//
// pugixml's allocator is process-wide (pugi::set_memory_management_functions), so this unit installs
// one for the whole process, once, before main(): every block carries a 16-byte header naming its
// owner. While a parser is parsing, the calling thread's allocations come from that parser's arena (a
// bump pointer, rewound when all of its blocks have been freed; blocks may be freed from any thread);
// beyond the arena's capacity, and for every pugixml use outside a parser, the block comes from
// malloc. Fallbacks inside a parse are counted (RsiArenaFallbackCount(), expected 0: the arena is
// sized for the worst datagram of kMaxDatagramSize bytes).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/types.h"

namespace cms {
class ConfigFile;
}

namespace cms::live {

// Resolution of the numbers on the wire, in robot units (degrees, mm): six digits after the point.
constexpr double kRsiResolution = 1e-6;

// Largest datagram either side accepts; anything longer is rejected as oversized.
constexpr std::size_t kMaxDatagramSize = 2048;

// Model axis <-> robot value conversion (see the top of this file).
struct RsiAxisMapping {
  std::array<double, kNumAxes> sign;    // +1 or -1 per model axis 0..7
  std::array<double, kNumAxes> offset;  // robot units (mm for axes 0 and 7, degrees for 1-6)
  RsiAxisMapping();                     // signs +1, offsets 0
  // Model axis vector (m, rad) -> robot values in the order of q (E1, A1..A6, E2), robot units.
  void ToRobot(const VecAxes& q, VecAxes* robot) const;
  void FromRobot(const VecAxes& robot, VecAxes* q) const;
  // Increments: the same without the offsets (corrections are differences of positions).
  void DeltaToRobot(const VecAxes& dq, VecAxes* robot) const;
  void DeltaFromRobot(const VecAxes& robot, VecAxes* dq) const;
  // Robot units per model unit of axis i: 1000 (mm per m) for axes 0 and 7, 180/pi for axes 1-6.
  static double Scale(int axis);
};

// Reads the optional config keys rsi.sign (8 values, each +1 or -1) and rsi.offset (8 finite values,
// robot units), in the model's axis order [E1, A1..A6, E2]. Throws ConfigError naming the key and where
// it was set. Both the controller and cms_robot_sim read them, so that one file configures both sides.
void ApplyRsiConfig(ConfigFile& config, RsiAxisMapping* mapping);

enum class RsiParseStatus {
  kOk,
  kOversized,      // longer than kMaxDatagramSize
  kMalformed,      // not well-formed XML (truncated datagrams end here), or the wrong root element
  kMissingField,   // a required element or attribute is absent
  kBadNumber,      // a value is not a number, not finite, or (IPOC, Delay) not an unsigned integer
};
const char* ToString(RsiParseStatus status);

// What the robot sends. robot_values are in robot units in the order of the model axes:
// [E1, A1, A2, A3, A4, A5, A6, E2].
struct RobotDatagram {
  VecAxes robot_values = VecAxes::Zero();
  std::uint64_t ipoc = 0;
  std::uint64_t delay = 0;  // <Delay D=".."/>; 0 if the element is absent
  bool has_delay = false;
  // The robot's commanded (setpoint) positions ASPos A1..A6 and ESPos E1, E2, same order and units;
  // has_setpoint only if both elements are present with all of these attributes. FormatRobot writes
  // robot_values there when has_setpoint is false.
  VecAxes setpoint_values = VecAxes::Zero();
  bool has_setpoint = false;
};

// What the controller answers: absolute corrections in robot units, [E1, A1..A6, E2] order.
struct CorrectionDatagram {
  VecAxes correction = VecAxes::Zero();
  std::uint64_t ipoc = 0;
};

class RsiParser {
 public:
  RsiParser();   // sizes the arena; the only allocation
  ~RsiParser();
  RsiParser(const RsiParser&) = delete;
  RsiParser& operator=(const RsiParser&) = delete;

  // Robot -> controller. AIPos A1..A6, EIPos E1 and E2, and IPOC are required; Delay is optional.
  // On anything but kOk *out is unchanged. Never allocates, never reads beyond data[size - 1].
  RsiParseStatus ParseRobot(const char* data, std::size_t size, RobotDatagram* out);
  // What can still be read of a robot datagram that ParseRobot refused (a bad position, a missing
  // element): its IPOC, so that it can be answered with the safe command, and, each where readable, the
  // Delay count and the setpoint (ASPos, ESPos), so that the controller can follow a hold of the robot
  // even while its measured positions are unusable. out->robot_values are NaN. False (and *out
  // unchanged) if the XML is not well formed or has no readable IPOC. Never allocates.
  bool ReadRefused(const char* data, std::size_t size, RobotDatagram* out);
  // Controller -> robot (for the robot emulator and tests): AK A1..A6, EK E1 and E2, IPOC required.
  RsiParseStatus ParseCorrection(const char* data, std::size_t size, CorrectionDatagram* out);

 private:
  struct Impl;
  Impl* impl_;
};

// Write the datagram into buffer (NUL-terminated); returns its length without the NUL, or -1 if it does
// not fit (in capacity or in kMaxDatagramSize), or a value is not finite or so large (|value| >= 1e9)
// that six decimals no longer hold (nothing that cannot be parsed back is ever sent). Numbers are
// printed with six digits after the decimal point ("%.6f"). Never allocates.
int FormatCorrection(const CorrectionDatagram& datagram, char* buffer, std::size_t capacity);
// FormatRobot also writes zero Cartesian poses <RIst/> and <RSol/>, which kuka_rsi_hw_interface expects.
int FormatRobot(const RobotDatagram& datagram, char* buffer, std::size_t capacity);

// Blocks that a parse had to take from malloc because its parser's arena was full (process-wide).
std::uint64_t RsiArenaFallbackCount();

}  // namespace cms::live
