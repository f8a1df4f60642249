// cms_compare: tracking quality of a closed-loop run against an offline solution of the same reference.
//   cms_compare --run=RUN.h5 --offline=SOL.h5 [--config=FILE] [--measurement_shift=0.072]
// Prints a Markdown table on stdout: per channel the RMS of /y_model (both files) and of the run's
// /y_measured (raw and shifted back by the identified delay, paper Sec. VII) against each file's own
// /y_reference, and the mean stage cost (eq. 12) of both with their ratio. See
// docs/estimation_and_plant.md. It compares like with like: files of different references (another sample
// time, another recording length, other /y_reference values at the common sample times) are refused with
// exit code 2 and the reason; files of different models (SM against AM) are compared, and the output says
// so first. It states each file's sample spacing (for the offline solution its stage length T = m t_s)
// and says when the offline grid is coarser than the run's: only the optimum on the run's own grid
// (`cms_offline --stage_steps=1`) is the best achievable motion (docs/gap.md).
// Exit codes (io/cli.h): 0 compared, 2 bad input (a message naming the file or flag).
#include <gflags/gflags.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "core/config.h"
#include "core/parameters.h"
#include "io/cli.h"
#include "io/errors.h"
#include "io/h5_util.h"
#include "io/trajectory.h"
#include "online/kalman_filter.h"
#include "online/plant.h"
#include "online/stage_cost.h"

DEFINE_string(run, "", "Closed-loop run (Trajectory HDF5, sampled at t_s)");
DEFINE_string(offline, "", "Offline solution (Trajectory HDF5, sampled at the stage length T)");
DEFINE_string(config, "", "Config file for the weights of the stage cost (core keys; others are ignored)");
DEFINE_double(measurement_shift, 0.072,
              "Shift of /y_measured back in time before its second RMS [s] (paper Sec. VII: 72 ms)");

namespace cms {
namespace {

constexpr int kExitBadInput = cli::kExitBadInput;
const char* const kChannelNames[kNy] = {"f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z"};
const char* const kChannelUnits[kNy] = {"m/s^2", "m/s^2", "m/s^2", "rad/s", "rad/s", "rad/s"};
// Relative tolerance on the sample spacing of a uniformly sampled file (time stamps are sums or
// products of t_s in floating point, far below this).
constexpr double kUniformSpacingTolerance = 1e-3;
// Two rows are at the same time within this (relative to the span; time stamps are sums or products of
// t_s).
constexpr double kTimeMatchTolerance = 1e-9;
// Two references agree within rounding: both files hold the recording's float64 values as read, so
// anything beyond a few ulps is another recording.
constexpr double kReferenceTolerance = 1e-9;

// Uniform sample spacing of a trajectory with at least two rows.
double SampleSpacing(const Trajectory& t, const std::string& path) {
  const Eigen::Index n = t.time.size();
  if (n < 2) throw InputError(path + ": needs at least 2 rows, has " + std::to_string(n));
  const double dt = (t.time(n - 1) - t.time(0)) / static_cast<double>(n - 1);
  for (Eigen::Index i = 1; i < n; ++i) {
    if (std::abs(t.time(i) - t.time(i - 1) - dt) > kUniformSpacingTolerance * dt) {
      throw InputError(path + ": /time is not uniformly sampled (row " + std::to_string(i) + ")");
    }
  }
  return dt;
}

// RMS over the rows in [t_begin, t_end] of outputs(i + shift) - y_reference(i), per channel; rows whose
// shifted partner is past the end are skipped. `*rows` gets the number of rows used.
VecY Rms(const Trajectory& t, const Eigen::MatrixXd& outputs, int shift, double t_begin, double t_end,
         int* rows) {
  VecY sum = VecY::Zero();
  int count = 0;
  for (Eigen::Index i = 0; i + shift < t.time.size(); ++i) {
    if (t.time(i) < t_begin || t.time(i) > t_end) continue;
    const VecY e = (outputs.row(i + shift) - t.y_reference.row(i)).transpose();
    sum += e.cwiseAbs2();
    ++count;
  }
  *rows = count;
  if (count == 0) return VecY::Constant(std::nan(""));
  return (sum / count).cwiseSqrt();
}

std::string Format(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value);
  return buffer;
}

// The sample time a file states (attribute sample_time), or its row spacing if it states none.
double StatedSampleTime(const Trajectory& t, double spacing) {
  const auto it = t.numeric_attributes.find("sample_time");
  return it != t.numeric_attributes.end() ? it->second : spacing;
}

// Refuses (InputError) to compare trajectories of different references: the same sample time, the same
// recording length (a recording of n samples at t_s gives a run of n rows and an offline solution whose
// last stage is the last stage time at or before the run's last row: offline_end <= run_end <
// offline_end + one offline row), and the same /y_reference values at every common sample time.
// The seconds of held reference after the recording's end in an offline solution (cms_offline --end_hold).
double EndHold(const Trajectory& offline) {
  const auto it = offline.numeric_attributes.find("end_hold");
  return it != offline.numeric_attributes.end() && it->second > 0.0 ? it->second : 0.0;
}

void CheckSameReference(const Trajectory& run, const std::string& run_path, double dt_run,
                        const Trajectory& offline, const std::string& offline_path, double dt_offline) {
  const double ts_run = StatedSampleTime(run, dt_run);
  const auto offline_ts = offline.numeric_attributes.find("sample_time");
  if (std::abs(ts_run - dt_run) > kUniformSpacingTolerance * dt_run ||
      (offline_ts != offline.numeric_attributes.end() &&
       std::abs(offline_ts->second - ts_run) > kUniformSpacingTolerance * ts_run)) {
    throw InputError("different sample times: " + run_path + " is sampled every " + Format(dt_run) +
                     " s (attribute sample_time " + Format(ts_run) + " s), " + offline_path +
                     " has sample_time " +
                     (offline_ts != offline.numeric_attributes.end() ? Format(offline_ts->second) + " s"
                                                                     : std::string("(none)")) +
                     ": not runs of the same reference");
  }
  const double run_begin = run.time(0), run_end = run.time(run.time.size() - 1);
  const double offline_begin = offline.time(0), offline_end = offline.time(offline.time.size() - 1);
  const double time_tolerance = kTimeMatchTolerance * std::max(1.0, std::abs(run_end));
  // cms_offline --end_hold: the solution goes on past the recording's end by that many seconds.
  const double hold = EndHold(offline);
  if (std::abs(run_begin - offline_begin) > time_tolerance || run_end < offline_end - hold - time_tolerance ||
      run_end >= offline_end + dt_offline - time_tolerance) {
    throw InputError("different recording lengths: " + run_path + " covers [" + Format(run_begin) + ", " +
                     Format(run_end) + "] s, " + offline_path + " covers [" + Format(offline_begin) + ", " +
                     Format(offline_end) + "] s; a run of the same recording starts at the same time and ends "
                     "in the offline solution's last stage [" + Format(offline_end) + ", " +
                     Format(offline_end + dt_offline) + ") s");
  }
  // The rows of both files at the same times carry the same reference, up to rounding.
  Eigen::Index i = 0, common = 0;
  for (Eigen::Index k = 0; k < offline.time.size(); ++k) {
    while (i < run.time.size() && run.time(i) < offline.time(k) - time_tolerance) ++i;
    if (i == run.time.size()) break;
    if (std::abs(run.time(i) - offline.time(k)) > time_tolerance) continue;
    ++common;
    for (int c = 0; c < kNy; ++c) {
      const double a = run.y_reference(i, c), b = offline.y_reference(k, c);
      if (std::abs(a - b) > kReferenceTolerance * std::max(1.0, std::abs(a))) {
        throw InputError("different references: /y_reference " + std::string(kChannelNames[c]) + " at t = " +
                         Format(offline.time(k)) + " s is " + Format(a) + " in " + run_path + " but " +
                         Format(b) + " in " + offline_path + ": not runs of the same recording");
      }
    }
  }
  if (common == 0) {
    throw InputError(run_path + " and " + offline_path + " have no sample time in common");
  }
}

CmsParameters LoadCompareParameters(const std::string& path) {
  CmsParameters params = DefaultParameters();
  if (path.empty()) return params;
  ConfigFile config = ConfigFile::Load(path);
  ApplyConfig(config, &params);
  // The file may be the one the run used: take (and so validate) the estimation and plant keys too.
  // Keys of other modules (the controller's) are ignored here, so CheckAllUsed is not called.
  KalmanOptions kalman;
  ApplyKalmanConfig(config, &kalman);
  PlantOptions plant;
  ApplyPlantConfig(config, &plant);
  return params;
}

// A live log (cms_live) has rows of startup, washout and hold around the cueing; /live/reference_index
// says which reference sample each cueing row tracked (-1 elsewhere). The comparison takes the cueing
// rows, timed as their reference samples: t0 + index t_s, t0 the offline solution's first time.
Trajectory CueingRows(const Trajectory& run, const std::string& path, double t0) {
  H5::H5File file = h5::OpenForReading(path);
  if (!h5::HasDataset(file, "live/reference_index")) return run;
  const Eigen::VectorXd index = h5::ReadVector(file, "live/reference_index", run.time.size());
  const double ts = run.numeric_attributes.count("sample_time") ? run.numeric_attributes.at("sample_time")
                                                                 : run.stage_time / 4.0;
  std::vector<int> rows;
  for (int i = 0; i < index.size(); ++i) {
    if (index[i] >= 0.0 && (rows.empty() || index[i] > index[rows.back()])) rows.push_back(i);
  }
  if (rows.size() < 2) throw InputError(path + ": a live log with fewer than 2 cueing rows");
  Trajectory out = run;
  const int n = static_cast<int>(rows.size());
  out.time.resize(n);
  const auto take = [&](const Eigen::MatrixXd& m, Eigen::MatrixXd* dst) {
    if (m.rows() == 0) return;
    dst->resize(n, m.cols());
    for (int k = 0; k < n; ++k) dst->row(k) = m.row(rows[k]);
  };
  for (int k = 0; k < n; ++k) out.time[k] = t0 + index[rows[k]] * ts;
  take(run.q, &out.q);
  take(run.v, &out.v);
  take(run.u, &out.u);
  take(run.y_reference, &out.y_reference);
  take(run.y_model, &out.y_model);
  take(run.y_measured, &out.y_measured);
  if (run.timing_preparation.size() != 0) {
    out.timing_preparation.resize(n);
    out.timing_feedback.resize(n);
    for (int k = 0; k < n; ++k) {
      out.timing_preparation[k] = run.timing_preparation[rows[k]];
      out.timing_feedback[k] = run.timing_feedback[rows[k]];
    }
  }
  std::printf("live log: %d cueing rows of %d (startup, washout and hold left out)\n", n,
              static_cast<int>(run.time.size()));
  return out;
}

int Run() {
  if (FLAGS_run.empty()) throw InputError("missing --run=RUN.h5 (a closed-loop run)");
  if (FLAGS_offline.empty()) throw InputError("missing --offline=SOL.h5 (an offline solution)");
  if (!(FLAGS_measurement_shift >= 0.0)) throw InputError("--measurement_shift must be >= 0");
  const CmsParameters params = LoadCompareParameters(FLAGS_config);
  const Trajectory offline = ReadTrajectory(FLAGS_offline);
  const Trajectory run = CueingRows(ReadTrajectory(FLAGS_run), FLAGS_run, offline.time(0));
  const double dt_run = SampleSpacing(run, FLAGS_run);
  const double dt_offline = SampleSpacing(offline, FLAGS_offline);

  CheckSameReference(run, FLAGS_run, dt_run, offline, FLAGS_offline, dt_offline);
  const double run_begin = run.time(0), run_end = run.time(run.time.size() - 1);
  const double offline_begin = offline.time(0), offline_end = offline.time(offline.time.size() - 1);
  const double tolerance = 1e-9 * std::max(1.0, std::abs(run_end));
  const double t_begin = std::max(run_begin, offline_begin) - tolerance;
  const double t_end = std::min(run_end, offline_end) + tolerance;

  const bool has_measured = run.y_measured.rows() != 0;
  const int shift = static_cast<int>(std::lround(FLAGS_measurement_shift / dt_run));
  int rows_run = 0, rows_offline = 0, rows_measured = 0, rows_shifted = 0;
  const VecY rms_run = Rms(run, run.y_model, 0, t_begin, t_end, &rows_run);
  const VecY rms_offline = Rms(offline, offline.y_model, 0, t_begin, t_end, &rows_offline);
  VecY rms_measured = VecY::Zero(), rms_shifted = VecY::Zero();
  if (has_measured) {
    rms_measured = Rms(run, run.y_measured, 0, t_begin, t_end, &rows_measured);
    rms_shifted = Rms(run, run.y_measured, shift, t_begin, t_end, &rows_shifted);
  }
  const VecX x_reference = params.x_neutral();
  const double cost_run = MeanStageCost(params, run, x_reference, OutputSource::kModel, t_begin, t_end);
  const double cost_offline =
      MeanStageCost(params, offline, x_reference, OutputSource::kModel, t_begin, t_end);

  std::cout << "# cms_compare\n\n"
            << "- run: `" << FLAGS_run << "` (model " << run.model << ", " << run.time.size()
            << " rows every " << Format(dt_run) << " s)\n"
            << "- offline: `" << FLAGS_offline << "` (model " << offline.model << ", " << offline.time.size()
            << " rows every " << Format(dt_offline) << " s: stages of T = " << Format(dt_offline / dt_run)
            << " t_s)\n"
            << "- time window: [" << Format(std::max(run_begin, offline_begin)) << ", "
            << Format(std::min(run_end, offline_end)) << "] s (" << rows_run << " run rows, " << rows_offline
            << " offline stages)\n"
            << "- each trajectory is compared against its own /y_reference at its own sample times "
               "(the run at t_s, the offline solution at its stage times)\n";
  if (dt_offline > dt_run * (1.0 + kUniformSpacingTolerance)) {
    // The offline optimum on a coarser grid than the run's is not the best achievable motion at the run's
    // sample times: constant accelerations over T cannot follow what the samples in between carry
    // (docs/gap.md).
    std::cout << "- the offline solution's stages are " << Format(dt_offline / dt_run)
              << " samples long: it is the optimum on that grid, not the best achievable motion at t_s "
                 "(that is `cms_offline --stage_steps=1`)\n";
  }
  if (EndHold(offline) > 0.0) {
    std::cout << "- the offline solution's reference holds its last sample for " << Format(EndHold(offline))
              << " s after the recording's end (`cms_offline --end_hold`): compared over the run's samples only\n";
  }
  if (run.model != offline.model) {
    std::cout << "- **the models differ**: the run's controller used " << run.model
              << ", the offline solution " << offline.model
              << "; the y_model columns are outputs of different models (compare SM with SM, AM with AM)\n";
    std::cerr << "cms_compare: note: the models differ (run " << run.model << ", offline " << offline.model
              << ")\n";
  }
  if (has_measured) {
    std::cout << "- y_measured shifted: measurement at t + " << shift << " samples ("
              << Format(shift * dt_run) << " s) against the reference at t\n";
  }
  std::cout << "\n## RMS tracking error\n\n| channel | unit | run y_model | offline y_model |";
  if (has_measured) std::cout << " run y_measured | run y_measured shifted |";
  std::cout << "\n|---|---|---|---|" << (has_measured ? "---|---|" : "") << "\n";
  for (int c = 0; c < kNy; ++c) {
    std::cout << "| " << kChannelNames[c] << " | " << kChannelUnits[c] << " | " << Format(rms_run(c)) << " | "
              << Format(rms_offline(c)) << " |";
    if (has_measured) std::cout << " " << Format(rms_measured(c)) << " | " << Format(rms_shifted(c)) << " |";
    std::cout << "\n";
  }
  std::cout << "\n## Mean stage cost (eq. 12 with y_model, state reference x_neut; time average, no "
               "terminal cost)\n\n"
            << "| | run | offline | run / offline |\n|---|---|---|---|\n"
            << "| mean stage cost | " << Format(cost_run) << " | " << Format(cost_offline) << " | "
            << Format(cost_run / cost_offline) << " |\n";
  // At its stage times alone an offline plan looks better than the motion it makes (the reference moves
  // inside a stage): compare also the plan sampled at the run's t_s against the run's reference.
  const double dt_plan = offline.stage_time;
  const int m = static_cast<int>(std::lround(dt_plan / dt_run));
  // Past the run's end a held offline reference is the run's last row held.
  const Eigen::Index plan_rows = (offline.time.size() - 1) * m + 1;
  Eigen::MatrixXd y_reference = run.y_reference;
  if (EndHold(offline) > 0.0 && y_reference.rows() > 0 && y_reference.rows() < plan_rows) {
    const Eigen::Index n = y_reference.rows();
    y_reference.conservativeResize(plan_rows, Eigen::NoChange);
    for (Eigen::Index i = n; i < plan_rows; ++i) y_reference.row(i) = run.y_reference.row(n - 1);
  }
  if (m >= 1 && std::abs(m * dt_run - dt_plan) < 1e-9 && std::abs(run_begin - offline_begin) < 1e-9 &&
      y_reference.rows() >= plan_rows) {
    CmsParameters at_run = params;
    at_run.sample_time = dt_run;
    const Trajectory plan = SamplePlanAtSampleTime(at_run, offline, y_reference);
    const double cost_plan =
        MeanStageCost(params, plan, x_reference, OutputSource::kModel, t_begin, t_end);
    std::cout << "| mean stage cost, offline plan sampled at the run's " << Format(dt_run) << " s | "
              << Format(cost_run) << " | " << Format(cost_plan) << " | " << Format(cost_run / cost_plan)
              << " |\n";
  }
  return 0;
}

}  // namespace
}  // namespace cms

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "compares a closed-loop run with an offline solution.\n"
      "  cms_compare --run=run.h5 --offline=offline.h5 [--config=cms.cfg]\n"
      "See docs/estimation_and_plant.md.");
  if (!cms::cli::ParseFlags("cms_compare", &argc, &argv)) return cms::cli::kExitBadInput;
  try {
    return cms::Run();
  } catch (const cms::InputError& e) {
    std::cerr << "cms_compare: error: " << e.what() << "\n";
    return cms::kExitBadInput;
  } catch (const cms::ConfigError& e) {
    std::cerr << "cms_compare: error: " << e.what() << "\n";
    return cms::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "cms_compare: internal error: " << e.what() << "\n";
    return cms::cli::kExitFailed;
  }
}
