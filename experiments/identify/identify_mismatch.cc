// The vibration-aware controller against plants it does not know exactly (docs/identification.md):
// for a grid of plants whose vibration differs from Table IV, the closed-loop error of SM, of AM with
// the nominal Table IV model and of AM with the model identified (cms_identify's fit) from one
// excitation run on that plant; and the excitation recipe (identification error against the
// excitation's amplitude and length). Writes the tables between the markers of docs/identification.md.
//   build/bin/cms_identify_mismatch --doc=docs/identification.md
// Exit codes (io/cli.h): 0 written, 2 bad input (a --doc without the markers, not writable). A progress
// line on stderr (--progress=false: none).
#include <gflags/gflags.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "io/cli.h"
#include "io/errors.h"
#include "io/imu_import.h"
#include "io/synthetic.h"
#include "offline/identify/channel_model.h"
#include "offline/identify/vibration_identification.h"
#include "online/closed_loop.h"
#include "online/presets.h"

DEFINE_string(doc, "docs/identification.md", "Markdown file whose marked section receives the tables");
DEFINE_string(preset, "paper",
              "controller setup (docs/online.md, \"Presets\"): paper, the setup docs/identification.md was "
              "measured with (the paper's grid, beta and alpha), or default");
DEFINE_bool(quick, false, "three plants, one f_y signal, no recipe seeds (a smoke test)");

namespace {

const char* kChannels[6] = {"f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z"};
const char* kBegin = "<!-- BEGIN cms_identify_mismatch tables -->";
const char* kEnd = "<!-- END cms_identify_mismatch tables -->";

// One plant of the grid: a change of every channel's conditioned parameters (channel_model.h) and of
// the pure delays by whole samples.
struct PlantCase {
  std::string name;
  double frequency = 1.0, damping = 1.0, gain = 1.0;  // factors on omega_n, zeta, (b2, b1/omega_n, b0/a0)
  int delay_shift = 0;                                 // samples, on every f delay and the omega delay
};

cms::CmsParameters PerturbedPlant(const PlantCase& c) {
  cms::CmsParameters p = cms::DefaultParameters();
  const double ts = p.sample_time;
  for (cms::VibrationChannel& ch : p.vibration) {
    std::array<double, 5> theta = cms::CoefficientsToConditioned(ch);
    theta[0] *= c.frequency;
    theta[1] *= c.damping;
    for (int i = 2; i < 5; ++i) theta[i] *= c.gain;
    double k[5];
    cms::ConditionedToCoefficients(theta.data(), k);
    const double delay = (std::lround(ch.delay / ts) + c.delay_shift) * ts;
    ch = {delay, k[0], k[1], k[2], k[3], k[4]};
  }
  p.angular_velocity_delay = (std::lround(p.angular_velocity_delay / ts) + c.delay_shift) * ts;
  return p;
}

struct ErrorSum {
  std::array<double, 6> sum{};
  long count = 0;
  // As Table V (experiments/table5): the measured signal shifted back by 72 ms against the reference.
  void Add(const cms::Trajectory& run, int shift) {
    for (int i = 0; i + shift < run.y_measured.rows(); ++i) {
      for (int c = 0; c < 6; ++c) {
        const double d = run.y_measured(i + shift, c) - run.y_reference(i, c);
        sum[c] += d * d;
      }
      ++count;
    }
  }
  double Rms(int c) const { return count > 0 ? std::sqrt(sum[c] / count) : 0.0; }
};

std::string Fmt(double v, const char* format = "%.3g") {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

// Largest relative error over the 15 coefficients, and whether every delay is right.
double MaxRelativeError(const cms::CmsParameters& truth, const cms::VibrationIdentification& id, bool* delays_ok) {
  double worst = 0.0;
  *delays_ok = true;
  for (const cms::ChannelFit& f : id.channels) {
    const cms::VibrationChannel& t = truth.vibration[f.channel];
    const double a[5] = {f.model.b2, f.model.b1, f.model.b0, f.model.a1, f.model.a0};
    const double b[5] = {t.b2, t.b1, t.b0, t.a1, t.a0};
    for (int i = 0; i < 5; ++i) worst = std::max(worst, std::abs(a[i] / b[i] - 1.0));
    if (std::abs(f.model.delay - t.delay) > 1e-9) *delays_ok = false;
  }
  if (!id.rate_delay_identified ||
      std::abs(id.rate_delay_samples * id.sample_time - truth.angular_velocity_delay) > 1e-9) {
    *delays_ok = false;
  }
  return worst;
}

cms::VibrationIdentification IdentifyFromRun(const cms::Trajectory& run, const cms::CmsParameters& params,
                                             const std::string& name) {
  const cms::IdentificationData data =
      cms::MakeIdentificationData(run.time, run.q, run.v, run.u, run.y_measured, params, name);
  return cms::IdentifyVibration(data, {0, 1, 2}, cms::IdentifyOptions());
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "SM, nominal AM and identified AM on plants whose vibration differs from Table IV\n"
      "  cms_identify_mismatch --doc=docs/identification.md [--quick]");
  if (!cms::cli::ParseFlags("cms_identify_mismatch", &argc, &argv)) return cms::cli::kExitBadInput;
  // The doc is read when the tables are ready (it may be edited while the experiment runs).
  const auto read_doc = [](std::string* doc, size_t* begin, size_t* end) {
    std::ifstream in(FLAGS_doc);
    std::stringstream buffer;
    buffer << in.rdbuf();
    *doc = buffer.str();
    *begin = doc->find(kBegin);
    *end = doc->find(kEnd);
    if (!in || *begin == std::string::npos || *end == std::string::npos || *end < *begin) {
      std::fprintf(stderr, "cms_identify_mismatch: %s lacks the markers %s ... %s\n", FLAGS_doc.c_str(), kBegin,
                   kEnd);
      return false;
    }
    return true;
  };
  std::string doc;
  size_t begin = 0, end = 0;
  if (!read_doc(&doc, &begin, &end)) return cms::cli::kExitBadInput;
  cms::cli::Progress progress("cms_identify_mismatch");

  const cms::CmsParameters nominal = cms::DefaultParameters();
  const double ts = nominal.sample_time;
  const int shift = static_cast<int>(std::lround(0.072 / ts));
  const auto closed_loop = [&](const cms::CmsParameters& controller, const cms::CmsParameters& plant,
                               cms::ControllerModel model, const cms::Recording& reference, uint32_t seed) {
    cms::ClosedLoopOptions options;
    cms::CmsParameters setup = controller;  // its model; the grid, beta and alpha of the preset
    cms::ApplyPreset(FLAGS_preset, &setup, &options);
    options.model = model;
    options.plant.kind = cms::PlantKind::kVibration;
    options.plant.seed = seed;
    options.plant_params = &plant;
    cms::ClosedLoopSummary summary;
    cms::Trajectory run = cms::RunClosedLoop(setup, reference, options, &summary);
    if (summary.ended_in_fault() || summary.max_limit_violation > 1e-9) {
      std::fprintf(stderr, "note: a run ended in %s, limit violation %g\n", cms::ToString(summary.final_state),
                   summary.max_limit_violation);
    }
    return run;
  };
  std::ostringstream md;

  // ---- The excitation recipe on the nominal plant: amplitude and length against identification error.
  struct Recipe {
    std::string name;
    cms::ExcitationOptions options;
  };
  std::vector<Recipe> recipes;
  for (double scale : {1.0, 0.5, 0.25, 0.1}) {
    Recipe r;
    r.name = "A x " + Fmt(scale) + ", D 1 s, gap 3 s (" ;
    r.options.scale = scale;
    recipes.push_back(r);
  }
  {
    Recipe r;
    r.name = "A x 1, D 1 s, gap 1 s, lead-in 1 s, tail 2 s (";
    r.options.gap = 1.0;
    r.options.lead_in = 1.0;
    r.options.tail = 2.0;
    recipes.push_back(r);
    r.name = "A x 1, D 3 s, gap 3 s (";
    r.options = cms::ExcitationOptions();
    r.options.duration = 3.0;
    recipes.push_back(r);
  }
  const std::vector<uint32_t> seeds = FLAGS_quick ? std::vector<uint32_t>{11} : std::vector<uint32_t>{11, 12, 13};
  md << "### Excitation recipe (nominal plant, SM, seeds " << seeds.front() << ".." << seeds.back() << ")\n\n"
     << "| excitation | samples | largest coefficient error over x, y, z (worst seed) | delays right | "
        "worst NRMSE |\n|---|---|---|---|---|\n";
  for (Recipe& r : recipes) {
    const cms::Recording reference = cms::MakeExcitationSignal(r.options);
    r.name += Fmt(reference.time(reference.size() - 1)) + " s)";
    double worst = 0.0, worst_nrmse = 0.0;
    int right = 0, total = 0;
    std::string failure;
    for (uint32_t seed : seeds) {
      const cms::Trajectory run = closed_loop(nominal, nominal, cms::ControllerModel::kSm, reference, seed);
      try {
        const cms::VibrationIdentification id = IdentifyFromRun(run, nominal, r.name);
        bool delays_ok = false;
        worst = std::max(worst, MaxRelativeError(nominal, id, &delays_ok));
        for (const cms::ChannelFit& f : id.channels) worst_nrmse = std::max(worst_nrmse, f.nrmse);
        right += delays_ok;
        if (id.status != cms::IdentifyStatus::kConverged) failure = cms::ToString(id.status);
      } catch (const cms::InputError& e) {
        failure = e.what();
        failure = failure.substr(std::min(failure.size(), r.name.size() + 2));  // after "name: "
      }
      ++total;
    }
    md << "| " << r.name << " | " << reference.size() << " | "
       << (failure.empty() ? Fmt(100.0 * worst, "%.2f") + " %" : "failed: " + failure) << " | " << right << " of "
       << total << " | " << (failure.empty() ? Fmt(worst_nrmse, "%.4f") : "-") << " |\n";
    if (progress.Due()) progress.Print("recipe %s done, %.0f s", r.name.c_str(), progress.Elapsed());
  }
  md << "\n";

  // ---- The mismatch grid.
  std::vector<PlantCase> cases = {
      {"Table IV (nominal)", 1.0, 1.0, 1.0, 0},
      {"f_n x 0.8", 0.8, 1.0, 1.0, 0},
      {"f_n x 1.2", 1.2, 1.0, 1.0, 0},
      {"damping x 0.5", 1.0, 0.5, 1.0, 0},
      {"damping x 2", 1.0, 2.0, 1.0, 0},
      {"gains x 0.9", 1.0, 1.0, 0.9, 0},
      {"gains x 1.1", 1.0, 1.0, 1.1, 0},
      {"delays - 1 sample", 1.0, 1.0, 1.0, -1},
      {"delays + 1 sample", 1.0, 1.0, 1.0, +1},
      {"f_n x 0.8, damping x 0.5", 0.8, 0.5, 1.0, 0},
  };
  if (FLAGS_quick) cases = {cases[0], cases[1], cases[4]};
  std::vector<cms::Recording> fy_signals;
  for (const cms::BatteryEntry& e : cms::PaperBattery(ts)) {
    if (e.options.channel != cms::SignalChannel::kFy) continue;
    fy_signals.push_back(cms::MakeSyntheticSignal(e.options));
    if (FLAGS_quick) break;
  }
  const cms::Recording real = cms::LoadBundledRecording(ts);
  const cms::Recording excitation = cms::MakeExcitationSignal(cms::ExcitationOptions());
  constexpr uint32_t kEvaluationSeed = 1;   // the plant's default
  constexpr uint32_t kExcitationSeed = 21;  // the identification run's own noise

  std::ostringstream fy_table, real_table, id_table;
  fy_table << "### f_y RMS on the battery's " << fy_signals.size()
           << " f_y signals [m/s^2] (measured shifted back 72 ms, as Table V)\n\n"
           << "| plant | SM | AM nominal | AM identified | SM / AM nominal | SM / AM identified |\n"
           << "|---|---|---|---|---|---|\n";
  real_table << "### Bundled city recording, every channel (f [m/s^2], omega [deg/s])\n\n| plant | controller |";
  for (int c = 0; c < 6; ++c) real_table << " " << kChannels[c] << " |";
  real_table << "\n|---|---|---|---|---|---|---|---|\n";
  id_table << "### The identified model of each plant (one excitation run, SM, seed " << kExcitationSeed << ")\n\n"
           << "| plant | largest coefficient error | delays right | worst NRMSE | status |\n|---|---|---|---|---|\n";
  for (const PlantCase& pc : cases) {
    const cms::CmsParameters plant = PerturbedPlant(pc);
    // Identification from one excitation run on this plant.
    const cms::Trajectory exc_run = closed_loop(nominal, plant, cms::ControllerModel::kSm, excitation, kExcitationSeed);
    cms::CmsParameters identified = nominal;
    try {
      const cms::VibrationIdentification id = IdentifyFromRun(exc_run, nominal, pc.name);
      bool delays_ok = false;
      const double worst = MaxRelativeError(plant, id, &delays_ok);
      double worst_nrmse = 0.0;
      for (const cms::ChannelFit& f : id.channels) worst_nrmse = std::max(worst_nrmse, f.nrmse);
      id_table << "| " << pc.name << " | " << Fmt(100.0 * worst, "%.2f") << " % | " << (delays_ok ? "yes" : "no")
               << " | " << Fmt(worst_nrmse, "%.4f") << " | " << cms::ToString(id.status) << " |\n";
      if (id.status == cms::IdentifyStatus::kConverged) identified = cms::ApplyIdentification(id, nominal);
    } catch (const cms::InputError& e) {
      id_table << "| " << pc.name << " | - | - | - | " << e.what() << " (AM identified = nominal) |\n";
    }
    std::array<ErrorSum, 3> fy{}, rec{};
    const cms::CmsParameters* controllers[3] = {&nominal, &nominal, &identified};
    const cms::ControllerModel models[3] = {cms::ControllerModel::kSm, cms::ControllerModel::kAm,
                                            cms::ControllerModel::kAm};
    for (int k = 0; k < 3; ++k) {
      for (const cms::Recording& s : fy_signals) {
        fy[k].Add(closed_loop(*controllers[k], plant, models[k], s, kEvaluationSeed), shift);
      }
      rec[k].Add(closed_loop(*controllers[k], plant, models[k], real, kEvaluationSeed), shift);
    }
    fy_table << "| " << pc.name << " | " << Fmt(fy[0].Rms(1)) << " | " << Fmt(fy[1].Rms(1)) << " | "
             << Fmt(fy[2].Rms(1)) << " | " << Fmt(fy[0].Rms(1) / fy[1].Rms(1)) << "x | "
             << Fmt(fy[0].Rms(1) / fy[2].Rms(1)) << "x |\n";
    const char* names[3] = {"SM", "AM nominal", "AM identified"};
    for (int k = 0; k < 3; ++k) {
      real_table << "| " << (k == 0 ? pc.name : "") << " | " << names[k] << " |";
      for (int c = 0; c < 6; ++c) real_table << " " << Fmt(rec[k].Rms(c) * (c < 3 ? 1.0 : 180.0 / M_PI)) << " |";
      real_table << "\n";
    }
    if (progress.Due()) progress.Print("plant %s done, %.0f s", pc.name.c_str(), progress.Elapsed());
  }
  md << id_table.str() << "\n" << fy_table.str() << "\n" << real_table.str() << "\n";

  if (!read_doc(&doc, &begin, &end)) return cms::cli::kExitBadInput;
  const std::string updated = doc.substr(0, begin) + kBegin + "\n\n" + md.str() + doc.substr(end);
  std::ofstream out(FLAGS_doc);
  out << updated;
  if (!out) {
    std::fprintf(stderr, "cms_identify_mismatch: cannot write %s\n", FLAGS_doc.c_str());
    return cms::cli::kExitBadInput;
  }
  std::printf("%s", md.str().c_str());
  return cms::cli::kExitOk;
}
