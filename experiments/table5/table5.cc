// Reproduces the paper's Table V in simulation (Sec. VII): the RMS tracking error of the measured
// inertial signal, shifted back by 72 ms, for the plain (SM) and augmented (AM) controllers on the
// synthetic battery (paper Sec. IV, docs/formats.md) and the bundled real recording, against the
// `vibration` plant; and the RTI timing of the closed-loop run of the bundled recording. Writes a
// Markdown report in which every sentence is computed from the runs (docs/results.md).
//   build/bin/cms_table5 --out=docs/results.md [--preset=default] [--beside=paper] [--runs_dir=DIR]
//                        [--plant_config=FILE] [--quick]
// --beside runs a second controller setup and shows its errors beside the first's. If the --out page
// holds the markers <!-- cms_table5 begin --> and <!-- cms_table5 end -->, only the text between them
// is replaced (the page may carry text of its own around the report).
// Each cell also gets the error over the active part of its signals (lead-in and tail excluded) and the
// IMU noise floor: every run is repeated with the IMU noise off (the IMU is not fed back, so the axis
// path is the same) and the floor is the RMS of the difference of the two measurements.
// Exit codes (io/cli.h): 0 written, 1 written but a run exceeded a Table II limit, 2 bad input. A
// progress line on stderr (--progress=false: none).
#include <gflags/gflags.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/config.h"
#include "io/cli.h"
#include "io/errors.h"
#include "io/imu_import.h"
#include "io/synthetic.h"
#include "online/closed_loop.h"
#include "online/presets.h"

DEFINE_string(out, "docs/results.md", "Markdown report to write");
DEFINE_string(runs_dir, "",
              "if set, write every closed-loop run (<signal>_SM.h5, <signal>_AM.h5) and table5.json into this "
              "existing directory, for scripts/cms_report.py");
DEFINE_string(plant_config, "",
              "config file (core model keys) for the simulated plant only (its vibration model and delays); "
              "default: the controller's model");
DEFINE_string(preset, "default", "controller setup of the table: default, two_plans, one_plan48, one_plan or paper (docs/online.md, \"Presets\")");
DEFINE_string(beside, "",
              "a second controller setup (a preset name, e.g. paper) whose errors each table shows beside the first's "
              "(its runs are not written to --runs_dir)");
DEFINE_bool(quick, false,
            "a short run for tests: one signal per channel (D = 1 s, amplitude A), the first 10 s of the "
            "bundled recording");

namespace {

using cms::VecY;
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kMeasurementShift = 0.072;  // [s] paper Sec. VII: the identified delay
constexpr double kQuickRealDuration = 10.0;  // [s] of the bundled recording in --quick
// A limit excursion up to this is rounding of the safety filter's arithmetic, not a violation.
constexpr double kLimitRounding = 1e-9;
constexpr int kExitBadInput = cms::cli::kExitBadInput;
const char* kChannels[6] = {"f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z"};
const char* kUnits[6] = {"m/s^2", "m/s^2", "m/s^2", "deg/s", "deg/s", "deg/s"};
const char* kModels[2] = {"SM", "AM"};
// The part of an --out page that the report replaces, if the page has both.
const char* kBeginMarker = "<!-- cms_table5 begin -->";
const char* kEndMarker = "<!-- cms_table5 end -->";

// The paper's Table V (measured on the CMS): rows f_x..omega_z, car; columns SM/AM per output.
const double kPaperForce[7][6] = {
    {0.26, 0.21, 0.10, 0.092, 0.23, 0.16}, {0.16, 0.12, 0.47, 0.21, 0.19, 0.15},
    {0.11, 0.097, 0.084, 0.076, 0.35, 0.34}, {0.089, 0.081, 0.15, 0.13, 0.098, 0.095},
    {0.13, 0.13, 0.077, 0.077, 0.096, 0.096}, {0.13, 0.12, 0.24, 0.18, 0.14, 0.13},
    {0.24, 0.22, 0.28, 0.28, 0.28, 0.26}};
const double kPaperRate[7][6] = {
    {0.18, 0.17, 1.5, 1.4, 0.17, 0.14}, {1.4, 1.4, 0.53, 0.32, 1.1, 0.55},
    {0.13, 0.12, 0.38, 0.28, 0.12, 0.11}, {1.2, 1.2, 0.21, 0.20, 0.33, 0.29},
    {0.11, 0.11, 1.1, 1.1, 0.098, 0.096}, {0.60, 0.50, 0.36, 0.32, 1.1, 1.0},
    {1.7, 1.7, 2.7, 2.7, 0.62, 0.64}};
double PaperValue(int row, int output, int model) {
  return output < 3 ? kPaperForce[row][2 * output + model] : kPaperRate[row][2 * (output - 3) + model];
}

// Sums of squares and counts per output channel.
struct ErrorSum {
  std::array<double, 6> sum{};
  long count = 0;
  void Add(const VecY& e) {
    for (int c = 0; c < 6; ++c) sum[c] += e(c) * e(c);
    ++count;
  }
  double Rms(int c) const { return count > 0 ? std::sqrt(sum[c] / count) : std::nan(""); }
};

// One cell row (a signal channel or the car) and model: whole signal, active part, IMU noise floor.
struct CellErrors {
  ErrorSum whole, active, noise, noise_active;
  long signals = 0;
};

// Row i of the run against the reference at i, the measurement taken `shift` samples later; rows whose
// partner is past the end are left out. Rows with time in [active_begin, active_end] go into `active`.
void AddRun(const cms::Trajectory& run, const cms::Trajectory& noise_free, int shift, double active_begin,
            double active_end, CellErrors* cell) {
  for (int i = 0; i + shift < run.y_measured.rows(); ++i) {
    const VecY e = (run.y_measured.row(i + shift) - run.y_reference.row(i)).transpose();
    cell->whole.Add(e);
    const VecY noise = (run.y_measured.row(i + shift) - noise_free.y_measured.row(i + shift)).transpose();
    cell->noise.Add(noise);
    if (run.time(i) >= active_begin - 1e-9 && run.time(i) <= active_end + 1e-9) {
      cell->active.Add(e);
      cell->noise_active.Add(noise);
    }
  }
  ++cell->signals;
}

std::string Fmt(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

// The CPU model of /proc/cpuinfo ("model name"), or "unknown CPU" where there is none.
std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  }
  return "unknown CPU";
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// The controller setup in words: the stage grid, beta, alpha, where the QP is solved and the plans.
std::string DescribeSetup(const std::string& preset, const cms::CmsParameters& p, const cms::RtiOptions& rti,
                          const cms::AlternativePlanOptions& plans) {
  std::ostringstream d;
  d << "`--preset=" << preset << "`: N = " << p.horizon << " stages (";
  const int medium = p.horizon - p.fine_stages - p.coarse_stages;
  bool first = true;
  const auto part = [&](int count, int steps) {
    if (count <= 0) return;
    d << (first ? "" : ", ") << count << " x " << Fmt(1e3 * steps * p.sample_time) << " ms";
    first = false;
  };
  part(p.fine_stages, 1);
  part(medium, p.stage_steps);
  part(p.coarse_stages, p.coarse_stage_steps);
  d << "; " << Fmt(p.horizon_time()) << " s), beta = " << Fmt(p.levenberg_marquardt) << ", alpha = "
    << Fmt(p.tightening_alpha) << " over N_tight = " << p.tightening_steps << ", the QP in the "
    << (rti.feedback_phase == cms::FeedbackPhase::kPredictor ? "preparation (advanced step)" : "feedback phase");
  if (plans.enabled) {
    d << ", two plans (docs/online.md, \"Two plans\"; the second with beta = " << Fmt(plans.levenberg_marquardt)
      << (plans.parallel ? ", prepared on a worker thread" : ", prepared after the plan") << ", taken on a lead of "
      << Fmt(100 * plans.margin) << " %";
    if (plans.confirmations > 1) {
      d << " in " << plans.confirmations << " compared cycles in a row or of " << Fmt(100 * plans.immediate_margin)
        << " % in one";
    }
    d << ")";
  } else {
    d << ", one plan";
  }
  return d.str();
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "the paper's Table V in simulation.\n"
      "  cms_table5 --out=docs/results.md [--preset=default] [--beside=paper] [--runs_dir=DIR] [--plant_config=FILE] [--quick]");
  if (!cms::cli::ParseFlags("cms_table5", &argc, &argv)) return kExitBadInput;
  // The setups: --preset, and --beside if given. Each is a preset applied to the defaults.
  std::vector<std::string> presets = {FLAGS_preset};
  if (!FLAGS_beside.empty()) presets.push_back(FLAGS_beside);
  const int setups = static_cast<int>(presets.size());
  std::vector<cms::CmsParameters> setup_params(setups, cms::DefaultParameters());
  std::vector<cms::ControlCycleOptions> setup_cycle(setups);
  try {
    for (int s = 0; s < setups; ++s) {
      setup_cycle[s].kalman = cms::ClosedLoopOptions::TightPrior();  // the closed loop's filter
      cms::ApplyPreset(presets[s], &setup_params[s], &setup_cycle[s]);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cms_table5: error: %s\n", e.what());
    return kExitBadInput;
  }
  const cms::CmsParameters params = setup_params[0];
  cms::CmsParameters plant_params = params;
  try {
    if (!FLAGS_plant_config.empty()) plant_params = cms::LoadParameters(FLAGS_plant_config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cms_table5: error: --plant_config: %s\n", e.what());
    return kExitBadInput;
  }
  if (!FLAGS_runs_dir.empty()) {
    std::ofstream probe(FLAGS_runs_dir + "/table5.json");
    if (!probe) {
      std::fprintf(stderr, "cms_table5: error: --runs_dir=%s is not a writable directory\n",
                   FLAGS_runs_dir.c_str());
      return kExitBadInput;
    }
  }
  // An --out file that holds the two markers keeps everything outside them (a page with text of its
  // own around the table); otherwise the report is the whole file.
  std::string before, after;
  {
    std::ifstream existing(FLAGS_out);
    std::stringstream text;
    text << existing.rdbuf();
    const std::string old = text.str();
    const size_t begin = old.find(kBeginMarker), end = old.find(kEndMarker);
    if (begin != std::string::npos && end != std::string::npos && begin < end) {
      before = old.substr(0, begin + std::strlen(kBeginMarker)) + "\n";
      after = old.substr(end);
    }
  }
  std::ofstream out(FLAGS_out, std::ios::app);
  if (!out) {
    std::fprintf(stderr, "cms_table5: error: cannot write %s\n", FLAGS_out.c_str());
    return kExitBadInput;
  }
  out.close();

  const int shift = static_cast<int>(std::lround(kMeasurementShift / params.sample_time));
  // Per setup: rows 0..5 the signal channels, 6 the real recording; columns SM, AM.
  using Cells = std::array<std::array<CellErrors, 2>, 7>;
  std::vector<Cells> setup_cells(setups);
  std::vector<std::array<cms::ClosedLoopSummary, 2>> setup_real_summary(setups);
  std::vector<std::array<long, 2>> fallbacks(setups, std::array<long, 2>{}), steps(fallbacks), runs(fallbacks);
  std::vector<std::array<double, 2>> max_violation(setups, std::array<double, 2>{-1e300, -1e300});
  std::vector<std::array<std::string, 2>> worst_run(setups);
  Cells& cells = setup_cells[0];
  std::array<cms::ClosedLoopSummary, 2>& real_summary = setup_real_summary[0];
  double max_path_difference = 0.0;  // between a run and its noise-free repeat

  cms::PlantOptions plant;
  plant.kind = cms::PlantKind::kVibration;
  cms::PlantOptions plant_noise_free = plant;
  plant_noise_free.imu_force_noise = 0.0;
  plant_noise_free.imu_rate_noise = 0.0;

  std::vector<std::string> written;
  const auto run = [&](int setup, const cms::Recording& reference, int model, const std::string& name,
                       cms::ClosedLoopSummary* summary, cms::Trajectory* noise_free) {
    const cms::CmsParameters& params = setup_params[setup];
    cms::ClosedLoopOptions options;
    options.cycle = setup_cycle[setup];
    options.rti = options.cycle.rti;  // RunClosedLoop takes these two from options, not options.cycle
    options.kalman = options.cycle.kalman;
    options.model = model == 0 ? cms::ControllerModel::kSm : cms::ControllerModel::kAm;
    options.plant = plant;
    options.plant_params = FLAGS_plant_config.empty() ? nullptr : &plant_params;
    cms::ClosedLoopSummary local;
    cms::ClosedLoopSummary* s = summary ? summary : &local;
    cms::Trajectory t = cms::RunClosedLoop(params, reference, options, s);
    fallbacks[setup][model] += s->rti.fallbacks;
    steps[setup][model] += t.time.size();
    ++runs[setup][model];
    if (s->max_limit_violation > max_violation[setup][model]) {
      max_violation[setup][model] = s->max_limit_violation;
      worst_run[setup][model] = name;
    }
    options.plant = plant_noise_free;
    *noise_free = cms::RunClosedLoop(params, reference, options, nullptr);
    max_path_difference = std::max(max_path_difference, (t.q - noise_free->q).cwiseAbs().maxCoeff());
    return t;
  };
  const auto save = [&](cms::Trajectory t, const cms::Recording& reference, const std::string& name,
                        int model) {
    if (FLAGS_runs_dir.empty()) return;
    t.string_attributes["signal"] = name;
    for (const auto& [key, value] : reference.numeric_attributes) {
      if (key == "amplitude" || key == "duration" || key == "onset_time" || key == "lead_in" || key == "tail") {
        t.numeric_attributes[key] = value;
      }
    }
    const auto channel = reference.string_attributes.find("channel");
    if (channel != reference.string_attributes.end()) t.string_attributes["signal_channel"] = channel->second;
    const auto shape = reference.string_attributes.find("shape");
    if (shape != reference.string_attributes.end()) t.string_attributes["signal_shape"] = shape->second;
    t.numeric_attributes["measurement_shift"] = shift * params.sample_time;
    const std::string path = FLAGS_runs_dir + "/" + name + "_" + kModels[model] + ".h5";
    cms::WriteTrajectory(t, path);
    written.push_back(path);
  };

  cms::cli::Progress progress("cms_table5");
  try {
    // The real recording first, while nothing else runs: its timing is the speed figure.
    cms::Recording real = cms::LoadBundledRecording(params.sample_time);
    if (FLAGS_quick) {
      const Eigen::Index n = std::min<Eigen::Index>(
          real.size(), static_cast<Eigen::Index>(std::lround(kQuickRealDuration / params.sample_time)) + 1);
      real.time.conservativeResize(n);
      real.specific_force.conservativeResize(n, 3);
      real.angular_velocity.conservativeResize(n, 3);
    }
    const double real_span = real.time(real.size() - 1) - real.time(0);
    for (int setup = 0; setup < setups; ++setup) {
      for (int model = 0; model < 2; ++model) {
        cms::Trajectory noise_free;
        const cms::Trajectory t = run(setup, real, model, "car", &setup_real_summary[setup][model], &noise_free);
        AddRun(t, noise_free, shift, real.time(0), real.time(real.size() - 1), &setup_cells[setup][6][model]);
        if (setup == 0) save(t, real, "car", model);
        if (progress.Due()) {
          progress.Print("real recording %s %s done, %.0f s", presets[setup].c_str(), kModels[model], progress.Elapsed());
        }
      }
    }
    std::vector<cms::BatteryEntry> battery;
    std::map<int, int> per_channel;
    for (const cms::BatteryEntry& entry : cms::PaperBattery(params.sample_time)) {
      if (FLAGS_quick && (entry.options.duration != 1.0 ||
                          entry.options.amplitude != cms::PaperAmplitude(entry.options.channel) ||
                          per_channel[static_cast<int>(entry.options.channel)]++ > 0)) {
        continue;
      }
      battery.push_back(entry);
    }
    double lead_in = 0.0, tail = 0.0;
    for (size_t b = 0; b < battery.size(); ++b) {
      const cms::BatteryEntry& entry = battery[b];
      const int channel = static_cast<int>(entry.options.channel);
      const cms::Recording reference = cms::MakeSyntheticSignal(entry.options);
      const double onset = reference.numeric_attributes.at("onset_time");
      lead_in = entry.options.lead_in;
      tail = entry.options.tail;
      const std::string name = entry.file_name.substr(0, entry.file_name.rfind('.'));
      for (int setup = 0; setup < setups; ++setup) {
        for (int model = 0; model < 2; ++model) {
          cms::Trajectory noise_free;
          const cms::Trajectory t = run(setup, reference, model, name, nullptr, &noise_free);
          AddRun(t, noise_free, shift, onset, onset + entry.options.duration, &setup_cells[setup][channel][model]);
          if (setup == 0) save(t, reference, name, model);
        }
      }
      if (progress.Due(b + 1 == battery.size())) {
        progress.Print("signal %zu/%zu (%s) done, %.0f s", b + 1, battery.size(), name.c_str(),
                       progress.Elapsed());
      }
    }

    // ------------------------------------------------------------------------------------ the report
    const cms::PlantSimulator probe(plant_params, plant, params.x_neutral());
    std::ostringstream command;
    command << "cms_table5 --out=" << FLAGS_out;
    if (!FLAGS_runs_dir.empty()) command << " --runs_dir=" << FLAGS_runs_dir;
    if (!FLAGS_plant_config.empty()) command << " --plant_config=" << FLAGS_plant_config;
    if (FLAGS_preset != "default") command << " --preset=" << FLAGS_preset;
    if (!FLAGS_beside.empty()) command << " --beside=" << FLAGS_beside;
    if (FLAGS_quick) command << " --quick";
    std::ostringstream md;
    md << "# Results: the paper's Table V in simulation\n\n"
       << "Produced by `" << command.str() << "` (build/bin/; experiments/table5/table5.cc), which "
       << "`bash experiments/reproduce_table5.sh` runs before it draws the figures; every number and every "
          "sentence below is computed by that run.\n\n"
       << "## Setup\n\n"
       << "- Closed loop (`online/closed_loop.h`) of the RTI controller (docs/online.md), t_s = "
       << Fmt(1e3 * params.sample_time) << " ms, " << DescribeSetup(presets[0], params, setup_cycle[0].rti, setup_cycle[0].alternative);
    if (setups > 1) {
      md << "; beside it (columns \"" << presets[1] << "\") " << DescribeSetup(presets[1], setup_params[1], setup_cycle[1].rti, setup_cycle[1].alternative);
    }
    md << "; against the `vibration` plant (docs/estimation_and_plant.md): Table IV's "
       << "transfer functions with pure delays of";
    for (int c = 0; c < 6; ++c) md << (c ? ", " : " ") << probe.delay_samples()[c];
    md << " samples (f_x .. omega_z), " << (FLAGS_plant_config.empty()
                                              ? std::string("the controller's own model")
                                              : "the plant model of `" + FLAGS_plant_config + "`")
       << "; IMU noise " << Fmt(plant.imu_force_noise) << " m/s^2 and " << Fmt(plant.imu_rate_noise * kRadToDeg)
       << " deg/s per sample (standard deviations), seed " << plant.seed
       << "; Kalman filter on the axis sensors; perfect preview.\n"
       << "- Error: RMS of the plant's IMU signal shifted back by " << shift << " samples ("
       << Fmt(1e3 * shift * params.sample_time) << " ms, paper Sec. VII) against the reference, over all "
       << "samples of the signals of a row (the paper's pooling). A row of a channel holds "
       << cells[0][0].signals << " synthetic signal" << (cells[0][0].signals == 1 ? "" : "s") << (FLAGS_quick ? " (--quick)" : "") << ", lead-in "
       << Fmt(lead_in) << " s, tail " << Fmt(tail) << " s; the row `car` is the bundled city drive (comma2k19, "
       << Fmt(real_span) << " s; the paper's car drive is another, 332 s recording).\n"
       << "- Active: the same over the samples from the onset to the end of each signal (lead-in and tail "
          "excluded); for the car, the whole recording.\n"
       << "- Noise floor: the RMS of the simulated IMU noise over the same samples (whole or active) (each run repeated with "
          "the IMU noise off; the repeat's axis path differed by at most "
       << Fmt(max_path_difference) << ", in m or rad). An error near the floor is noise, not tracking.\n"
       << "- Paper: measured on the real CMS.\n\n";
    md << "## Table V, RMS tracking error per output channel\n\n";
    for (int o = 0; o < 6; ++o) {
      const double scale = o < 3 ? 1.0 : kRadToDeg;
      const std::string b = setups > 1 ? " " + presets[1] : "";
      md << "### " << kChannels[o] << " [" << kUnits[o] << "]\n\n"
         << "| signal | SM | AM |" << (setups > 1 ? " SM" + b + " | AM" + b + " |" : "") << " noise floor | SM active | AM active |"
         << (setups > 1 ? " SM" + b + " active | AM" + b + " active |" : "") << " noise floor active | paper SM | paper AM |\n"
         << "|---|---|---|" << (setups > 1 ? "---|---|" : "") << "---|---|---|" << (setups > 1 ? "---|---|" : "")
         << "---|---|---|\n";
      for (int row = 0; row < 7; ++row) {
        md << "| " << (row < 6 ? kChannels[row] : "car") << " |";
        for (int s = 0; s < setups; ++s) {
          md << " " << Fmt(scale * setup_cells[s][row][0].whole.Rms(o)) << " | " << Fmt(scale * setup_cells[s][row][1].whole.Rms(o)) << " |";
        }
        md << " " << Fmt(scale * cells[row][0].noise.Rms(o)) << " |";
        for (int s = 0; s < setups; ++s) {
          md << " " << Fmt(scale * setup_cells[s][row][0].active.Rms(o)) << " | " << Fmt(scale * setup_cells[s][row][1].active.Rms(o)) << " |";
        }
        md << " " << Fmt(scale * cells[row][0].noise_active.Rms(o)) << " | " << Fmt(PaperValue(row, o, 0)) << " | "
           << Fmt(PaperValue(row, o, 1)) << " |\n";
      }
      md << "\n";
    }
    md << "## The vibration model's effect\n\n";
    for (int s = 0; s < setups; ++s) {
      const Cells& c = setup_cells[s];
      const double ratio = c[1][0].whole.Rms(1) / c[1][1].whole.Rms(1);
      const double ratio_active = c[1][0].active.Rms(1) / c[1][1].active.Rms(1);
      md << (setups > 1 ? "- " + presets[s] + ": f" : "F") << "_y error on the f_y signals, SM / AM: " << Fmt(ratio)
         << " over the whole signals, " << Fmt(ratio_active) << " over their active parts (paper: "
         << Fmt(kPaperForce[1][2] / kPaperForce[1][3]) << ", " << Fmt(kPaperForce[1][2]) << " / "
         << Fmt(kPaperForce[1][3]) << " m/s^2).\n";
    }
    md << "\n## Safety\n\n";
    for (int s = 0; s < setups; ++s) {
      for (int model = 0; model < 2; ++model) {
        md << "- " << (setups > 1 ? presets[s] + " " : "") << kModels[model] << ": " << runs[s][model] << " runs, "
           << steps[s][model] << " steps, " << fallbacks[s][model] << " fallbacks (QP not solved); ";
        if (max_violation[s][model] <= kLimitRounding) {
          md << "every Table II limit held (largest excursion " << Fmt(max_violation[s][model])
             << ", below the rounding threshold " << Fmt(kLimitRounding) << ").\n";
        } else {
          md << "a Table II limit was exceeded: worst excursion " << Fmt(max_violation[s][model]) << " in `"
             << worst_run[s][model] << "`.\n";
        }
      }
    }
    const int real_steps = static_cast<int>(real_summary[0].preparation_time_s.size());
    md << "\n## Speed\n\nThe closed-loop runs of the bundled recording (" << real_steps << " steps each) on "
       << CpuModel() << ", " << std::thread::hardware_concurrency()
       << " hardware threads (std::thread::hardware_concurrency), shared with whatever else ran; the max "
          "includes preemptions by the scheduler. With two plans on a worker thread the preparation is the "
          "plan's, the second plan prepared on the other thread meanwhile (each step waits, untimed, for "
          "it, so the commands are those of both plans on one thread).\n\n"
       << "| model | preparation median | p99 | max | feedback median | p99 | max | mean QP iterations |\n"
       << "|---|---|---|---|---|---|---|---|\n";
    for (int s = 0; s < setups; ++s) {
      for (int model = 0; model < 2; ++model) {
        const cms::TimingStats p = cms::ComputeTimingStats(setup_real_summary[s][model].preparation_time_s);
        const cms::TimingStats f = cms::ComputeTimingStats(setup_real_summary[s][model].feedback_time_s);
        const cms::RtiSummary& r = setup_real_summary[s][model].rti;
        md << "| " << (setups > 1 ? presets[s] + " " : "") << kModels[model] << " | " << Fmt(1e3 * p.median)
           << " ms | " << Fmt(1e3 * p.p99) << " ms | " << Fmt(1e3 * p.max) << " ms | " << Fmt(1e3 * f.median)
           << " ms | " << Fmt(1e3 * f.p99) << " ms | " << Fmt(1e3 * f.max) << " ms | "
           << Fmt(r.steps ? static_cast<double>(r.qp_iteration_total) / r.steps : 0.0) << " |\n";
      }
    }
    md << "\nThe paper (Sec. VII) reports a preparation phase of 5 ms and a feedback phase of at most 5 ms "
          "(HPMPC) on an Intel Xeon E5-1630 at 2.67 GHz.\n";
    if (!FLAGS_runs_dir.empty()) {
      md << "\nThe " << written.size() << " runs are in `" << FLAGS_runs_dir << "` with `table5.json`; "
         << "`/usr/bin/python3 scripts/cms_report.py --out=DIR " << FLAGS_runs_dir
         << "` draws them (docs/cli.md, cms_report).\n";
    }
    std::string report = md.str();
    if (!before.empty()) {
      // A section of a page: every heading one level down.
      std::string demoted;
      std::istringstream lines(report);
      for (std::string line; std::getline(lines, line);) demoted += (line.rfind('#', 0) == 0 ? "#" : "") + line + "\n";
      report = demoted;
    }
    std::ofstream out(FLAGS_out);
    out << before << report << after;
    out.close();
    std::printf("%s", md.str().c_str());

    if (!FLAGS_runs_dir.empty()) {
      std::ofstream json(FLAGS_runs_dir + "/table5.json");
      json << "{\n  \"command\": " << JsonString(command.str()) << ",\n  \"quick\": " << (FLAGS_quick ? "true" : "false")
           << ",\n  \"measurement_shift\": " << shift * params.sample_time
           << ",\n  \"signal_rows\": [\"f_x\", \"f_y\", \"f_z\", \"omega_x\", \"omega_y\", \"omega_z\", \"car\"],"
           << "\n  \"outputs\": [\"f_x\", \"f_y\", \"f_z\", \"omega_x\", \"omega_y\", \"omega_z\"],"
           << "\n  \"units\": [\"m/s^2\", \"m/s^2\", \"m/s^2\", \"deg/s\", \"deg/s\", \"deg/s\"],\n  \"cells\": [\n";
      const auto number = [](double v) { return std::isfinite(v) ? Fmt(v) : std::string("null"); };
      for (int row = 0; row < 7; ++row) {
        for (int o = 0; o < 6; ++o) {
          const double scale = o < 3 ? 1.0 : kRadToDeg;
          json << "    {\"signal\": \"" << (row < 6 ? kChannels[row] : "car") << "\", \"output\": \"" << kChannels[o]
               << "\", \"sm\": " << number(scale * cells[row][0].whole.Rms(o))
               << ", \"am\": " << number(scale * cells[row][1].whole.Rms(o))
               << ", \"sm_active\": " << number(scale * cells[row][0].active.Rms(o))
               << ", \"am_active\": " << number(scale * cells[row][1].active.Rms(o))
               << ", \"noise_floor\": " << number(scale * cells[row][0].noise.Rms(o))
               << ", \"noise_floor_active\": " << number(scale * cells[row][0].noise_active.Rms(o))
               << ", \"paper_sm\": " << number(PaperValue(row, o, 0))
               << ", \"paper_am\": " << number(PaperValue(row, o, 1)) << "}"
               << (row == 6 && o == 5 ? "\n" : ",\n");
        }
      }
      json << "  ]\n}\n";
      if (!json) {
        std::fprintf(stderr, "cms_table5: error: cannot write %s/table5.json\n", FLAGS_runs_dir.c_str());
        return kExitBadInput;
      }
    }
  } catch (const cms::InputError& e) {
    std::fprintf(stderr, "cms_table5: error: %s\n", e.what());
    return kExitBadInput;
  }
  for (int s = 0; s < setups; ++s) {
    for (int model = 0; model < 2; ++model) {
      if (max_violation[s][model] > kLimitRounding) {
        std::fprintf(stderr, "cms_table5: %s %s exceeded a Table II limit by %.3g in %s (the report says so)\n",
                     presets[s].c_str(), kModels[model], max_violation[s][model], worst_run[s][model].c_str());
        return cms::cli::kExitFailed;
      }
    }
  }
  return cms::cli::kExitOk;
}
