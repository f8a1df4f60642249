// cms_online: closed-loop simulation of the RTI controller on a recording (docs/formats.md).
//   cms_online --reference=REC.h5 --out=RUN.h5 [--model=sm|am] [--plant=ideal|vibration]
//              [--warm_start=SOL.h5 [--track_warm_start]] [--config=FILE]
//              [--fault=KIND@TIME[:COUNT]]... [--qp_dump_dir=DIR] [--plant_config=FILE]
// Without --reference, the bundled real recording (data/comma2k19_city_60s_imu.csv) is used.
// Exit codes (io/cli.h): 0 the run ended normally, 1 it ended in a fault stop or a washout (the file is
// still written) or a limit was exceeded (never expected), 2 bad input. A progress line each second on
// stderr unless --progress=false.
#include <gflags/gflags.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "core/config.h"
#include "io/cli.h"
#include "io/data_paths.h"
#include "io/errors.h"
#include "io/imu_import.h"
#include "online/closed_loop.h"
#include "online/presets.h"

DEFINE_string(reference, "", "reference Recording (.h5 or .csv); default: the bundled real recording");
DEFINE_string(out, "", "output Trajectory file (.h5)");
DEFINE_string(model, "sm", "controller model: sm (plain) or am (with the vibration model)");
DEFINE_string(plant, "ideal", "simulated plant: ideal or vibration");
DEFINE_string(warm_start, "", "offline solution (cms_offline) of the same recording to start from");
DEFINE_bool(track_warm_start, false, "track the warm start's states instead of x_neutral");
DEFINE_string(preset, "default", "controller setup before --config: default, two_plans, one_plan48, one_plan or paper (docs/online.md, \"Presets\")");
DEFINE_string(config, "", "parameter file (core keys, kalman.*, plant.*, guard.*, supervisor.*, cycle.*, rti.*, qp_dump.*)");
DEFINE_string(fault, "",
              "inject a fault, KIND@TIME[:COUNT] (repeatable, or comma-separated): KIND one of "
              "nan_measurement, measurement_jump, qp_failure, stale_reference, non_finite_solution; "
              "TIME in s; COUNT consecutive samples (default 1)");
DEFINE_string(plant_config, "",
              "the simulated plant's own model (core keys only, e.g. vibration_x..z, "
              "angular_velocity_delay from cms_identify); the controller keeps --config's model");
DEFINE_string(qp_dump_dir, "", "directory for failed QPs (HDF5, replayable; at most one a second)");

namespace {

constexpr double kViolationTolerance = 1e-9;

int Fail(const std::string& message) {
  std::fprintf(stderr, "cms_online: %s\n", message.c_str());
  return cms::cli::kExitBadInput;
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

// gflags keeps only the last value of a repeated flag: collect every --fault first.
std::vector<std::string> CollectFaults(int argc, char** argv) {
  std::vector<std::string> values;
  const auto add = [&](const std::string& list) {
    size_t start = 0;
    while (start <= list.size()) {
      const size_t comma = list.find(',', start);
      const std::string item = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      if (!item.empty()) values.push_back(item);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    for (const std::string prefix : {"--fault=", "-fault="}) {
      if (a.rfind(prefix, 0) == 0) add(a.substr(prefix.size()));
    }
    if ((a == "--fault" || a == "-fault") && i + 1 < argc) add(argv[i + 1]);
  }
  return values;
}

int main(int argc, char** argv) {
  const std::vector<std::string> fault_texts = CollectFaults(argc, argv);
  gflags::SetUsageMessage(
      "cms_online --reference=REC.h5 --out=RUN.h5 [--model=sm|am] [--plant=ideal|vibration] "
      "[--warm_start=SOL.h5] [--config=FILE] [--plant_config=FILE]");
  if (!cms::cli::ParseFlags("cms_online", &argc, &argv)) return cms::cli::kExitBadInput;
  if (FLAGS_out.empty()) return Fail("--out=RUN.h5 is required");

  cms::CmsParameters params = cms::DefaultParameters();
  cms::CmsParameters plant_params;
  cms::ClosedLoopOptions options;
  cms::Recording reference;
  cms::Trajectory warm_start;
  try {
    cms::ApplyPreset(FLAGS_preset, &params, &options);
    if (!FLAGS_config.empty()) {
      cms::ConfigFile config = cms::ConfigFile::Load(FLAGS_config);
      cms::ApplyConfig(config, &params);
      cms::ApplyPlantConfig(config, &options.plant);
      // Guard, supervisor, braking and kalman.* keys; the run's own RTI and filter options start it.
      options.cycle.rti = options.rti;
      options.cycle.kalman = options.kalman;
      cms::ApplyControlCycleConfig(config, &options.cycle);
      options.rti = options.cycle.rti;
      options.kalman = options.cycle.kalman;
      config.CheckAllUsed();
    }
    if (!FLAGS_plant_config.empty()) {
      // A copy of the controller's parameters with the plant file's core keys; any other key (plant.*,
      // rti.*, ...) is an error naming it.
      plant_params = params;
      cms::ConfigFile plant_config = cms::ConfigFile::Load(FLAGS_plant_config);
      cms::ApplyConfig(plant_config, &plant_params);
      plant_config.CheckAllUsed();
      options.plant_params = &plant_params;
    }
    for (const std::string& text : fault_texts) {
      options.faults.push_back(cms::ParseFaultInjection(text, params.sample_time));
    }
    options.cycle.qp_dump_directory = FLAGS_qp_dump_dir;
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

  cms::cli::Progress progress("cms_online");
  if (progress.enabled()) {
    options.progress = [&](int step, int total) {
      if (!progress.Due(step == total)) return;
      progress.Print("step %d/%d (%.0f%%), %.1f s", step, total, 100.0 * step / total, progress.Elapsed());
    };
  }
  cms::Trajectory run;
  cms::ClosedLoopSummary summary;
  cms::SupervisorTrace trace;
  try {
    run = cms::RunClosedLoop(params, reference, options, &summary, &trace);
    cms::WriteRunWithSupervisor(run, trace, params.sample_time, FLAGS_out);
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
  std::printf("supervisor: %s; %ld measurements replaced by the prediction, %ld QP results refused\n",
              cms::ToString(summary.final_state), summary.measurements_replaced, summary.qp_failures);
  for (const cms::SupervisorTransition& t : summary.transitions) {
    std::printf("  t = %.3f s: %s -> %s (%s)\n", t.time, cms::ToString(t.from), cms::ToString(t.to),
                cms::ToString(t.reason));
  }
  for (const std::string& dump : summary.qp_dumps) std::printf("failed QP written to %s\n", dump.c_str());
  int status = cms::cli::kExitOk;
  if (summary.max_limit_violation > kViolationTolerance) {
    std::fprintf(stderr, "cms_online: an axis limit was exceeded by %.3g\n", summary.max_limit_violation);
    status = cms::cli::kExitFailed;
  }
  if (summary.final_state != cms::SupervisorState::kCueing) {
    std::fprintf(stderr, "cms_online: the run ended in %s: %s\n", cms::ToString(summary.final_state),
                 run.status.c_str());
    status = cms::cli::kExitFailed;
  }
  return status;
}
