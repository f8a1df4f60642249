// The gap between the online controller and the best achievable motion (docs/gap.md): for each
// controller setup (a variant: a preset and config keys over it), each reference and each
// controller/plant pair, the closed loop's tracking part of eq. (12) (||y - y_hat||^2_{W_y}, mean over
// the 12 ms samples, the plant's noise-free IMU aligned with the reference by the plant's pure delays)
// against the offline optimum on the 12 ms grid (its motion's output), with the step's timing. Two
// plans run on one thread (alternative_plan.parallel = 0 unless a variant's keys say otherwise): the
// runs do not depend on the machine's load, and the step time is that of both plans.
//
//   cms_gap_study --references=A.h5,B.h5,dlc:80 --out=study.csv [--yardstick_dir=out/yardsticks]
//                 [--variants=paper,default,...|all] [--pairs=sm:ideal,am:vibration] [--list]
//
// A reference is a recording file or dlc:SPEED, the double lane change of io/vehicle_maneuver.h at SPEED
// km/h. The plant decides the yardstick: the ideal plant's is the SM optimum, the vibrating plant's the
// AM optimum (the best motion each plant can give, measured with the model that is that plant). The
// optima are solved once (cms_offline's defaults, --stage_steps=1 and 4) on the reference with its last
// sample held for --end_hold seconds (10 by default), and kept in --yardstick_dir as
// <reference>_<model>_m<steps>_hold<seconds>.h5. With --yardstick_restart the 12 ms optimum is solved
// again from the closed-loop run of each variant of --restart_variant (the first variant if none), and
// the one with the lowest objective of eq. (11) is the yardstick (each cached as
// ..._from_<variant>_<fingerprint of the run>.h5: a solution of the same offline problem, whatever run it
// started from, solved again when the run changes; docs/gap.md, "Local optima"). --runs_dir
// keeps every run. Exit codes (io/cli.h): 0 written, 1 an optimum did not converge or a run left the
// limits or fell back, 2 bad input. --problem="KEYS" changes the problem itself (weights, limits) for the
// variants and the yardstick alike, e.g. the washout weights (docs/gap.md, "Tracking and washout").
// Besides the tracking gap each row has the whole stage cost of eq. (12) of the run and of the optimum.
#include <gflags/gflags.h>
#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "core/config.h"
#include "io/cli.h"
#include "io/errors.h"
#include "io/recording.h"
#include "io/trajectory.h"
#include "io/vehicle_maneuver.h"
#include "offline/offline_solver.h"
#include "offline/offline_trajectory.h"
#include "offline/online_start.h"
#include "online/closed_loop.h"
#include "online/plant.h"
#include "online/presets.h"
#include "online/stage_cost.h"

DEFINE_string(references, "", "comma-separated recordings (.h5, .csv) or dlc:SPEED (km/h)");
DEFINE_string(yardstick_dir, "out/yardsticks", "where the offline optima are kept (created with its parents if missing)");
DEFINE_string(out, "", "CSV file of the results (one row per variant, reference and pair)");
DEFINE_string(variants, "all", "comma-separated variant names, or all (see --list)");
DEFINE_string(pairs, "sm:ideal,am:vibration", "comma-separated controller:plant pairs");
DEFINE_string(runs_dir, "",
              "if set, each closed-loop run is written there as VARIANT_REFERENCE_MODEL_PLANT.h5 (cms_online's "
              "layout)");
DEFINE_bool(yardstick_restart, false,
            "also solve each 12 ms optimum from the first variant's closed-loop run (padded at rest over the "
            "hold) and keep the solution with the lower objective of eq. (11) (docs/gap.md, \"Local optima\")");
DEFINE_string(restart_variant, "",
              "with --yardstick_restart: comma-separated variants whose runs the further starts come from "
              "(default: the first variant; the custom variant comes before --variants); they run first on "
              "every reference, in this order");
DEFINE_bool(list, false, "print the variants and their config keys, then exit");
DEFINE_string(custom, "", "one more variant, custom, of --custom_preset: config keys separated by ';'");
DEFINE_bool(live_timing, false,
            "every variant's cycles a t_s apart on the steady clock, as live (ClosedLoopOptions::cycle_period_s); "
            "the variants named _live have it anyway");
DEFINE_int32(first_plan_max_iterations, 0,
             "every variant's rti.first_plan_max_iterations (1: the plan for the first sample is one Gauss-Newton "
             "iteration, not converged before the run, as the figures measured before the converged first plan; "
             "0: each variant's own) (docs/online.md, \"The first plan\")");
DEFINE_string(custom_preset, "default", "the preset the custom variant's keys apply to (default, two_plans, one_plan48, one_plan or paper)");
DEFINE_string(problem, "",
              "core config keys separated by ';' (weights, limits, q_neutral) over the built-in values, for the "
              "problem of every variant and of the yardstick alike; the optima are cached under a fingerprint "
              "of these keys (docs/gap.md, \"Tracking and washout\")");
DEFINE_double(end_hold, 10.0,
              "seconds of the reference's last sample held after its end for the offline optima (compared "
              "over the original samples; 0: the recording as it is; docs/gap.md, \"The recording's end\")");

namespace cms {
namespace {

// One CSV row of a variant's run, kept until the yardstick is known.
struct Row {
  std::string variant;
  double online;
  double online_stage_cost;  // online + the run's state and input part of eq. (12)
  TimingStats step, feedback, preparation;
  double mean_iterations;
  long fallbacks;
  double max_limit_violation, horizon_s;
  int stages;
  double chatter;
};

struct Variant {
  std::string name;
  std::string preset;  // applied first
  std::string keys;    // then these
  std::string lever;   // what it changes
  bool live_timing = false;  // a cycle every t_s on the steady clock (ClosedLoopOptions::cycle_period_s)
};

std::string Fine(int fine, int horizon_samples = 240, int m = 4) {
  return "fine_stages = " + std::to_string(fine) + "\nhorizon = " +
         std::to_string(fine + (horizon_samples - fine) / m) + "\n";
}

// The levers of docs/gap.md. Each lever but the default and the paper's setup is measured on the paper's
// grid with the advanced step (preset paper, rti.advanced_step = 1, written out below), so that it
// changes one thing from there; one plan's own levers start from one plan (--preset=one_plan). The
// horizon stays 2.88 s (240 samples) unless the lever is N.
std::vector<Variant> Variants() {
  const std::string base = "rti.advanced_step = 1\n";  // over preset paper
  const std::string long_keys = "levenberg_marquardt = 0.01\ntightening_alpha = 0\n";
  return {
      {"paper", "paper", "", "the paper's RTI: 60 uniform 48 ms stages, the QP in the feedback"},
      {"paper_advanced", "paper", base, "the paper's grid, the QP in the preparation"},
      {"uniform_m2", "paper", base + "stage_steps = 2\nhorizon = 120\n", "120 uniform 24 ms stages"},
      {"uniform_m1", "paper", base + "stage_steps = 1\nhorizon = 240\n", "240 uniform 12 ms stages"},
      {"fine8", "paper", base + Fine(8), "8 x 12 ms, then 58 x 48 ms"},
      {"fine16", "paper", base + Fine(16), "16 x 12 ms, then 56 x 48 ms"},
      {"fine32", "paper", base + Fine(32), "32 x 12 ms, then 52 x 48 ms"},
      {"fine48", "paper", base + Fine(48), "48 x 12 ms, then 48 x 48 ms"},
      {"fine96", "paper", base + Fine(96), "96 x 12 ms, then 36 x 48 ms"},
      {"paper_adv_h2.0", "paper", base + "horizon = 42\n", "the paper's grid, 2.02 s horizon"},
      {"paper_adv_h3.8", "paper", base + "horizon = 80\n", "the paper's grid, 3.84 s horizon"},
      {"paper_adv_sqp2", "paper", base + "rti.max_sqp_iterations = 2\n", "two Gauss-Newton iterations when they fit"},
      {"paper_adv_beta0.1", "paper", base + "levenberg_marquardt = 0.1\n", "beta = 0.1"},
      {"paper_adv_beta0.01", "paper", base + "levenberg_marquardt = 0.01\n", "beta = 0.01"},
      {"paper_adv_beta10", "paper", base + "levenberg_marquardt = 10\n", "beta = 10"},
      {"paper_adv_no_tightening", "paper", base + "tightening_alpha = 0\n", "alpha = 0 (no tightening, eq. 14)"},
      {"paper_adv_tight16", "paper", base + "tightening_steps = 16\n", "N_tight = 16"},
      {"paper_adv_qp_cold", "paper", base + "rti.qp_warm_start = 0\n", "QP cold start"},
      {"paper_adv_qp_primal_dual", "paper", base + "rti.qp_warm_start = 2\n", "QP warm start with multipliers"},
      // The levers that pay together: a longer horizon pays only with a small beta and no tightening.
      {"long_small_beta", "paper", base + "horizon = 80\n" + long_keys, "3.84 s of 48 ms stages, beta = 0.01, alpha = 0"},
      {"fine16_long", "paper", base + "fine_stages = 16\nhorizon = 92\n" + long_keys,
       "16 x 12 ms, then 76 x 48 ms (3.84 s), beta = 0.01, alpha = 0"},
      {"fine16_long_tightened", "paper", base + "fine_stages = 16\nhorizon = 92\nlevenberg_marquardt = 0.01\n",
       "fine16_long with the tightening of eq. (14)"},
      {"fine16_4.8s", "paper", base + "fine_stages = 16\nhorizon = 112\n" + long_keys,
       "16 x 12 ms, then 96 x 48 ms (4.8 s), beta = 0.01, alpha = 0"},
      {"fine16_5.8s", "paper", base + "fine_stages = 16\nhorizon = 132\n" + long_keys,
       "16 x 12 ms, then 116 x 48 ms (5.76 s), beta = 0.01, alpha = 0"},
      {"graded_5.8s", "paper",
       base + "fine_stages = 16\nhorizon = 102\ncoarse_stages = 30\ncoarse_stage_steps = 8\n" + long_keys,
       "16 x 12 ms, 56 x 48 ms, then 30 x 96 ms (5.76 s), beta = 0.01, alpha = 0"},
      {"uniform_m1_long", "paper", base + "stage_steps = 1\nhorizon = 320\n" + long_keys,
       "320 x 12 ms (3.84 s), beta = 0.01, alpha = 0"},
      {"one_plan", "one_plan", "", "one plan: 16 x 12 ms, 56 x 48 ms, 20 x 96 ms (4.8 s), beta = 0.3, alpha = 0"},
      {"one_plan_beta1", "one_plan", "levenberg_marquardt = 1\n", "one plan with the paper's beta = 1"},
      {"one_plan_beta0.01", "one_plan", "levenberg_marquardt = 0.01\n", "one plan with beta = 0.01"},
      {"one_plan_tightened", "one_plan", "tightening_alpha = 0.1\n", "one plan with the tightening of eq. (14)"},
      {"one_plan_sqp2", "one_plan", "rti.max_sqp_iterations = 2\n", "one plan, two Gauss-Newton iterations when they fit"},
      {"one_plan48", "one_plan48", "", "one plan: 48 x 12 ms, 48 x 48 ms, 20 x 96 ms (4.8 s), beta = 0.3, alpha = 0"},
      {"default", "default", "",
       "the default: two plans on 48 x 12 ms, 48 x 48 ms, 60 x 96 ms (8.64 s), here on one thread"},
      {"default_live", "default", "alternative_plan.parallel = 1\n",
       "the default as the live runtime runs it: the second plan on the worker thread, a cycle every t_s "
       "(its run depends on the machine's load)",
       true},
      {"two_plans", "two_plans", "",
       "the default's keys (two_plans is the name the study measured them under), here on one thread"},
      {"two_plans_live", "two_plans", "alternative_plan.parallel = 1\n",
       "two_plans as the live runtime runs it: the second plan on the worker thread, a cycle every t_s "
       "(its run depends on the machine's load)",
       true},
  };
}

std::vector<std::string> Split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

struct Reference {
  std::string name;
  Recording recording;
};

Reference LoadReference(const std::string& spec, double sample_time) {
  Reference r;
  if (spec.rfind("dlc:", 0) == 0) {
    DoubleLaneChangeOptions o;
    try {
      o.speed_kmh = std::stod(spec.substr(4));
    } catch (const std::exception&) {
      throw InputError("--references: '" + spec + "': expected dlc:SPEED with SPEED in km/h");
    }
    o.sample_time = sample_time;
    r.name = "dlc" + spec.substr(4);
    r.recording = MakeDoubleLaneChange(o);
    return r;
  }
  r.recording = ReadRecording(spec);
  std::string base = spec.substr(spec.find_last_of('/') + 1);
  r.name = base.substr(0, base.find_last_of('.'));
  return r;
}

// 64-bit FNV-1a over `size` bytes, continuing from `hash`.
std::uint64_t Fnv1a(const unsigned char* bytes, std::size_t size, std::uint64_t hash = 14695981039346656037ull) {
  for (std::size_t i = 0; i < size; ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
  return hash;
}

std::string Hex16(std::uint64_t hash) {
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(hash));
  return hex;
}

// A fingerprint of a closed-loop run (FNV-1a over the bytes of its q, v and u), 16 hex digits: a
// restart's optimum is cached per run, so that a variant whose run changed (a new default, other keys
// under the name custom) is solved again rather than given an optimum started from another run.
std::string RunFingerprint(const Trajectory& run) {
  std::uint64_t hash = 14695981039346656037ull;
  for (const Eigen::MatrixXd* m : {&run.q, &run.v, &run.u}) {
    hash = Fnv1a(reinterpret_cast<const unsigned char*>(m->data()),
                 sizeof(double) * static_cast<std::size_t>(m->size()), hash);
  }
  return Hex16(hash);
}

// The tag of --problem's keys in the optima's file names: "" for the built-in problem, else
// "_problem<16 hex digits of FNV-1a over the keys' text>".
std::string ProblemTag() {
  if (FLAGS_problem.empty()) return "";
  const auto* bytes = reinterpret_cast<const unsigned char*>(FLAGS_problem.data());
  return "_problem" + Hex16(Fnv1a(bytes, FLAGS_problem.size()));
}

// The felt cost of an offline optimum (cached): its plan sampled at t_s, y_model of its model, over the
// samples up to t_end: the tracking part of eq. (12) and the whole mean stage cost (tracking, state and
// input; MeanStageCost with x_hat = x_neut). The optimum is of the reference with its last sample held for
// --end_hold seconds: the closed loop's controller assumes that the last sample continues (it holds it in
// its preview), and an optimum that knows the signal stops would give up the last seconds' sustained cues
// for a cheaper end, which no controller without that knowledge could do.
struct OptimumCost {
  double tracking = 0.0;
  double stage_cost = 0.0;
};
OptimumCost OptimumCosts(const CmsParameters& p, const Reference& ref, OfflineModel model, int steps,
                         double t_end, bool* converged,
                         const std::vector<std::pair<const Trajectory*, std::string>>& restarts = {}) {
  const Recording held = HoldLastSample(ref.recording, FLAGS_end_hold);
  char hold_tag[32] = "";
  if (FLAGS_end_hold > 0.0) std::snprintf(hold_tag, sizeof(hold_tag), "_hold%g", FLAGS_end_hold);
  const std::string path = FLAGS_yardstick_dir + "/" + ref.name + "_" + (model == OfflineModel::kAm ? "am" : "sm") +
                           "_m" + std::to_string(steps) + hold_tag + ProblemTag() + ".h5";
  // The optimum on the grid of `steps`, from cms_offline's own start or from `warm`.
  const auto solve = [&](const OfflineSolution* warm) {
    OfflineOptions o;
    o.model = model;
    o.stage_steps = steps;
    CmsParameters offline_params = p;
    offline_params.stage_steps = steps;
    return SolveOffline(offline_params, held, o, warm);
  };
  Trajectory plan;
  struct stat st;
  if (stat(path.c_str(), &st) == 0) {
    plan = ReadTrajectory(path);
  } else {
    const OfflineSolution s = solve(nullptr);
    if (!Converged(s.summary.status)) {
      std::fprintf(stderr, "cms_gap_study: the optimum of %s (%s, m = %d) did not converge: %s\n",
                   ref.name.c_str(), model == OfflineModel::kAm ? "AM" : "SM", steps,
                   s.summary.BriefReport().c_str());
      *converged = false;
    }
    plan = ToTrajectory(s);
    plan.numeric_attributes["end_hold"] = held.numeric_attributes.at("end_hold");  // as cms_offline's
    WriteTrajectory(plan, path);
    std::fprintf(stderr, "cms_gap_study: wrote %s (%.1f s)\n", path.c_str(), s.summary.wall_time);
  }
  for (const auto& [restart_run, restart_name] : restarts) {
    const std::string restart_path =
        path.substr(0, path.size() - 3) + "_from_" + restart_name + "_" + RunFingerprint(*restart_run) + ".h5";
    Trajectory other;
    if (stat(restart_path.c_str(), &st) == 0) {
      other = ReadTrajectory(restart_path);
      // A restart that did not converge is kept in the cache but never taken.
      if (other.status != ToString(OfflineStatus::kSolved)) other.objective = std::numeric_limits<double>::infinity();
    } else {
      // The run as a warm start: its samples, then at rest where it ended over the hold (the solver
      // repairs the junction). cms_offline --online_start converts its run the same way, but runs the
      // controller over the hold too.
      const OfflineSolution warm =
          WarmStartFromRun(p, *restart_run, steps, (static_cast<int>(held.size()) - 1) / steps, model);
      const OfflineSolution s = solve(&warm);
      other = ToTrajectory(s);
      other.numeric_attributes["end_hold"] = held.numeric_attributes.at("end_hold");
      WriteTrajectory(other, restart_path);
      std::fprintf(stderr, "cms_gap_study: wrote %s (%.1f s, %s, objective %.6g against %.6g)\n",
                   restart_path.c_str(), s.summary.wall_time, ToString(s.summary.status).c_str(), s.summary.objective,
                   plan.objective);
      if (!Converged(s.summary.status)) other.objective = std::numeric_limits<double>::infinity();
    }
    if (other.objective < plan.objective) plan = other;
  }
  Eigen::MatrixXd y_reference_at_ts(held.size(), kNy);
  y_reference_at_ts << held.specific_force, held.angular_velocity;
  const Trajectory at_ts = SamplePlanAtSampleTime(p, plan, y_reference_at_ts);
  constexpr double kAll = -std::numeric_limits<double>::infinity();
  return {MeanOutputCost(p, at_ts, OutputSource::kModel, kAll, t_end),
          MeanStageCost(p, at_ts, p.x_neutral(), OutputSource::kModel, kAll, t_end)};
}

int Run() {
  const std::vector<Variant> all = Variants();
  if (FLAGS_list) {
    for (const Variant& v : all) {
      std::printf("%s (preset %s): %s\n", v.name.c_str(), v.preset.c_str(), v.lever.c_str());
      std::printf("%s", v.keys.c_str());
    }
    return cli::kExitOk;
  }
  if (FLAGS_references.empty()) throw InputError("missing --references");
  if (!(FLAGS_end_hold >= 0.0 && std::isfinite(FLAGS_end_hold))) throw InputError("--end_hold must be >= 0");
  if (FLAGS_first_plan_max_iterations < 0) {
    throw InputError("--first_plan_max_iterations=" + std::to_string(FLAGS_first_plan_max_iterations) +
                     ": must be >= 0 (0: each variant's own)");
  }
  if (FLAGS_out.empty()) throw InputError("missing --out=FILE.csv");
  std::vector<Variant> variants;
  if (!FLAGS_custom.empty()) {
    std::string keys = FLAGS_custom;
    for (char& c : keys) {
      if (c == ';') c = '\n';
    }
    variants.push_back({"custom", FLAGS_custom_preset, keys + "\n", FLAGS_custom});
  }
  if (FLAGS_variants.empty()) {
  } else if (FLAGS_variants == "all") {
    variants.insert(variants.end(), all.begin(), all.end());
  } else {
    for (const std::string& name : Split(FLAGS_variants)) {
      bool found = false;
      for (const Variant& v : all) {
        if (v.name == name) {
          variants.push_back(v);
          found = true;
        }
      }
      if (!found) throw InputError("--variants: unknown variant '" + name + "' (see --list)");
    }
  }
  // The variants whose runs start the yardstick's further solves run first, in their order.
  const std::vector<std::string> restart_names = Split(FLAGS_restart_variant);
  for (std::size_t i = 0; i < restart_names.size(); ++i) {
    const auto it = std::find_if(variants.begin() + i, variants.end(),
                                 [&](const Variant& v) { return v.name == restart_names[i]; });
    if (it == variants.end()) {
      throw InputError("--restart_variant=" + FLAGS_restart_variant + ": '" + restart_names[i] +
                       "' is not among the variants of this run, or is named twice");
    }
    std::rotate(variants.begin() + i, it, it + 1);
  }
  const std::size_t restart_count = FLAGS_yardstick_restart ? std::max<std::size_t>(1, restart_names.size()) : 0;
  std::vector<std::pair<ControllerModel, PlantKind>> pairs;
  for (const std::string& pair : Split(FLAGS_pairs)) {
    const auto colon = pair.find(':');
    if (colon == std::string::npos) throw InputError("--pairs: '" + pair + "': expected MODEL:PLANT");
    pairs.emplace_back(ParseControllerModel(pair.substr(0, colon)), ParsePlantKind(pair.substr(colon + 1)));
  }
  for (const std::string& dir : {FLAGS_yardstick_dir, FLAGS_runs_dir}) {
    if (dir.empty()) continue;
    std::error_code error;
    std::filesystem::create_directories(dir, error);  // with its parents
    if (error) throw InputError(dir + ": cannot create the folder (" + error.message() + ")");
  }
  // The problem of every variant and of the yardstick: the built-in values, with --problem's keys.
  CmsParameters base = DefaultParameters();
  if (!FLAGS_problem.empty()) {
    ConfigFile keys = ConfigFile::Parse(FLAGS_problem, "--problem");
    ApplyConfig(keys, &base);
    keys.CheckAllUsed();  // core keys only: a controller's key belongs to a variant
  }
  std::vector<Reference> references;
  for (const std::string& spec : Split(FLAGS_references)) references.push_back(LoadReference(spec, base.sample_time));

  std::ofstream csv(FLAGS_out);
  if (!csv) throw InputError(FLAGS_out + ": cannot write");
  csv << "variant,reference,model,plant,online_tracking,best_tracking,gap,best48_tracking,gap48,"
         "step_p50_ms,step_p99_ms,step_max_ms,feedback_p99_ms,preparation_p99_ms,mean_qp_iterations,"
         "fallbacks,max_limit_violation,horizon_s,stages,command_chatter,online_stage_cost,best_stage_cost,"
         "stage_cost_gap\n";
  cli::Progress progress("cms_gap_study");
  bool all_good = true;
  for (const Reference& ref : references) {
    for (const auto& [model, plant] : pairs) {
      const OfflineModel yardstick_model = plant == PlantKind::kIdeal ? OfflineModel::kSm : OfflineModel::kAm;
      OptimumCost best, best48;
      bool have_best = false;
      std::vector<Trajectory> restart_runs;  // the runs the yardstick's further starts come from
      restart_runs.reserve(restart_count);
      std::vector<Row> pending;              // written once the yardstick is known
      for (std::size_t vi = 0; vi < variants.size(); ++vi) {
        const Variant& v = variants[vi];
        CmsParameters p = base;
        ClosedLoopOptions o;
        o.model = model;
        o.plant.kind = plant;
        o.plant.imu_force_noise = o.plant.imu_rate_noise = 0.0;  // y_measured: the felt motion
        ApplyPreset(v.preset, &p, &o);
        // Two plans on one thread: the commands of the worker thread when it is never late, independent
        // of the machine's load (online/control_cycle.h); the step time is then both plans'. A variant's
        // keys may set it back.
        o.cycle.alternative.parallel = false;
        ConfigFile keys = ConfigFile::Parse(v.keys, "variant " + v.name);
        ApplyConfig(keys, &p);
        ApplyControlCycleConfig(keys, &o.cycle);
        ApplyPlantConfig(keys, &o.plant);  // e.g. plant.position_noise = 0: the estimation's share
        keys.CheckAllUsed();
        if (v.live_timing || FLAGS_live_timing) o.cycle_period_s = p.sample_time;
        if (FLAGS_first_plan_max_iterations > 0) o.cycle.rti.first_plan_max_iterations = FLAGS_first_plan_max_iterations;
        // RunClosedLoop takes the filter and the RTI options from o itself, not from o.cycle.
        o.rti = o.cycle.rti;
        o.kalman = o.cycle.kalman;
        if (progress.enabled()) {
          o.progress = [&](int step, int total) {
            if (progress.Due(step == total)) {
              progress.Print("%s %s %s/%s: step %d/%d, %.0f s", v.name.c_str(), ref.name.c_str(),
                             ToString(model), ToString(plant), step, total, progress.Elapsed());
            }
          };
        }
        ClosedLoopSummary s;
        const Trajectory run = RunClosedLoop(p, ref.recording, o, &s);
        if (!FLAGS_runs_dir.empty()) {
          WriteTrajectory(run, FLAGS_runs_dir + "/" + v.name + "_" + ref.name + "_" + ToString(model) + "_" +
                                   ToString(plant) + ".h5");
        }
        const Trajectory felt =
            ImuAlignedWithReference(run, PlantSimulator(p, o.plant, p.x_neutral()).delay_samples());
        const double t_end = felt.time(felt.time.size() - 1);
        if (vi < restart_count) restart_runs.push_back(run);
        if (!have_best && vi + 1 >= restart_count) {
          std::vector<std::pair<const Trajectory*, std::string>> restarts;
          for (std::size_t i = 0; i < restart_runs.size(); ++i) restarts.emplace_back(&restart_runs[i], variants[i].name);
          bool converged = true;
          best = OptimumCosts(base, ref, yardstick_model, 1, t_end, &converged, restarts);
          best48 = OptimumCosts(base, ref, yardstick_model, 4, t_end, &converged);
          all_good = all_good && converged;
          have_best = true;
        }
        // With the yardstick's weights: a variant that changes the weights of eq. (12) changes its
        // controller, not the measure.
        const double online = MeanOutputCost(base, felt, OutputSource::kMeasured);
        // The whole stage cost of the run, with the yardstick's weights: its felt tracking and its own
        // state and input part over the same samples. A gap well above this one is a way of moving that
        // eq. (12) ranks close to the optimum's while it tracks worse (docs/gap.md, "Tracking and washout").
        const double online_stage_cost =
            MeanOutputCost(base, felt, OutputSource::kMeasured) +
            MeanStateInputCost(base, run, base.x_neutral(), -std::numeric_limits<double>::infinity(), t_end);
        std::vector<double> step(s.preparation_time_s.size());
        for (std::size_t i = 0; i < step.size(); ++i) step[i] = s.preparation_time_s[i] + s.feedback_time_s[i];
        const TimingStats st = ComputeTimingStats(step);
        const TimingStats fb = ComputeTimingStats(s.feedback_time_s);
        const TimingStats pr = ComputeTimingStats(s.preparation_time_s);
        const double mean_iterations =
            s.rti.steps > 0 ? static_cast<double>(s.rti.qp_iteration_total) / s.rti.steps : 0.0;
        pending.push_back({v.name, online, online_stage_cost, st, fb, pr, mean_iterations, s.rti.fallbacks,
                           s.max_limit_violation, p.horizon_time(), p.horizon, CommandChatter(run)});
        if (have_best) {
          for (const Row& r : pending) {
            char line[1024];
            std::snprintf(line, sizeof(line),
                          "%s,%s,%s,%s,%.6g,%.6g,%.4f,%.6g,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.2f,%ld,%.3g,%.3f,%d,%.4g,"
                          "%.6g,%.6g,%.4f\n",
                          r.variant.c_str(), ref.name.c_str(), ToString(model), ToString(plant), r.online,
                          best.tracking, r.online / best.tracking, best48.tracking, r.online / best48.tracking,
                          1e3 * r.step.median, 1e3 * r.step.p99, 1e3 * r.step.max, 1e3 * r.feedback.p99,
                          1e3 * r.preparation.p99, r.mean_iterations,
                          r.fallbacks, r.max_limit_violation, r.horizon_s, r.stages, r.chatter,
                          r.online_stage_cost, best.stage_cost, r.online_stage_cost / best.stage_cost);
            csv << line << std::flush;
            std::printf("%s", line);
          }
          std::fflush(stdout);
          pending.clear();
        }
        if (s.max_limit_violation > 1e-9 || s.rti.fallbacks > 0) {
          // The exit status says that some run failed; this line says which.
          std::fprintf(stderr, "cms_gap_study: %s %s %s/%s: %ld fallbacks, largest limit violation %.3g\n",
                       v.name.c_str(), ref.name.c_str(), ToString(model), ToString(plant), s.rti.fallbacks,
                       s.max_limit_violation);
          all_good = false;
        }
      }
    }
  }
  return all_good ? cli::kExitOk : cli::kExitFailed;
}

}  // namespace
}  // namespace cms

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "the online controller's gap to the best achievable motion, per controller setup\n"
      "  cms_gap_study --references=A.h5,dlc:80 --out=study.csv [--variants=...|all] [--pairs=sm:ideal,...]");
  if (!cms::cli::ParseFlags("cms_gap_study", &argc, &argv)) return cms::cli::kExitBadInput;
  try {
    return cms::Run();
  } catch (const cms::InputError& e) {
    std::fprintf(stderr, "cms_gap_study: %s\n", e.what());
    return cms::cli::kExitBadInput;
  } catch (const cms::ConfigError& e) {
    std::fprintf(stderr, "cms_gap_study: %s\n", e.what());
    return cms::cli::kExitBadInput;
  }
}
