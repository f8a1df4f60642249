// Where along the recording the offline problem's dual infeasibility lives (an experiment for
// docs/offline.md, "why long recordings need more iterations"): runs SolveOffline for --max_iter
// iterations and prints, for the final iterate, the largest entry of Ipopt's scaled Lagrangian
// gradient K (grad f + J' lambda - z_L + z_U) per stage (the quantity behind inf_du), the stages where
// it is largest, its maximum per position within a --period (the repeated recording's length in
// stages), and the tracking residual there.
//   offline_dual_profile --reference=ref332.h5 --max_iter=45 [--model=sm] [--period=1250]
//                        [--csv=profile.csv]
// Exit codes (io/cli.h): 0 profiled, 1 Ipopt returned no multipliers, 2 bad input. A progress line of
// the solve on stderr (--progress=false: none).
#include <gflags/gflags.h>
#include <malloc.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/parameters.h"
#include "io/cli.h"
#include "io/errors.h"
#include "io/recording.h"
#include "offline/offline_problem.h"
#include "offline/offline_solver.h"

DEFINE_string(reference, "", "reference recording (.h5 or .csv)");
DEFINE_string(model, "sm", "sm or am");
DEFINE_string(hessian, "gauss-newton", "gauss-newton, exact, hybrid");
DEFINE_int32(max_iter, 45, "Ipopt iterations before the profile is taken");
DEFINE_int32(period, 1250, "stages per copy of the repeated recording (60 s / 48 ms)");
DEFINE_int32(top, 15, "how many of the worst stages to list");
DEFINE_string(csv, "", "optional: per-stage profile (stage, inf_du, |W_y r|) to this file");
DEFINE_string(ipopt, "", "extra Ipopt options name=value,...");

int main(int argc, char** argv) {
  mallopt(M_MMAP_MAX, 0);
  gflags::SetUsageMessage(
      "where along the recording the offline problem's dual infeasibility lives\n"
      "  offline_dual_profile --reference=ref332.h5 --max_iter=45 [--model=sm] [--period=1250] [--csv=FILE]");
  if (!cms::cli::ParseFlags("offline_dual_profile", &argc, &argv)) return cms::cli::kExitBadInput;
  const auto bad_input = [](const std::string& message) {
    std::fprintf(stderr, "offline_dual_profile: %s\n", message.c_str());
    return cms::cli::kExitBadInput;
  };
  if (FLAGS_reference.empty()) return bad_input("--reference=REC.h5 is required");
  if (FLAGS_max_iter < 0 || FLAGS_period < 1 || FLAGS_top < 0) {
    return bad_input("--max_iter and --top must be >= 0, --period >= 1");
  }
  try {
    cms::CmsParameters params = cms::LoadParameters("");
    params.stage_steps = 4;
    cms::OfflineOptions options;
    if (!cms::ParseOfflineModel(FLAGS_model, &options.model) ||
        !cms::ParseOfflineHessian(FLAGS_hessian, &options.hessian)) {
      return bad_input("--model=" + FLAGS_model + " or --hessian=" + FLAGS_hessian +
                       ": expected sm or am, and gauss-newton, exact, lbfgs or hybrid");
    }
    const cms::Recording recording = cms::ReadRecording(FLAGS_reference);
    options.max_iter = FLAGS_max_iter;
    std::string list = FLAGS_ipopt;
    while (!list.empty()) {
      const auto comma = list.find(',');
      const std::string item = list.substr(0, comma);
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0) return bad_input("--ipopt: expected name=value, got '" + item + "'");
      options.ipopt_options.emplace_back(item.substr(0, eq), item.substr(eq + 1));
      list = comma == std::string::npos ? "" : list.substr(comma + 1);
    }
    const cms::cli::Progress progress("offline_dual_profile", 0.0);  // SolveOffline limits it to 1 s
    if (progress.enabled()) {
      options.progress = [&progress](const cms::OfflineProgress& p) {
        progress.Print("iter %4d  objective %.6e  inf_du %.2e  %.1f s", p.iteration, p.objective,
                       p.dual_infeasibility, p.elapsed);
      };
    }
    const cms::OfflineSolution s = cms::SolveOffline(params, recording, options);
    std::printf("%s\n", s.summary.BriefReport().c_str());
    if (s.lambda.size() == 0) {
      std::fprintf(stderr, "offline_dual_profile: no multipliers\n");
      return cms::cli::kExitFailed;
    }
    const std::vector<cms::VecY> ref = cms::StageReference(params, recording, params.stage_steps);
    std::unique_ptr<cms::OfflineProblem> p = cms::MakeOfflineProblem(
        params, options.model, params.stage_steps, ref, params.x_neutral());
    const int n = p->num_variables(), K = p->num_stages(), nx = p->state_size();
    p->Linearize(s.z.data());
    Eigen::VectorXd grad(n);
    p->Gradient(grad.data());
    std::vector<int> rows(p->jacobian_nonzeros()), cols(p->jacobian_nonzeros());
    std::vector<double> values(p->jacobian_nonzeros());
    p->JacobianStructure(rows.data(), cols.data());
    p->JacobianValues(values.data());
    Eigen::VectorXd lag = grad - s.z_lower + s.z_upper;
    for (size_t e = 0; e < values.size(); ++e) lag[cols[e]] += values[e] * s.lambda[rows[e]];
    lag *= K;  // obj_scaling_factor = K: Ipopt's scaled quantities
    const Eigen::VectorXd weights = params.w_y;
    std::vector<double> stage_inf(K + 1, 0.0), stage_res(K + 1, 0.0);
    for (int k = 0; k <= K; ++k) {
      const int x = p->XOffset(k);
      const int len = k < K ? nx + cms::kNu : nx;
      // x_0 is fixed (Ipopt removes it): its rows do not count.
      for (int i = k == 0 ? nx : 0; i < len; ++i)
        stage_inf[k] = std::max(stage_inf[k], std::abs(lag[x + i]));
      if (k < K) stage_res[k] = (weights.cwiseProduct(p->StageOutput(k) - ref[k])).norm();
    }
    std::vector<int> order(K + 1);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return stage_inf[a] > stage_inf[b]; });
    std::printf("max scaled dual infeasibility %.3e; worst stages (stage, stage mod period, inf_du, "
                "|W_y r|):\n",
                stage_inf[order[0]]);
    for (int i = 0; i < std::min(FLAGS_top, K + 1); ++i) {
      const int k = order[i];
      std::printf("  %6d %5d  %.3e  %.3e\n", k, k % FLAGS_period, stage_inf[k], stage_res[k]);
    }
    // Bounds within 1 % of their range at the worst stages: q, v, u per axis.
    Eigen::VectorXd lo(n), hi(n);
    p->Bounds(lo.data(), hi.data());
    std::printf("near-active bounds (< 1 %% of the range) around the worst stage and the same "
                "position in the other copies:\n");
    for (int c = 0; c * FLAGS_period <= K; ++c) {
      const int centre = order[0] % FLAGS_period + c * FLAGS_period;
      for (int k = std::max(1, centre - 5); k <= std::min(K - 1, centre + 5); ++k) {
        std::string active;
        for (int j = 0; j < nx + cms::kNu; ++j) {
          const int v = p->XOffset(k) + j;
          const double range = hi[v] - lo[v];
          if (range > 1e10) continue;
          const char* kind = j < 8 ? "q" : j < 16 ? "v" : j < nx ? "w" : "u";
          const int axis = j < 16 ? j % 8 : j < nx ? j - 16 : j - nx;
          if (s.z[v] - lo[v] < 0.01 * range) active += std::string(" ") + kind + std::to_string(axis) + "-";
          if (hi[v] - s.z[v] < 0.01 * range) active += std::string(" ") + kind + std::to_string(axis) + "+";
        }
        std::printf("  stage %6d: inf_du %.1e%s\n", k, stage_inf[k], active.c_str());
      }
    }
    // Per copy: the largest inf_du and where.
    std::printf("per copy of the recording (copy, worst stage, inf_du):\n");
    for (int c = 0; c * FLAGS_period <= K; ++c) {
      int worst = c * FLAGS_period;
      for (int k = c * FLAGS_period; k <= std::min(K, (c + 1) * FLAGS_period - 1); ++k)
        if (stage_inf[k] > stage_inf[worst]) worst = k;
      std::printf("  %d  %6d (offset %5d)  %.3e\n", c, worst, worst - c * FLAGS_period,
                  stage_inf[worst]);
    }
    if (!FLAGS_csv.empty()) {
      FILE* f = std::fopen(FLAGS_csv.c_str(), "w");
      if (f == nullptr) return bad_input("--csv=" + FLAGS_csv + ": cannot write the file");
      std::fprintf(f, "stage,inf_du,weighted_residual\n");
      for (int k = 0; k <= K; ++k) std::fprintf(f, "%d,%.6e,%.6e\n", k, stage_inf[k], stage_res[k]);
      std::fclose(f);
    }
  } catch (const cms::InputError& e) {
    return bad_input(e.what());
  }
  return cms::cli::kExitOk;
}
