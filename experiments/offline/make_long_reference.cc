// Builds a long reference for experiments/bench_offline.sh: the bundled 60 s real recording
// (data/comma2k19_city_60s_imu.csv, imported per SPEC 8) repeated end to end until --duration
// seconds (332 s is the length of the paper's car drive).
//   make_long_reference --duration=332 --out=ref332.h5
#include <gflags/gflags.h>

#include <cmath>
#include <cstdio>

#include "io/errors.h"
#include "io/imu_import.h"
#include "io/recording.h"

DEFINE_double(duration, 332.0, "length of the output [s]");
DEFINE_double(sample_time, 0.012, "ts [s]");
DEFINE_string(out, "", "output recording (.h5 or .csv)");

int main(int argc, char** argv) {
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  if (FLAGS_out.empty() || !(FLAGS_duration > 0.0)) {
    std::fprintf(stderr, "make_long_reference: --out and a positive --duration are required\n");
    return 2;
  }
  try {
    const cms::Recording one = cms::LoadBundledRecording(FLAGS_sample_time);
    const Eigen::Index n = std::lround(FLAGS_duration / FLAGS_sample_time) + 1;
    cms::Recording r;
    r.sample_time = FLAGS_sample_time;
    r.time.resize(n);
    r.specific_force.resize(n, 3);
    r.angular_velocity.resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index j = i % one.size();  // the copies join without filtering
      r.time[i] = i * FLAGS_sample_time;
      r.specific_force.row(i) = one.specific_force.row(j);
      r.angular_velocity.row(i) = one.angular_velocity.row(j);
    }
    r.string_attributes["source"] = "data/comma2k19_city_60s_imu.csv repeated";
    r.numeric_attributes["duration"] = FLAGS_duration;
    cms::WriteRecording(r, FLAGS_out);
    std::printf("wrote %s: %ld samples, %.3f s (%ld copies of %ld samples)\n", FLAGS_out.c_str(),
                static_cast<long>(n), (n - 1) * FLAGS_sample_time,
                static_cast<long>((n + one.size() - 1) / one.size()),
                static_cast<long>(one.size()));
  } catch (const cms::InputError& e) {
    std::fprintf(stderr, "make_long_reference: %s\n", e.what());
    return 2;
  }
  return 0;
}
