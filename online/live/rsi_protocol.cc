#include "online/live/rsi_protocol.h"

#include <pugixml.hpp>

#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <system_error>
#include <vector>

#include "core/config.h"

namespace cms::live {
namespace {

// ---- The process-wide pugixml allocator (see the top of rsi_protocol.h) ----

constexpr std::size_t kBlockAlignment = 16;
// Enough for the worst datagram of kMaxDatagramSize bytes: every 4 bytes an element (<a/>, 64-byte
// node) or every 5 bytes an attribute ( a="", 40 bytes) needs at most ~32 KiB of nodes, i.e. two of
// pugixml's 32 KiB pages; eight pages leave room for the page headers and alignment.
constexpr std::size_t kArenaCapacity = 8 * 32 * 1024;

struct Arena;

// Precedes every block pugixml gets; 16 bytes so that the block stays 16-byte aligned.
struct alignas(kBlockAlignment) BlockHeader {
  Arena* owner;  // nullptr: the block came from malloc
  std::size_t size;
};
static_assert(sizeof(BlockHeader) == kBlockAlignment, "header must keep blocks aligned");

struct Arena {
  unsigned char* storage = nullptr;
  std::size_t capacity = 0;
  std::size_t used = 0;              // bump offset; touched by the owning (parsing) thread only
  std::atomic<std::int64_t> live{0};  // blocks handed out and not yet freed (freed from any thread)
};

// The arena of the parser that is parsing on this thread, or nullptr.
thread_local Arena* t_active_arena = nullptr;
std::atomic<std::uint64_t> g_arena_fallbacks{0};

void* PugiAllocate(std::size_t size) {
  const std::size_t payload = (size + kBlockAlignment - 1) / kBlockAlignment * kBlockAlignment;
  const std::size_t total = sizeof(BlockHeader) + payload;
  if (Arena* arena = t_active_arena) {
    // No block of this arena is in use any more (pugixml frees a document's pages when it is reset
    // or reloaded): start again from the beginning.
    if (arena->live.load(std::memory_order_acquire) == 0) arena->used = 0;
    if (payload >= size && total <= arena->capacity - arena->used) {
      auto* header = reinterpret_cast<BlockHeader*>(arena->storage + arena->used);
      arena->used += total;
      arena->live.fetch_add(1, std::memory_order_relaxed);
      header->owner = arena;
      header->size = size;
      return header + 1;
    }
    g_arena_fallbacks.fetch_add(1, std::memory_order_relaxed);
  }
  if (total < size) return nullptr;  // overflow
  void* memory = std::malloc(total);  // glibc: 16-byte aligned on x86-64
  if (memory == nullptr) return nullptr;
  auto* header = static_cast<BlockHeader*>(memory);
  header->owner = nullptr;
  header->size = size;
  return header + 1;
}

void PugiDeallocate(void* pointer) {
  if (pointer == nullptr) return;
  BlockHeader* header = static_cast<BlockHeader*>(pointer) - 1;
  if (header->owner != nullptr) {
    header->owner->live.fetch_sub(1, std::memory_order_release);
  } else {
    std::free(header);
  }
}

// Installs the allocator before main(), i.e. before any pugixml document of this process can
// allocate with another one (a block must be freed by the allocator that made it).
struct InstallPugiAllocator {
  InstallPugiAllocator() { pugi::set_memory_management_functions(PugiAllocate, PugiDeallocate); }
};
const InstallPugiAllocator g_install_pugi_allocator;

// Makes `arena` this thread's arena for the lifetime of the scope.
class ActiveArenaScope {
 public:
  explicit ActiveArenaScope(Arena* arena) : previous_(t_active_arena) { t_active_arena = arena; }
  ~ActiveArenaScope() { t_active_arena = previous_; }
  ActiveArenaScope(const ActiveArenaScope&) = delete;
  ActiveArenaScope& operator=(const ActiveArenaScope&) = delete;

 private:
  Arena* previous_;
};

// ---- Numbers ----

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool IsDigit(char c) { return c >= '0' && c <= '9'; }

void Trim(const char** begin, const char** end) {
  while (*begin < *end && IsSpace(**begin)) ++*begin;
  while (*end > *begin && IsSpace((*end)[-1])) --*end;
}

// A decimal number as strtod reads one, without strtod's extensions (hexadecimal, inf, nan):
// [+|-] (digits [. [digits]] | . digits) [(e|E) [+|-] digits], surrounded by optional whitespace. Finite.
// Values that overflow or underflow a double are rejected.
bool ParseDecimal(const char* text, double* value) {
  const char* begin = text;
  const char* end = text + std::strlen(text);
  Trim(&begin, &end);
  const char* p = begin;
  if (p < end && *p == '+') begin = ++p;  // std::from_chars takes '-' but not '+'
  else if (p < end && *p == '-') ++p;
  int mantissa_digits = 0;
  while (p < end && IsDigit(*p)) ++p, ++mantissa_digits;
  if (p < end && *p == '.') {
    ++p;
    while (p < end && IsDigit(*p)) ++p, ++mantissa_digits;
  }
  if (mantissa_digits == 0) return false;
  if (p < end && (*p == 'e' || *p == 'E')) {
    ++p;
    if (p < end && (*p == '+' || *p == '-')) ++p;
    int exponent_digits = 0;
    while (p < end && IsDigit(*p)) ++p, ++exponent_digits;
    if (exponent_digits == 0) return false;
  }
  if (p != end) return false;
  double parsed = 0.0;
  const std::from_chars_result result = std::from_chars(begin, end, parsed, std::chars_format::general);
  if (result.ec != std::errc() || result.ptr != end || !std::isfinite(parsed)) return false;
  *value = parsed;
  return true;
}

// Decimal digits only (no sign, no fraction), surrounded by optional whitespace, at most 2^64 - 1.
bool ParseUnsigned(const char* text, std::uint64_t* value) {
  const char* begin = text;
  const char* end = text + std::strlen(text);
  Trim(&begin, &end);
  if (begin == end) return false;
  for (const char* p = begin; p < end; ++p) {
    if (!IsDigit(*p)) return false;
  }
  std::uint64_t parsed = 0;
  const std::from_chars_result result = std::from_chars(begin, end, parsed, 10);
  if (result.ec != std::errc() || result.ptr != end) return false;
  *value = parsed;
  return true;
}

// ---- Elements ----

constexpr const char* kArmNames[6] = {"A1", "A2", "A3", "A4", "A5", "A6"};
constexpr const char* kExternalNames[2] = {"E1", "E2"};

// Model axis index of arm axis A(i+1) and of external axis E(i+1) (see the top of rsi_protocol.h).
constexpr int kArmAxis[6] = {1, 2, 3, 4, 5, 6};
constexpr int kExternalAxis[2] = {0, 7};

// The first child element of `parent` called `name` (unknown and repeated elements are ignored).
pugi::xml_node FindChild(const pugi::xml_node& parent, const char* name) {
  for (pugi::xml_node child = parent.first_child(); child; child = child.next_sibling()) {
    if (child.type() == pugi::node_element && std::strcmp(child.name(), name) == 0) return child;
  }
  return pugi::xml_node();
}

// Reads the attributes `names` of `element` into values[axes[i]]. Attributes not named are ignored.
RsiParseStatus ReadAxes(const pugi::xml_node& element, const char* const* names, const int* axes,
                        int count, VecAxes* values) {
  if (!element) return RsiParseStatus::kMissingField;
  for (int i = 0; i < count; ++i) {
    const pugi::xml_attribute attribute = element.attribute(names[i]);
    if (!attribute) return RsiParseStatus::kMissingField;
  }
  for (int i = 0; i < count; ++i) {
    if (!ParseDecimal(element.attribute(names[i]).value(), &(*values)[axes[i]])) {
      return RsiParseStatus::kBadNumber;
    }
  }
  return RsiParseStatus::kOk;
}

bool HasAll(const pugi::xml_node& element, const char* const* names, int count) {
  if (!element) return false;
  for (int i = 0; i < count; ++i) {
    if (!element.attribute(names[i])) return false;
  }
  return true;
}

}  // namespace

// ---- Axis mapping ----

RsiAxisMapping::RsiAxisMapping() {
  sign.fill(1.0);
  offset.fill(0.0);
}

double RsiAxisMapping::Scale(int axis) {
  return (axis == 0 || axis == kNumAxes - 1) ? 1000.0 : 180.0 / M_PI;
}

void RsiAxisMapping::ToRobot(const VecAxes& q, VecAxes* robot) const {
  for (int i = 0; i < kNumAxes; ++i) (*robot)[i] = sign[i] * Scale(i) * q[i] + offset[i];
}

void RsiAxisMapping::FromRobot(const VecAxes& robot, VecAxes* q) const {
  // sign is +1 or -1, so 1 / sign = sign.
  for (int i = 0; i < kNumAxes; ++i) (*q)[i] = sign[i] * (robot[i] - offset[i]) / Scale(i);
}

void RsiAxisMapping::DeltaToRobot(const VecAxes& dq, VecAxes* robot) const {
  for (int i = 0; i < kNumAxes; ++i) (*robot)[i] = sign[i] * Scale(i) * dq[i];
}

void RsiAxisMapping::DeltaFromRobot(const VecAxes& robot, VecAxes* dq) const {
  for (int i = 0; i < kNumAxes; ++i) (*dq)[i] = sign[i] * robot[i] / Scale(i);
}

void ApplyRsiConfig(ConfigFile& config, RsiAxisMapping* mapping) {
  if (config.Has("rsi.sign")) {
    const std::string where = config.Where("rsi.sign");
    const std::vector<double> values = config.Take("rsi.sign", kNumAxes);
    for (int i = 0; i < kNumAxes; ++i) {
      if (values[i] != 1.0 && values[i] != -1.0) {
        throw ConfigError(where + ": rsi.sign value " + std::to_string(i + 1) + " must be 1 or -1");
      }
      mapping->sign[i] = values[i];
    }
  }
  if (config.Has("rsi.offset")) {
    const std::vector<double> values = config.Take("rsi.offset", kNumAxes);  // finite: Take checks
    for (int i = 0; i < kNumAxes; ++i) mapping->offset[i] = values[i];
  }
}

const char* ToString(RsiParseStatus status) {
  switch (status) {
    case RsiParseStatus::kOk: return "ok";
    case RsiParseStatus::kOversized: return "oversized";
    case RsiParseStatus::kMalformed: return "malformed";
    case RsiParseStatus::kMissingField: return "missing_field";
    case RsiParseStatus::kBadNumber: return "bad_number";
  }
  return "unknown";
}

std::uint64_t RsiArenaFallbackCount() { return g_arena_fallbacks.load(std::memory_order_relaxed); }

// ---- Parser ----

struct RsiParser::Impl {
  // Declared first so that it outlives the document, whose pages live in it.
  Arena arena;
  std::vector<unsigned char> storage;
  char buffer[kMaxDatagramSize + 1];  // the datagram, parsed in place
  pugi::xml_document document;

  Impl() : storage(kArenaCapacity + kBlockAlignment) {
    // Align the arena's start to kBlockAlignment.
    const auto address = reinterpret_cast<std::uintptr_t>(storage.data());
    const std::size_t shift = (kBlockAlignment - address % kBlockAlignment) % kBlockAlignment;
    arena.storage = storage.data() + shift;
    arena.capacity = kArenaCapacity;
  }
  ~Impl() {
    ActiveArenaScope scope(&arena);
    document.reset();
  }

  // Copies and parses; returns the single root element called `root_name`, or an empty node with
  // *status set.
  pugi::xml_node Load(const char* data, std::size_t size, const char* root_name, RsiParseStatus* status) {
    if (size > kMaxDatagramSize) {
      *status = RsiParseStatus::kOversized;
      return pugi::xml_node();
    }
    if (size > 0) std::memcpy(buffer, data, size);
    buffer[size] = '\0';
    const pugi::xml_parse_result result =
        document.load_buffer_inplace(buffer, size, pugi::parse_default, pugi::encoding_utf8);
    if (!result) {
      *status = RsiParseStatus::kMalformed;
      return pugi::xml_node();
    }
    pugi::xml_node root;
    int elements = 0;
    for (pugi::xml_node child = document.first_child(); child; child = child.next_sibling()) {
      if (child.type() == pugi::node_element) {
        root = child;
        ++elements;
      }
    }
    if (elements != 1 || std::strcmp(root.name(), root_name) != 0) {
      *status = RsiParseStatus::kMalformed;
      return pugi::xml_node();
    }
    *status = RsiParseStatus::kOk;
    return root;
  }
};

RsiParser::RsiParser() : impl_(new Impl) {}
RsiParser::~RsiParser() { delete impl_; }

RsiParseStatus RsiParser::ParseRobot(const char* data, std::size_t size, RobotDatagram* out) {
  ActiveArenaScope scope(&impl_->arena);
  RsiParseStatus status;
  const pugi::xml_node root = impl_->Load(data, size, "Rob", &status);
  if (status != RsiParseStatus::kOk) return status;

  RobotDatagram parsed;
  const pugi::xml_node arm = FindChild(root, "AIPos");
  const pugi::xml_node external = FindChild(root, "EIPos");
  const pugi::xml_node ipoc = FindChild(root, "IPOC");
  const pugi::xml_node delay = FindChild(root, "Delay");
  if (!HasAll(arm, kArmNames, 6) || !HasAll(external, kExternalNames, 2) || !ipoc ||
      (delay && !delay.attribute("D"))) {
    return RsiParseStatus::kMissingField;
  }
  if ((status = ReadAxes(arm, kArmNames, kArmAxis, 6, &parsed.robot_values)) != RsiParseStatus::kOk ||
      (status = ReadAxes(external, kExternalNames, kExternalAxis, 2, &parsed.robot_values)) !=
          RsiParseStatus::kOk) {
    return status;
  }
  if (!ParseUnsigned(ipoc.child_value(), &parsed.ipoc)) return RsiParseStatus::kBadNumber;
  if (delay) {
    if (!ParseUnsigned(delay.attribute("D").value(), &parsed.delay)) return RsiParseStatus::kBadNumber;
    parsed.has_delay = true;
  }
  const pugi::xml_node arm_setpoint = FindChild(root, "ASPos");
  const pugi::xml_node external_setpoint = FindChild(root, "ESPos");
  if (HasAll(arm_setpoint, kArmNames, 6) && HasAll(external_setpoint, kExternalNames, 2)) {
    if ((status = ReadAxes(arm_setpoint, kArmNames, kArmAxis, 6, &parsed.setpoint_values)) !=
            RsiParseStatus::kOk ||
        (status = ReadAxes(external_setpoint, kExternalNames, kExternalAxis, 2,
                           &parsed.setpoint_values)) != RsiParseStatus::kOk) {
      return status;
    }
    parsed.has_setpoint = true;
  }
  *out = parsed;
  return RsiParseStatus::kOk;
}

bool RsiParser::ReadRefused(const char* data, std::size_t size, RobotDatagram* out) {
  ActiveArenaScope scope(&impl_->arena);
  RsiParseStatus status;
  const pugi::xml_node root = impl_->Load(data, size, "Rob", &status);
  if (status != RsiParseStatus::kOk) return false;
  RobotDatagram parsed;
  const pugi::xml_node ipoc = FindChild(root, "IPOC");
  if (!ipoc || !ParseUnsigned(ipoc.child_value(), &parsed.ipoc)) return false;
  parsed.robot_values.setConstant(std::numeric_limits<double>::quiet_NaN());
  const pugi::xml_node delay = FindChild(root, "Delay");
  parsed.has_delay = delay && ParseUnsigned(delay.attribute("D").value(), &parsed.delay);
  if (!parsed.has_delay) parsed.delay = 0;
  const pugi::xml_node arm_setpoint = FindChild(root, "ASPos");
  const pugi::xml_node external_setpoint = FindChild(root, "ESPos");
  parsed.has_setpoint =
      HasAll(arm_setpoint, kArmNames, 6) && HasAll(external_setpoint, kExternalNames, 2) &&
      ReadAxes(arm_setpoint, kArmNames, kArmAxis, 6, &parsed.setpoint_values) == RsiParseStatus::kOk &&
      ReadAxes(external_setpoint, kExternalNames, kExternalAxis, 2, &parsed.setpoint_values) ==
          RsiParseStatus::kOk;
  if (!parsed.has_setpoint) parsed.setpoint_values.setZero();
  *out = parsed;
  return true;
}

RsiParseStatus RsiParser::ParseCorrection(const char* data, std::size_t size, CorrectionDatagram* out) {
  ActiveArenaScope scope(&impl_->arena);
  RsiParseStatus status;
  const pugi::xml_node root = impl_->Load(data, size, "Sen", &status);
  if (status != RsiParseStatus::kOk) return status;

  CorrectionDatagram parsed;
  const pugi::xml_node arm = FindChild(root, "AK");
  const pugi::xml_node external = FindChild(root, "EK");
  const pugi::xml_node ipoc = FindChild(root, "IPOC");
  if (!HasAll(arm, kArmNames, 6) || !HasAll(external, kExternalNames, 2) || !ipoc) {
    return RsiParseStatus::kMissingField;
  }
  if ((status = ReadAxes(arm, kArmNames, kArmAxis, 6, &parsed.correction)) != RsiParseStatus::kOk ||
      (status = ReadAxes(external, kExternalNames, kExternalAxis, 2, &parsed.correction)) !=
          RsiParseStatus::kOk) {
    return status;
  }
  if (!ParseUnsigned(ipoc.child_value(), &parsed.ipoc)) return RsiParseStatus::kBadNumber;
  *out = parsed;
  return RsiParseStatus::kOk;
}

// ---- Formatting ----

namespace {

// Six decimals keep 1e-6 resolution only while a double has digits to spare; larger values (and
// non-finite ones) are refused.
constexpr double kMaxFormattedMagnitude = 1e9;

bool Printable(const VecAxes& values) {
  for (int i = 0; i < kNumAxes; ++i) {
    if (!std::isfinite(values[i]) || std::fabs(values[i]) >= kMaxFormattedMagnitude) return false;
  }
  return true;
}

int Finish(int written, std::size_t capacity) {
  if (written < 0 || static_cast<std::size_t>(written) >= capacity ||
      static_cast<std::size_t>(written) > kMaxDatagramSize) {
    return -1;
  }
  return written;
}

}  // namespace

int FormatCorrection(const CorrectionDatagram& datagram, char* buffer, std::size_t capacity) {
  const VecAxes& c = datagram.correction;
  if (buffer == nullptr || capacity == 0 || !Printable(c)) return -1;
  const int written = std::snprintf(
      buffer, capacity,
      "<Sen Type=\"ImFree\"><AK A1=\"%.6f\" A2=\"%.6f\" A3=\"%.6f\" A4=\"%.6f\" A5=\"%.6f\" A6=\"%.6f\"/>"
      "<EK E1=\"%.6f\" E2=\"%.6f\"/><IPOC>%llu</IPOC></Sen>",
      c[1], c[2], c[3], c[4], c[5], c[6], c[0], c[7], static_cast<unsigned long long>(datagram.ipoc));
  return Finish(written, capacity);
}

int FormatRobot(const RobotDatagram& datagram, char* buffer, std::size_t capacity) {
  const VecAxes& q = datagram.robot_values;
  const VecAxes& s = datagram.has_setpoint ? datagram.setpoint_values : datagram.robot_values;
  if (buffer == nullptr || capacity == 0 || !Printable(q) || !Printable(s)) return -1;
  int written = std::snprintf(
      buffer, capacity,
      "<Rob TYPE=\"KUKA\">"
      "<RIst X=\"0.0\" Y=\"0.0\" Z=\"0.0\" A=\"0.0\" B=\"0.0\" C=\"0.0\"/>"
      "<RSol X=\"0.0\" Y=\"0.0\" Z=\"0.0\" A=\"0.0\" B=\"0.0\" C=\"0.0\"/>"
      "<AIPos A1=\"%.6f\" A2=\"%.6f\" A3=\"%.6f\" A4=\"%.6f\" A5=\"%.6f\" A6=\"%.6f\"/>"
      "<ASPos A1=\"%.6f\" A2=\"%.6f\" A3=\"%.6f\" A4=\"%.6f\" A5=\"%.6f\" A6=\"%.6f\"/>"
      "<EIPos E1=\"%.6f\" E2=\"%.6f\"/><ESPos E1=\"%.6f\" E2=\"%.6f\"/>",
      q[1], q[2], q[3], q[4], q[5], q[6], s[1], s[2], s[3], s[4], s[5], s[6], q[0], q[7], s[0], s[7]);
  if (Finish(written, capacity) < 0) return -1;
  int more;
  if (datagram.has_delay) {
    more = std::snprintf(buffer + written, capacity - written, "<Delay D=\"%llu\"/><IPOC>%llu</IPOC></Rob>",
                         static_cast<unsigned long long>(datagram.delay),
                         static_cast<unsigned long long>(datagram.ipoc));
  } else {
    more = std::snprintf(buffer + written, capacity - written, "<IPOC>%llu</IPOC></Rob>",
                         static_cast<unsigned long long>(datagram.ipoc));
  }
  if (more < 0) return -1;
  return Finish(written + more, capacity);
}

}  // namespace cms::live
