// The QP warm start of the RTI controller compared on a recording (docs/online.md, "QP warm start"): the
// closed loop (SM on the ideal plant, AM on the vibrating plant) with each RtiOptions::qp.warm_start,
// printing the mean QP iterations, the feedback phase's median and p99, and the mean stage cost.
//   cms_warm_start_study [--reference=REC.h5] [--models=sm,am]
// Exit codes (io/cli.h): 0 printed, 2 bad input. A progress line on stderr (--progress=false: none).
#include <gflags/gflags.h>

#include <cstdio>
#include <string>

#include "io/cli.h"
#include "io/errors.h"
#include "io/imu_import.h"
#include "io/recording.h"
#include "online/closed_loop.h"

DEFINE_string(reference, "", "recording (default: the bundled 60 s city drive)");
DEFINE_string(models, "sm,am", "which controller models: sm, am or sm,am");

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "the RTI controller's QP warm start compared on a recording\n"
      "  cms_warm_start_study [--reference=REC.h5] [--models=sm,am]");
  if (!cms::cli::ParseFlags("cms_warm_start_study", &argc, &argv)) return cms::cli::kExitBadInput;
  if (FLAGS_models != "sm" && FLAGS_models != "am" && FLAGS_models != "sm,am" && FLAGS_models != "am,sm") {
    std::fprintf(stderr, "cms_warm_start_study: --models=%s: expected sm, am or sm,am\n", FLAGS_models.c_str());
    return cms::cli::kExitBadInput;
  }
  cms::cli::Progress progress("cms_warm_start_study");
  try {
    const cms::CmsParameters p = cms::DefaultParameters();
    const cms::Recording r =
        FLAGS_reference.empty() ? cms::LoadBundledRecording(p.sample_time) : cms::ReadRecording(FLAGS_reference);
    std::printf("| model | warm start | mean QP iterations | feedback median | feedback p99 | mean stage cost |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (const bool am : {false, true}) {
      if (FLAGS_models.find(am ? "am" : "sm") == std::string::npos) continue;
      for (const auto ws : {cms::qp::WarmStart::kCold, cms::qp::WarmStart::kPrimal, cms::qp::WarmStart::kPrimalDual}) {
        cms::ClosedLoopOptions o;
        o.model = am ? cms::ControllerModel::kAm : cms::ControllerModel::kSm;
        o.plant.kind = am ? cms::PlantKind::kVibration : cms::PlantKind::kIdeal;
        o.rti.qp.warm_start = ws;
        if (progress.enabled()) {
          o.progress = [&](int step, int total) {
            if (progress.Due(step == total)) {
              progress.Print("%s %s: step %d/%d, %.0f s", am ? "AM" : "SM", cms::qp::ToString(ws), step, total,
                             progress.Elapsed());
            }
          };
        }
        cms::ClosedLoopSummary s;
        cms::Trajectory t = cms::RunClosedLoop(p, r, o, &s);
        const cms::TimingStats f = cms::ComputeTimingStats(s.feedback_time_s);
        std::printf("| %s | %s | %.2f | %.3f ms | %.3f ms | %.6g |\n", am ? "AM" : "SM", cms::qp::ToString(ws),
                    t.numeric_attributes["mean_qp_iterations"], 1e3 * f.median, 1e3 * f.p99, t.objective);
      }
    }
  } catch (const cms::InputError& e) {
    std::fprintf(stderr, "cms_warm_start_study: %s\n", e.what());
    return cms::cli::kExitBadInput;
  }
  return cms::cli::kExitOk;
}
