// cms_online: closed-loop simulation of the RTI controller on a recording (SPEC 7, 9).
//   cms_online --reference=REC.h5 --out=RUN.h5 [--model=sm|am] [--plant=ideal|vibration]
//              [--warm_start=SOL.h5 [--track_warm_start]] [--config=FILE]
// Without --reference, the bundled real recording (data/comma2k19_city_60s_imu.csv) is used.
// Exit codes: 0 done, 1 a limit was exceeded (never expected), 2 bad input.
#include <gflags/gflags.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include "core/config.h"
#include "io/data_paths.h"
#include "io/errors.h"
#include "io/imu_import.h"
#include "online/closed_loop.h"

DEFINE_string(reference, "", "reference Recording (.h5 or .csv); default: the bundled real recording");
DEFINE_string(out, "", "output Trajectory file (.h5)");
DEFINE_string(model, "sm", "controller model: sm (plain) or am (with the vibration model)");
DEFINE_string(plant, "ideal", "simulated plant: ideal or vibration");
DEFINE_string(warm_start, "", "offline solution (cms_offline) of the same recording to start from");
DEFINE_bool(track_warm_start, false, "track the warm start's states instead of x_neutral");
DEFINE_string(config, "", "parameter file (core keys, kalman.*, plant.*)");
DEFINE_bool(progress, true, "print progress to stderr, at most once a second");

namespace {

constexpr double kViolationTolerance = 1e-9;

int Fail(const std::string& message) {
  std::fprintf(stderr, "cms_online: %s\n", message.c_str());
  return 2;
}

double Rms(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, int column, int shift = 0) {
  double sum = 0.0;
  int count = 0;
  for (int i = 0; i + shift < a.rows(); ++i) {
    const double d = a(i + shift, column) - b(i, column);
    sum += d * d;
    ++count;
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "cms_online --reference=REC.h5 --out=RUN.h5 [--model=sm|am] [--plant=ideal|vibration] "
      "[--warm_start=SOL.h5] [--config=FILE]");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  if (argc > 1) return Fail(std::string("unexpected argument '") + argv[1] + "'");
  if (FLAGS_out.empty()) return Fail("--out=RUN.h5 is required");

  cms::CmsParameters params = cms::DefaultParameters();
  cms::ClosedLoopOptions options;
  cms::Recording reference;
  cms::Trajectory warm_start;
  try {
    if (!FLAGS_config.empty()) {
      cms::ConfigFile config = cms::ConfigFile::Load(FLAGS_config);
      cms::ApplyConfig(config, &params);
      cms::ApplyKalmanConfig(config, &options.kalman);
      cms::ApplyPlantConfig(config, &options.plant);
      config.CheckAllUsed();
    }
    options.model = cms::ParseControllerModel(FLAGS_model);
    options.plant.kind = cms::ParsePlantKind(FLAGS_plant);
    reference = FLAGS_reference.empty() ? cms::LoadBundledRecording(params.sample_time)
                                        : cms::ReadRecording(FLAGS_reference);
    if (!FLAGS_warm_start.empty()) {
      warm_start = cms::ReadTrajectory(FLAGS_warm_start);
      if (warm_start.model != cms::ToString(options.model) && options.model == cms::ControllerModel::kSm) {
        std::fprintf(stderr, "cms_online: note: warm start %s is an %s solution, the controller is SM\n",
                     FLAGS_warm_start.c_str(), warm_start.model.c_str());
      }
      options.warm_start = &warm_start;
      options.track_warm_start_states = FLAGS_track_warm_start;
    } else if (FLAGS_track_warm_start) {
      return Fail("--track_warm_start needs --warm_start");
    }
  } catch (const cms::ConfigError& e) {
    return Fail(e.what());
  } catch (const cms::InputError& e) {
    return Fail(e.what());
  }

  auto last_print = std::chrono::steady_clock::now();
  const auto start = last_print;
  if (FLAGS_progress) {
    options.progress = [&](int step, int total) {
      const auto now = std::chrono::steady_clock::now();
      if (step != total && now - last_print < std::chrono::seconds(1)) return;
      last_print = now;
      std::fprintf(stderr, "cms_online: step %d/%d (%.0f%%), %.1f s\n", step, total,
                   100.0 * step / total, std::chrono::duration<double>(now - start).count());
    };
  }
  cms::Trajectory run;
  cms::ClosedLoopSummary summary;
  try {
    run = cms::RunClosedLoop(params, reference, options, &summary);
    cms::WriteTrajectory(run, FLAGS_out);
  } catch (const cms::InputError& e) {
    return Fail(e.what());
  }

  const char* names[6] = {"f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z"};
  const int shift = static_cast<int>(std::lround(0.072 / params.sample_time));
  std::printf("| channel | RMS model | RMS measured | RMS measured, shifted 72 ms |\n");
  std::printf("|---|---|---|---|\n");
  for (int c = 0; c < 6; ++c) {
    std::printf("| %s | %.4g | %.4g | %.4g |\n", names[c], Rms(run.y_model, run.y_reference, c),
                Rms(run.y_measured, run.y_reference, c), Rms(run.y_measured, run.y_reference, c, shift));
  }
  const cms::TimingStats prep = cms::ComputeTimingStats(summary.preparation_time_s);
  const cms::TimingStats feed = cms::ComputeTimingStats(summary.feedback_time_s);
  std::printf("\nmodel %s, plant %s, %ld steps in %.2f s; %s\n", run.model.c_str(), FLAGS_plant.c_str(),
              summary.rti.steps, summary.wall_time_s, summary.rti.BriefReport().c_str());
  std::printf("preparation ms: median %.3f p99 %.3f max %.3f; feedback ms: median %.3f p99 %.3f max %.3f\n",
              1e3 * prep.median, 1e3 * prep.p99, 1e3 * prep.max, 1e3 * feed.median, 1e3 * feed.p99,
              1e3 * feed.max);
  std::printf("mean stage cost %.6g; max limit violation %.3g; wrote %s\n", run.objective,
              summary.max_limit_violation, FLAGS_out.c_str());
  if (summary.max_limit_violation > kViolationTolerance) {
    std::fprintf(stderr, "cms_online: an axis limit was exceeded by %.3g\n", summary.max_limit_violation);
    return 1;
  }
  return 0;
}
