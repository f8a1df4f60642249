// Times the structured QP solver on the standard problems (online/qp/standard_problems.h): every state
// and input bounded, x_0 fixed. Prints one line per problem,
//   N=60 nx=22 nu=8 median_ms=... p99_ms=... iterations=...
// followed by '#' lines with the status, objective and active-bound count.
//
// Usage: cms_qp_bench [--repetitions=2000] [--long_repetitions=100] [--warm] [--dump=FILE.h5]
//   --warm   also times the next RTI step's problem warm-started from the shifted solution
//   --dump   writes the standard problems (and their solutions) in the docs/qp.md layout
// Exit codes (io/cli.h): 0 timed, 1 the dump could not be written, 2 bad input.
#include <gflags/gflags.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "io/cli.h"
#include "online/qp/ocp_qp.h"
#include "online/qp/riccati_ipm_solver.h"
#include "online/qp/standard_problems.h"
#ifdef CMS_QP_HAVE_HDF5
#include "online/qp/qp_hdf5.h"
#endif

DEFINE_int32(repetitions, 2000, "solves of each N = 60 problem");
DEFINE_int32(long_repetitions, 100, "solves of each N = 1000 problem");
DEFINE_bool(warm, false, "also time the next RTI step's problem warm-started from the shifted solution");
DEFINE_string(dump, "", "write the standard problems and their solutions to this HDF5 file (docs/qp.md layout)");

namespace {

using cms::qp::OcpQp;
using cms::qp::OcpQpSolution;
using cms::qp::RiccatiIpmSolver;
using cms::qp::SolverOptions;
using cms::qp::SolverStatus;
using cms::qp::StandardProblemConfig;

struct Args {
  int repetitions = 2000;
  int long_repetitions = 100;
  bool warm = false;
  std::string dump;
};

struct Timing {
  double median_ms = 0.0, p99_ms = 0.0, min_ms = 0.0;
  double cpu_median_ms = 0.0;  // Thread CPU time: less sensitive to other processes on the machine.
};

double ThreadCpuMs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * t.tv_sec + 1e-6 * t.tv_nsec;
}

Timing Percentiles(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  Timing t;
  t.median_ms = ms[ms.size() / 2];
  t.p99_ms = ms[std::min(ms.size() - 1, static_cast<std::size_t>(0.99 * ms.size()))];
  t.min_ms = ms.front();
  return t;
}

template <typename F>
Timing Time(int repetitions, F&& solve) {
  for (int i = 0; i < std::max(5, repetitions / 20); ++i) solve();  // Warm-up: caches, clocks.
  std::vector<double> ms(repetitions), cpu(repetitions);
  for (int i = 0; i < repetitions; ++i) {
    const double cpu_start = ThreadCpuMs();
    const auto start = std::chrono::steady_clock::now();
    solve();
    ms[i] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    cpu[i] = ThreadCpuMs() - cpu_start;
  }
  Timing t = Percentiles(std::move(ms));
  std::nth_element(cpu.begin(), cpu.begin() + cpu.size() / 2, cpu.end());
  t.cpu_median_ms = cpu[cpu.size() / 2];
  return t;
}

template <int NX, int NU>
int ActiveBounds(const OcpQp<NX, NU>& qp, const OcpQpSolution<NX, NU>& s, double tol = 1e-6) {
  int n = 0;
  for (int k = 1; k <= qp.N; ++k) {
    n += ((s.x[k] - qp.x_lower[k]).array() < tol).count() + ((qp.x_upper[k] - s.x[k]).array() < tol).count();
    if (k - 1 < qp.N) {
      n += ((s.u[k - 1] - qp.u_lower[k - 1]).array() < tol).count() +
           ((qp.u_upper[k - 1] - s.u[k - 1]).array() < tol).count();
    }
  }
  return n;
}

#ifdef CMS_QP_HAVE_HDF5
// The standard problems and their solutions, for --dump.
std::vector<std::pair<std::string, cms::qp::OcpQpData>> g_dump_qps;
std::vector<cms::qp::OcpQpSolutionData> g_dump_solutions;
#endif

template <int NX>
void Run(int N, int repetitions, const Args& args) {
  constexpr int NU = 8;
  StandardProblemConfig config;
  config.horizon = N;
  const OcpQp<NX, NU> qp = cms::qp::MakeStandardProblem<NX>(config);
  RiccatiIpmSolver<NX, NU> solver(N);
  OcpQpSolution<NX, NU> solution(N);
  SolverStatus status = SolverStatus::kNotSolved;
  const Timing t = Time(repetitions, [&] { status = solver.Solve(qp, &solution); });
  std::printf("N=%d nx=%d nu=%d median_ms=%.3f p99_ms=%.3f iterations=%d\n", N, NX, NU, t.median_ms,
              t.p99_ms, solver.summary().iterations);
  std::printf("#   status=%s objective=%.9g active_bounds=%d of %d min_ms=%.3f cpu_median_ms=%.3f "
              "structured_stages=%d\n",
              cms::qp::ToString(status), solver.summary().objective, ActiveBounds(qp, solution),
              solver.summary().num_bounds, t.min_ms, t.cpu_median_ms, solver.summary().num_structured_stages);
  if (args.warm) {
    // The next RTI step: reference one stage later, x_0 where the plan put x_1, warm start from the
    // shifted solution (primal and primal-dual).
    StandardProblemConfig next_config = config;
    next_config.time_offset = config.steps_per_stage * config.sample_time;
    OcpQp<NX, NU> next = cms::qp::MakeStandardProblem<NX>(next_config);
    next.FixInitialState(solution.x[1]);
    OcpQpSolution<NX, NU> shifted = solution;
    shifted.ShiftOneStage();
    for (cms::qp::WarmStart mode : {cms::qp::WarmStart::kPrimal, cms::qp::WarmStart::kPrimalDual}) {
      SolverOptions options;
      options.warm_start = mode;
      RiccatiIpmSolver<NX, NU> warm_solver(N, options);
      OcpQpSolution<NX, NU> guess(N);
      const Timing tw = Time(repetitions, [&] {
        guess = shifted;
        status = warm_solver.Solve(next, &guess);
      });
      std::printf("#   warm_start=%s median_ms=%.3f p99_ms=%.3f iterations=%d status=%s\n",
                  cms::qp::ToString(mode), tw.median_ms, tw.p99_ms, warm_solver.summary().iterations,
                  cms::qp::ToString(status));
    }
  }
#ifdef CMS_QP_HAVE_HDF5
  if (!args.dump.empty()) {
    g_dump_qps.emplace_back("N" + std::to_string(N) + "_nx" + std::to_string(NX), cms::qp::ToData(qp));
    g_dump_solutions.push_back(cms::qp::ToData(solution, cms::qp::ToString(status)));
  }
#endif
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "times the structured QP solver on the standard problems (docs/qp.md)\n"
      "  cms_qp_bench [--repetitions=2000] [--long_repetitions=100] [--warm] [--dump=FILE.h5]");
  if (!cms::cli::ParseFlags("cms_qp_bench", &argc, &argv)) return cms::cli::kExitBadInput;
  if (FLAGS_repetitions < 1 || FLAGS_long_repetitions < 1) {
    std::fprintf(stderr, "cms_qp_bench: --repetitions and --long_repetitions must be >= 1\n");
    return cms::cli::kExitBadInput;
  }
  Args args;
  args.repetitions = FLAGS_repetitions;
  args.long_repetitions = FLAGS_long_repetitions;
  args.warm = FLAGS_warm;
  args.dump = FLAGS_dump;
#ifndef CMS_QP_HAVE_HDF5
  if (!args.dump.empty()) {
    std::fprintf(stderr, "cms_qp_bench: --dump needs the HDF5 export (not built)\n");
    return cms::cli::kExitBadInput;
  }
#endif
  Run<16>(60, args.repetitions, args);
  Run<22>(60, args.repetitions, args);
  Run<16>(1000, args.long_repetitions, args);
  Run<22>(1000, args.long_repetitions, args);
#ifdef CMS_QP_HAVE_HDF5
  if (!args.dump.empty()) {
    std::vector<const cms::qp::OcpQpSolutionData*> solutions;
    for (const auto& s : g_dump_solutions) solutions.push_back(&s);
    try {
      cms::qp::SaveOcpQps(args.dump, g_dump_qps, solutions);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cms_qp_bench: %s\n", e.what());
      return cms::cli::kExitFailed;
    }
    std::printf("# wrote %zu problems to %s (groups N60_nx16, N60_nx22, N1000_nx16, N1000_nx22)\n",
                g_dump_qps.size(), args.dump.c_str());
  }
#endif
  return 0;
}
