// The main of the Google Benchmark programs under the command-line contract (io/cli.h, docs/cli.md):
// Google Benchmark's own flags (--help lists them), --version, and exit code 2 with one line naming
// the argument for an unknown flag or a bad value (Google Benchmark itself would print two lines and
// exit 1).
#pragma once

#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>

#include "io/cli.h"

namespace cms::bench {

inline int BenchmarkMain(const char* program, int argc, char** argv) {
  if (cli::PrintVersionIfAsked(program, argc, argv)) return cli::kExitOk;
  // Initialize reports a bad value on stderr and leaves the argument in argv: keep its report quiet and
  // give ours. --help prints to stdout and exits 0 inside Initialize.
  std::fflush(stderr);
  const int saved_stderr = ::dup(2);
  const int null = ::open("/dev/null", O_WRONLY);
  if (saved_stderr >= 0 && null >= 0) ::dup2(null, 2);
  if (null >= 0) ::close(null);
  benchmark::Initialize(&argc, argv);
  std::fflush(stderr);
  if (saved_stderr >= 0) {
    ::dup2(saved_stderr, 2);
    ::close(saved_stderr);
  }
  if (argc > 1) {
    std::fprintf(stderr, "%s: unknown flag or bad value '%s' (see --help)\n", program, argv[1]);
    return cli::kExitBadInput;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return cli::kExitOk;
}

}  // namespace cms::bench
