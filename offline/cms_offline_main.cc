// cms_offline: the best achievable cueing for a whole recording. Solves the optimal
// control problem of paper eq. (11)-(13) over every stage of the reference with Ipopt and writes
// the optimal trajectory as a Trajectory file (docs/formats.md) at the stage times.
//
//   cms_offline --reference=REC.h5 --out=SOL.h5 [--model=sm|am] [--stage_steps=4] [--config=FILE]
//               [--warm_start=SOL.h5] [--hessian=hybrid|gauss-newton|exact|lbfgs] [--tol=1e-6]
//               [--max_iter=1000] [--max_wall_time=0] [--end_hold=0] [--online_start]
//               [--progress=false]
// --end_hold=S solves the reference followed by S seconds of its last sample held: what a controller
// that holds the last sample assumes follows, so that the optimum does not profit from knowing that the
// signal ends (docs/gap.md, "The recording's end").
// --online_start solves a second time, started from the online controller's closed-loop run over the
// same reference, and keeps the solution with the lower objective of eq. (11): the problem has local
// optima (the wrist's ways of turning), and the online run sometimes finds the better one
// (offline/online_start.h, docs/offline.md "A second start").
//
// Progress (iteration, objective, infeasibility, elapsed time) goes to stderr at most once a
// second (--progress=false, or --quiet, silences it); the summary table to stdout. Exit codes
// (io/cli.h): 0 solved, 1 not converged (the file is still written and its status attribute says
// why), 2 bad input (the message names the file or flag).
#include <gflags/gflags.h>
#include <malloc.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>

#include "core/config.h"
#include "io/cli.h"
#include "io/errors.h"
#include "io/recording.h"
#include "io/trajectory.h"
#include "offline/offline_trajectory.h"
#include "offline/offline_solver.h"
#include "offline/online_start.h"
#include "offline/solution_file.h"

DEFINE_string(reference, "",
              "reference recording (.h5 or .csv, docs/formats.md), sampled at a multiple of ts");
DEFINE_string(out, "", "output Trajectory file (.h5)");
DEFINE_string(model, "sm", "sm (plain model) or am (augmented with the vibration model, Sec. VI)");
DEFINE_int32(stage_steps, 4,
             "m, stage length T = m ts (default: the config's stage_steps, else 4)");
DEFINE_string(config, "", "parameter file overriding the defaults (core/config.h keys)");
DEFINE_string(warm_start, "",
              "an earlier solution file of the same model and length to start from");
DEFINE_string(hessian, "hybrid",
              "hybrid (Gauss-Newton, exact once Gauss-Newton stalls at mu <= 1e-9), gauss-newton, "
              "exact, or lbfgs");
DEFINE_double(tol, 1e-6, "Ipopt convergence tolerance");
DEFINE_int32(max_iter, 1000, "Ipopt iteration limit");
DEFINE_double(max_wall_time, 0.0, "stop after this many seconds (0: no limit)");
DEFINE_int32(print_level, 0, "Ipopt's own output level (0: none)");
DEFINE_bool(quiet, false, "no progress lines (the same as --progress=false)");
DEFINE_int32(hybrid_stall_iterations, 3,
             "with --hessian=hybrid: switch to the exact Hessian once Gauss-Newton has not halved the dual "
             "infeasibility in this many iterations at mu <= 1e-9 (0: as soon as mu <= 1e-9)");
DEFINE_double(end_hold, 0.0,
              "seconds of the reference's last sample held after its end (the solution covers them too; "
              "cms_compare compares over the run's samples; docs/gap.md, \"The recording's end\")");
DEFINE_bool(online_start, false,
            "also solve from the online controller's run over the reference (preset default; SM on the ideal "
            "plant, AM on the vibrating one) and keep the lower objective of eq. (11): about twice the time "
            "(docs/offline.md, \"A second start\")");
DEFINE_string(ipopt, "", "extra Ipopt options, 'name=value[,name=value...]' (for experiments)");

namespace {

constexpr int kExitSolved = cms::cli::kExitOk;
constexpr int kExitNotConverged = cms::cli::kExitFailed;
constexpr int kExitBadInput = cms::cli::kExitBadInput;

[[noreturn]] void BadInput(const std::string& message) {
  std::fprintf(stderr, "cms_offline: %s\n", message.c_str());
  std::exit(kExitBadInput);
}

}  // namespace

int main(int argc, char** argv) {
  // MUMPS allocates its factor workspace (tens of MB) at every factorization; glibc serves such
  // blocks by fresh mmaps, and faulting the pages in again cost ~30 % of the solve. Keep them in
  // the heap instead (the peak memory is the same).
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
  gflags::SetUsageMessage(
      "the optimal motion of the CMS for a whole recording (paper eq. 11-13, Ipopt)\n"
      "  cms_offline --reference=REC.h5 --out=SOL.h5 [--model=sm|am] [--stage_steps=4] ...");
  if (!cms::cli::ParseFlags("cms_offline", &argc, &argv)) return kExitBadInput;
  if (FLAGS_reference.empty()) BadInput("--reference=REC.h5 is required");
  if (FLAGS_out.empty()) BadInput("--out=SOL.h5 is required");

  cms::OfflineOptions options;
  if (!cms::ParseOfflineModel(FLAGS_model, &options.model)) {
    BadInput("--model=" + FLAGS_model + ": expected sm or am");
  }
  if (!cms::ParseOfflineHessian(FLAGS_hessian, &options.hessian)) {
    BadInput("--hessian=" + FLAGS_hessian + ": expected gauss-newton, exact, lbfgs or hybrid");
  }
  options.tol = FLAGS_tol;
  options.max_iter = FLAGS_max_iter;
  options.max_wall_time = FLAGS_max_wall_time;
  options.print_level = FLAGS_print_level;
  options.hybrid_stall_iterations = FLAGS_hybrid_stall_iterations;
  std::stringstream extra(FLAGS_ipopt);
  std::string item;
  while (std::getline(extra, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      BadInput("--ipopt: expected name=value, got '" + item + "'");
    options.ipopt_options.emplace_back(item.substr(0, eq), item.substr(eq + 1));
  }
  std::string why;
  if (!options.Validate(&why)) {
    BadInput(why + " (--tol, --max_iter, --max_wall_time, --hybrid_stall_iterations)");
  }

  cms::CmsParameters params;
  try {
    params = cms::LoadParameters(FLAGS_config);
  } catch (const cms::ConfigError& e) {
    BadInput(std::string("--config: ") + e.what());
  }
  if (!gflags::GetCommandLineFlagInfoOrDie("stage_steps").is_default || FLAGS_config.empty()) {
    if (FLAGS_stage_steps < 1) BadInput("--stage_steps must be >= 1");
    params.stage_steps = FLAGS_stage_steps;
  }
  options.stage_steps = params.stage_steps;

  cms::Recording recording;
  try {
    recording = cms::ReadRecording(FLAGS_reference);
    if (!(FLAGS_end_hold >= 0.0 && FLAGS_end_hold <= 3600.0)) BadInput("--end_hold must be in [0, 3600] s");
    if (FLAGS_end_hold > 0.0) recording = cms::HoldLastSample(recording, FLAGS_end_hold);
    cms::StageReference(params, recording, options.stage_steps);
  } catch (const cms::InputError& e) {
    const std::string message = e.what();
    // io's messages already start with the path; ours do not.
    BadInput(message.rfind(FLAGS_reference, 0) == 0 ? message : FLAGS_reference + ": " + message);
  }

  // The closed loop runs at t_s: the online start needs the reference sampled there.
  if (FLAGS_online_start && std::abs(recording.sample_time - params.sample_time) > 1e-9) {
    BadInput(FLAGS_reference + ": --online_start needs the reference sampled at t_s = " +
             std::to_string(params.sample_time) + " s, not " + std::to_string(recording.sample_time) + " s");
  }

  cms::OfflineSolution warm;
  if (!FLAGS_warm_start.empty()) {
    try {
      warm = cms::ReadOfflineSolution(FLAGS_warm_start);
    } catch (const cms::InputError& e) {
      BadInput(std::string("--warm_start: ") + e.what());
    }
  }

  // SolveOffline reports at most once per options.progress_interval (1 s), and the last iterate.
  const cms::cli::Progress progress("cms_offline", cms::cli::ProgressEnabled() && !FLAGS_quiet, 0.0);
  if (progress.enabled()) {
    options.progress = [&progress](const cms::OfflineProgress& p) {
      progress.Print("iter %4d  objective %.6e  inf_pr %.2e  inf_du %.2e  mu %.1e  %.1f s", p.iteration,
                     p.objective, p.primal_infeasibility, p.dual_infeasibility, p.barrier_parameter,
                     p.elapsed);
    };
  }
  cms::OfflineSolution solution;
  cms::TwoStartsReport starts;
  const cms::OfflineSolution* first_start = FLAGS_warm_start.empty() ? nullptr : &warm;
  try {
    solution = FLAGS_online_start
                   ? cms::SolveOfflineFromTwoStarts(params, recording, options, first_start, &starts)
                   : cms::SolveOffline(params, recording, options, first_start);
  } catch (const cms::InputError& e) {
    // The reference and the options were checked above: what is left is the warm start.
    BadInput((FLAGS_warm_start.empty() ? std::string() : FLAGS_warm_start + ": ") + e.what());
  }

  try {
    cms::Trajectory out = cms::ToTrajectory(solution);
    out.string_attributes["hessian"] = cms::ToString(options.hessian);
    out.string_attributes["reference"] = FLAGS_reference;
    // The seconds of held reference after the recording's end (0: none).
    out.numeric_attributes["end_hold"] = recording.numeric_attributes.count("end_hold")
                                             ? recording.numeric_attributes.at("end_hold")
                                             : 0.0;
    if (FLAGS_online_start) {
      // Which start the solution comes from, and both objectives (docs/formats.md).
      out.string_attributes["start"] = starts.online_start_taken ? "online" : "first";
      out.numeric_attributes["objective_first_start"] = starts.first.objective;
      out.numeric_attributes["objective_online_start"] = starts.online.objective;
      out.string_attributes["status_first_start"] = cms::ToString(starts.first.status);
      out.string_attributes["status_online_start"] = cms::ToString(starts.online.status);
      out.numeric_attributes["wall_time_first_start"] = starts.first.wall_time;
      out.numeric_attributes["wall_time_online_run"] = starts.online_run_wall_time;
      out.numeric_attributes["wall_time_online_start"] = starts.online.wall_time;
    }
    cms::WriteTrajectory(out, FLAGS_out);
  } catch (const cms::InputError& e) {
    BadInput(std::string("--out: ") + e.what());
  }
  std::cout << "model " << cms::ToString(solution.model) << ", T = " << solution.stage_time
            << " s, hessian " << cms::ToString(options.hessian) << ", reference " << FLAGS_reference
            << "\n"
            << solution.summary.FullReport();
  if (FLAGS_online_start) {
    std::cout << "starts: " << (FLAGS_warm_start.empty() ? "at rest" : FLAGS_warm_start) << " "
              << cms::ToString(starts.first.status) << ", objective " << starts.first.objective << " ("
              << starts.first.wall_time << " s); online run (" << starts.online_run_wall_time << " s) "
              << cms::ToString(starts.online.status) << ", objective " << starts.online.objective << " ("
              << starts.online.wall_time << " s); kept: "
              << (starts.online_start_taken ? "online" : "first") << "\n";
  }
  std::cout << "written " << FLAGS_out << "\n";
  return cms::Converged(solution.summary.status) ? kExitSolved : kExitNotConverged;
}
