// Small helpers on Recordings shared by the tests.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "io/recording.h"
#include "io/synthetic.h"

namespace cms::testing {

// The first `seconds` of a recording (all of it if it is shorter).
inline Recording FirstSeconds(const Recording& r, double seconds) {
  const int n = std::min<int>(r.time.size(), static_cast<int>(std::lround(seconds / r.sample_time)) + 1);
  Recording out = r;
  out.time = r.time.head(n);
  out.specific_force = r.specific_force.topRows(n);
  out.angular_velocity = r.angular_velocity.topRows(n);
  return out;
}

// The paper battery's signal `file_name` (cms_signal --battery), at `sample_time`; a test failure and an
// empty Recording if the battery has no such signal.
inline Recording BatterySignal(const std::string& file_name, double sample_time) {
  for (const BatteryEntry& entry : PaperBattery(sample_time)) {
    if (entry.file_name == file_name) return MakeSyntheticSignal(entry.options);
  }
  ADD_FAILURE() << "no " << file_name << " in the battery";
  return Recording();
}

}  // namespace cms::testing
