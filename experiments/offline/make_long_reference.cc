// Builds a long reference for experiments/bench_offline.sh: the bundled 60 s real recording
// (data/comma2k19_city_60s_imu.csv, imported as docs/formats.md says) repeated until --duration
// seconds (332 s is the length of the paper's car drive). The copies are joined by a --crossfade (default 1 s) so the
// reference has no step at the seams; --crossfade=0 gives the butt joints of the first benchmark
// (experiments/offline/long_reference.h, docs/offline.md).
//   make_long_reference --duration=332 --out=ref332.h5 [--crossfade=1]
// Exit codes (io/cli.h): 0 written, 2 bad input.
#include <gflags/gflags.h>

#include <cstdio>
#include <stdexcept>

#include "experiments/offline/long_reference.h"
#include "io/cli.h"
#include "io/errors.h"
#include "io/imu_import.h"
#include "io/recording.h"

DEFINE_double(duration, 332.0, "length of the output [s]");
DEFINE_double(sample_time, 0.012, "ts [s]");
DEFINE_double(crossfade, 1.0,
              "join the copies over this many seconds: the tail of one copy fades into the head of "
              "the next (raised cosine), so the reference stays continuous; 0: butt joints (a "
              "3.86 m/s^2 step in f_x at every seam)");
DEFINE_string(out, "", "output recording (.h5 or .csv)");

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "the bundled recording repeated to a given length\n"
      "  make_long_reference --duration=332 --out=ref332.h5 [--crossfade=1]");
  if (!cms::cli::ParseFlags("make_long_reference", &argc, &argv)) return cms::cli::kExitBadInput;
  if (FLAGS_out.empty()) {
    std::fprintf(stderr, "make_long_reference: --out=FILE.h5 is required\n");
    return cms::cli::kExitBadInput;
  }
  if (!(FLAGS_duration > 0.0) || !(FLAGS_sample_time > 0.0) || !(FLAGS_crossfade >= 0.0)) {
    std::fprintf(stderr, "make_long_reference: --duration and --sample_time must be > 0, --crossfade >= 0\n");
    return cms::cli::kExitBadInput;
  }
  try {
    const cms::Recording one = cms::LoadBundledRecording(FLAGS_sample_time);
    cms::Recording r = cms::RepeatRecording(one, FLAGS_duration, FLAGS_crossfade);
    r.string_attributes["source"] = "data/comma2k19_city_60s_imu.csv repeated";
    cms::WriteRecording(r, FLAGS_out);
    std::printf("wrote %s: %ld samples, %.3f s (copies of %ld samples, crossfade %.3f s)\n",
                FLAGS_out.c_str(), static_cast<long>(r.size()), (r.size() - 1) * FLAGS_sample_time,
                static_cast<long>(one.size()), r.numeric_attributes["crossfade"]);
  } catch (const cms::InputError& e) {
    std::fprintf(stderr, "make_long_reference: %s\n", e.what());
    return cms::cli::kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "make_long_reference: %s\n", e.what());
    return cms::cli::kExitBadInput;
  }
  return cms::cli::kExitOk;
}
