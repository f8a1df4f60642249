// Speed of the model core (targets on the 2-core machine: y + Jacobian <= 5 us, one AM stage
// of m = 4 sub-steps with its Jacobian <= 25 us). Run: build/bin/cms_core_bench
//   --benchmark_repetitions=20 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <random>

#include "core/kinematics.h"
#include "core/vibration.h"
#include "experiments/bench/bench_main.h"

namespace cms {
namespace {

void RandomArgs(VecX* x, VecU* u) {
  const CmsParameters p = DefaultParameters();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < kNumAxes; ++i) {
    (*x)[i] = p.q_neutral[i] + 0.2 * unit(rng);
    (*x)[kNumAxes + i] = 0.5 * p.limits.v_max[i] * unit(rng);
    (*u)[i] = 0.5 * p.limits.u_max[i] * unit(rng);
  }
}

void BM_InertialOutput(benchmark::State& state) {
  const CmsParameters p = DefaultParameters();
  VecX x;
  VecU u;
  RandomArgs(&x, &u);
  for (auto _ : state) {
    VecY y = InertialOutput(p, x, u);
    benchmark::DoNotOptimize(y);
  }
}
BENCHMARK(BM_InertialOutput);

void BM_InertialOutputWithJacobian(benchmark::State& state) {
  const CmsParameters p = DefaultParameters();
  VecX x;
  VecU u;
  RandomArgs(&x, &u);
  OutputJacobian J;
  for (auto _ : state) {
    VecY y = InertialOutputWithJacobian(p, x, u, &J);
    benchmark::DoNotOptimize(y);
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_InertialOutputWithJacobian);

void BM_AugmentedStageWithJacobian(benchmark::State& state) {
  const CmsParameters p = DefaultParameters();
  const AugmentedModel am(p, static_cast<int>(state.range(0)));
  VecX x;
  VecU u;
  RandomArgs(&x, &u);
  VecXAug xa = VecXAug::Zero();
  xa.head<kNx>() = x;
  VecXAug next;
  StageJacobian d_next;
  VecY y;
  AugOutputJacobian d_y;
  for (auto _ : state) {
    am.Stage(xa, u, &next, &d_next, &y, &d_y);
    benchmark::DoNotOptimize(next);
    benchmark::DoNotOptimize(d_next);
    benchmark::DoNotOptimize(d_y);
  }
}
BENCHMARK(BM_AugmentedStageWithJacobian)->Arg(4)->Arg(1);

}  // namespace
}  // namespace cms

int main(int argc, char** argv) { return cms::bench::BenchmarkMain("cms_core_bench", argc, argv); }
