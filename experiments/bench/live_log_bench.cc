// Speed of the live logger (docs/live.md, "The logger"): the latency of Push() on the real-time thread
// while the writer thread drains and writes, and the writer's throughput from Push to a closed file.
// Run: build/bin/cms_live_log_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//   (files go to $TMPDIR or /tmp and are removed)
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "experiments/bench/bench_main.h"
#include "online/live/live_log.h"

namespace cms::live {
namespace {

using Clock = std::chrono::steady_clock;

std::string BenchPath(const char* name) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir != nullptr ? dir : "/tmp") + "/cms_live_log_bench_" + std::to_string(::getpid()) +
         "_" + name + ".h5";
}

LiveRecord SomeRecord(int i) {
  static std::mt19937 rng(1);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  LiveRecord r;
  r.time = 0.012 * i;
  r.ipoc = static_cast<std::uint64_t>(i);
  for (int k = 0; k < kNumAxes; ++k) {
    r.q(k) = unit(rng);
    r.v(k) = unit(rng);
    r.u(k) = unit(rng);
  }
  for (int k = 0; k < kNy; ++k) r.y_model(k) = r.y_reference(k) = unit(rng);
  r.transition_reason = i % 1000 == 0;
  return r;
}

double Percentile(std::vector<double>* samples, double fraction) {
  const size_t k = std::min(samples->size() - 1, static_cast<size_t>(fraction * samples->size()));
  std::nth_element(samples->begin(), samples->begin() + static_cast<std::ptrdiff_t>(k), samples->end());
  return (*samples)[k];
}

// Push() latency, one Push every `spacing` microseconds (busy-waited, so the writer thread keeps up
// and every push finds room) while the writer appends and flushes every 0.1 s. Counters: median,
// p99, p99.9 and max of the per-push latency in nanoseconds, and the losses (expected 0).
void BM_PushLatency(benchmark::State& state) {
  constexpr int kPushes = 50000;
  const auto spacing = std::chrono::microseconds(state.range(0));
  std::vector<LiveRecord> records;
  for (int i = 0; i < kPushes; ++i) records.push_back(SomeRecord(i));
  std::vector<double> latency_ns(kPushes);
  std::uint64_t lost = 0;
  for (auto _ : state) {
    LiveLogOptions options;
    options.path = BenchPath("latency");
    options.flush_interval_s = 0.1;
    LiveLogger logger(options);
    Clock::time_point next = Clock::now();
    for (int i = 0; i < kPushes; ++i) {
      next += spacing;
      while (Clock::now() < next) {
      }
      const Clock::time_point t0 = Clock::now();
      const bool pushed = logger.Push(records[i]);
      const Clock::time_point t1 = Clock::now();
      benchmark::DoNotOptimize(pushed);
      latency_ns[i] = std::chrono::duration<double, std::nano>(t1 - t0).count();
    }
    logger.Close("completed");
    lost += logger.records_lost();
    std::remove(options.path.c_str());
  }
  state.counters["median_ns"] = Percentile(&latency_ns, 0.5);
  state.counters["p99_ns"] = Percentile(&latency_ns, 0.99);
  state.counters["p999_ns"] = Percentile(&latency_ns, 0.999);
  state.counters["max_ns"] = *std::max_element(latency_ns.begin(), latency_ns.end());
  state.counters["lost"] = static_cast<double>(lost);
}
BENCHMARK(BM_PushLatency)->Arg(20)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

// The writer's throughput: 10^5 records pushed as fast as the ring takes them (the producer yields
// when it is full), from the logger's construction to a closed file. items_per_second is records/s.
void BM_WriterThroughput(benchmark::State& state) {
  constexpr int kRecords = 100000;
  std::vector<LiveRecord> records;
  for (int i = 0; i < kRecords; ++i) records.push_back(SomeRecord(i));
  for (auto _ : state) {
    LiveLogOptions options;
    options.path = BenchPath("throughput");
    options.chunk_rows = static_cast<std::size_t>(state.range(0));
    LiveLogger logger(options);
    for (int i = 0; i < kRecords; ++i) {
      while (!logger.Push(records[i])) std::this_thread::yield();
    }
    logger.Close("completed");
    std::remove(options.path.c_str());
  }
  state.SetItemsProcessed(state.iterations() * kRecords);
}
BENCHMARK(BM_WriterThroughput)->Arg(256)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace cms::live

int main(int argc, char** argv) { return cms::bench::BenchmarkMain("cms_live_log_bench", argc, argv); }
