// The command-line contract shared by the programs (docs/cli.md): flags through gflags; --help and
// --version exit 0; exit 0 success, 1 the job failed, 2 bad input of any kind (unknown flags included),
// always with a one-line message on stderr naming the flag or file; a progress line on stderr for long
// work that --progress=false silences.
// gflags itself exits with code 1 on an unknown flag, an unparsable value and even after --help, and 1
// means "the job failed" in this project, so the arguments are checked against the registered flags
// first and --help / --version are answered here.
#pragma once

#include <chrono>

namespace cms::cli {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;    // the job failed: no convergence, a fault stop, a limit exceeded
constexpr int kExitBadInput = 2;  // bad input of any kind

// The project's version, CMake's project(VERSION), e.g. "0.1.0".
const char* Version();

// The command line of a program, in this order:
// - --help (also -h, --helpshort): gflags' usage message (gflags::SetUsageMessage, set it before) and
//   the program's own flags with their defaults on stdout, then exit(0); --helpfull lists the flags of
//   the libraries too.
// - --version: "program version" on stdout, then exit(0).
// - every argument is checked against the flags gflags knows (--name=value, --name value, and --name /
//   --noname for booleans; int32, uint32, int64, uint64 and double values must parse whole and be
//   finite, booleans be true/false/1/0/yes/no); positional arguments are refused.
// - gflags parses them.
// On bad input prints one line "program: message" to stderr and returns false; the caller exits with
// kExitBadInput.
bool ParseFlags(const char* program, int* argc, char*** argv);

// For programs whose flags another parser reads (Google Benchmark's): true if argv holds --version,
// after printing "program version" on stdout; the caller exits with kExitOk.
bool PrintVersionIfAsked(const char* program, int argc, char** argv);

// --progress (default true). Defined in cli_progress.cc, so that only the programs that report progress
// have the flag.
bool ProgressEnabled();

// A progress line on stderr, "program: text", at most once per interval:
//   cms::cli::Progress progress("cms_online");
//   if (progress.Due(step == total)) progress.Print("step %d/%d", step, total);
// Disabled by --progress=false (or by the constructor's `enabled`).
class Progress {
 public:
  explicit Progress(const char* program, double interval_s = 1.0);
  Progress(const char* program, bool enabled, double interval_s);

  bool enabled() const { return enabled_; }
  // True if enabled and `interval_s` has passed since the last due line (the first one counts from
  // construction), or if enabled and `force`; the interval restarts.
  bool Due(bool force = false);
  // Prints "program: " + the formatted text + "\n" on stderr if enabled.
  void Print(const char* format, ...) const __attribute__((format(printf, 2, 3)));
  // Seconds since construction.
  double Elapsed() const;

 private:
  using Clock = std::chrono::steady_clock;
  const char* program_;
  bool enabled_;
  double interval_s_;
  Clock::time_point start_, last_;
};

}  // namespace cms::cli
