// The command-line contract of every program (io/cli.h, docs/cli.md): --help exits 0 with the usage on
// stdout, --version prints the project's version and exits 0, an unknown flag, a bad value and a stray
// argument exit 2 with one line on stderr naming it; and --progress=false silences the progress line of
// cms_offline and cms_online on a short reference.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_programs.h"

namespace cms {
namespace {

struct ProgramRun {
  int exit_code = -1;  // -1 if the program did not exit normally
  std::string out, err;
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Runs `'path' arguments` through the shell, stdout and stderr apart, stdin from /dev/null.
ProgramRun RunProgram(const std::string& path, const std::string& arguments) {
  const std::string base = ::testing::TempDir() + "cli_contract_" + std::to_string(::getpid());
  const std::string command = "'" + path + "' " + arguments + " </dev/null >'" + base + ".out' 2>'" + base + ".err'";
  const int status = std::system(command.c_str());
  ProgramRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = ReadFile(base + ".out");
  run.err = ReadFile(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return run;
}

int Lines(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

std::string PathOf(const std::string& name) {
  for (const testing::ProgramPath& p : testing::kPrograms) {
    if (name == p.name) return p.path;
  }
  return "";
}

// A bad value of each program, with what its message must name. The values are refused before any work
// (flag parsing or the first check of the flags).
struct BadValue {
  std::string arguments;
  std::string named;
};
const std::map<std::string, std::vector<BadValue>>& BadValues() {
  static const std::map<std::string, std::vector<BadValue>> table = {
      {"cms_model", {{"--jacobian=maybe", "--jacobian"}, {"--q=1,2", "--q"}}},
      {"cms_signal", {{"--amplitude=big", "--amplitude"}, {"--shape=square --channel=f_x --amplitude=1 --duration=1 "
                                                           "--out=/tmp/x.h5", "--shape"}}},
      {"cms_offline", {{"--tol=abc", "--tol"}, {"--reference=a.h5 --out=b.h5 --model=xm", "--model"}}},
      {"cms_online", {{"--progress=maybe", "--progress"}, {"--out=/tmp/x.h5 --fault=nothing@1", "nothing"}}},
      {"cms_compare", {{"--measurement_shift=abc", "--measurement_shift"},
                       {"--run=a.h5 --offline=b.h5 --measurement_shift=-1", "--measurement_shift"}}},
      {"cms_live", {{"--robot_port=abc", "--robot_port"}, {"--robot_port=70000 --reference=a.h5", "--robot_port"}}},
      {"cms_robot_sim", {{"--duration=abc", "--duration"}, {"--duration=-1", "--duration"}}},
      {"cms_vehicle_sim", {{"--start_delay=abc", "--start_delay"}, {"--silence_at=x", "--silence_at"}}},
      {"cms_identify", {{"--max_delay=abc", "--max_delay"}, {"--run=a.h5 --max_delay=-1", "--max_delay"}}},
      {"cms_table5", {{"--quick=maybe", "--quick"}}},
      {"cms_warm_start_study", {{"--models=xm", "--models"}}},
      {"cms_gap_study", {{"--list=maybe", "--list"}}},
      {"cms_identify_mismatch", {{"--quick=maybe", "--quick"}}},
      {"make_long_reference", {{"--duration=abc", "--duration"}, {"--duration=-5 --out=/tmp/x.h5", "--duration"}}},
      {"offline_dual_profile", {{"--max_iter=abc", "--max_iter"}, {"--reference=a.h5 --model=xm", "--model"}}},
      {"cms_qp_bench", {{"--repetitions=abc", "--repetitions"}, {"--repetitions=0", "--repetitions"}}},
      {"cms_core_bench", {{"--benchmark_repetitions=abc", "--benchmark_repetitions"}}},
      {"cms_live_log_bench", {{"--benchmark_repetitions=abc", "--benchmark_repetitions"}}},
  };
  return table;
}

class ProgramContract : public ::testing::TestWithParam<testing::ProgramPath> {};

TEST_P(ProgramContract, HelpExitsZeroWithTheUsageOnStdout) {
  const ProgramRun run = RunProgram(GetParam().path, "--help");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_GE(Lines(run.out), 2) << run.out;
  EXPECT_EQ(run.err, "");
  if (std::string(GetParam().name).find("_bench") == std::string::npos ||
      std::string(GetParam().name) == "cms_qp_bench") {
    // Ours (io/cli.h): the usage and the program's own flags; Google Benchmark's programs print theirs.
    EXPECT_NE(run.out.find("Flags:"), std::string::npos) << run.out;
    EXPECT_NE(run.out.find("--version"), std::string::npos) << run.out;
    EXPECT_EQ(run.out.find("Warning: SetUsageMessage() never called"), std::string::npos) << run.out;
  }
}

TEST_P(ProgramContract, VersionPrintsTheProjectVersion) {
  const ProgramRun run = RunProgram(GetParam().path, "--version");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out, std::string(GetParam().name) + " " + CMS_VERSION + "\n");
  EXPECT_EQ(run.err, "");
}

TEST_P(ProgramContract, UnknownFlagExitsTwoWithOneLineNamingIt) {
  const ProgramRun run = RunProgram(GetParam().path, "--no_such_flag_of_cms=1");
  EXPECT_EQ(run.exit_code, 2) << run.out << run.err;
  EXPECT_EQ(Lines(run.err), 1) << run.err;
  EXPECT_NE(run.err.find("--no_such_flag_of_cms"), std::string::npos) << run.err;
  EXPECT_EQ(run.out, "");
}

TEST_P(ProgramContract, StrayArgumentExitsTwoWithOneLineNamingIt) {
  const ProgramRun run = RunProgram(GetParam().path, "stray_argument_of_cms");
  EXPECT_EQ(run.exit_code, 2) << run.out << run.err;
  EXPECT_EQ(Lines(run.err), 1) << run.err;
  EXPECT_NE(run.err.find("stray_argument_of_cms"), std::string::npos) << run.err;
}

TEST_P(ProgramContract, BadValueExitsTwoWithOneLineNamingTheFlag) {
  const auto it = BadValues().find(GetParam().name);
  ASSERT_NE(it, BadValues().end()) << GetParam().name
                                   << " has no bad-value case: add one to BadValues() in tests/cli/cli_contract_test.cc";
  for (const BadValue& bad : it->second) {
    const ProgramRun run = RunProgram(GetParam().path, bad.arguments);
    EXPECT_EQ(run.exit_code, 2) << bad.arguments << "\n" << run.out << run.err;
    EXPECT_EQ(Lines(run.err), 1) << bad.arguments << "\n" << run.err;
    EXPECT_NE(run.err.find(bad.named), std::string::npos) << bad.arguments << "\n" << run.err;
  }
}

std::string ParamName(const ::testing::TestParamInfo<testing::ProgramPath>& info) { return info.param.name; }

INSTANTIATE_TEST_SUITE_P(EveryProgram, ProgramContract, ::testing::ValuesIn(testing::kPrograms), ParamName);

TEST(CliContract, TheProgramsAreAllThere) {
  for (const char* name : {"cms_model", "cms_signal", "cms_offline", "cms_online", "cms_compare", "cms_live",
                           "cms_robot_sim", "cms_vehicle_sim", "cms_identify", "cms_table5", "cms_warm_start_study",
                           "cms_identify_mismatch", "make_long_reference", "offline_dual_profile", "cms_qp_bench"}) {
    EXPECT_NE(PathOf(name), "") << name;
  }
}

// --progress: cms_offline and cms_online print a progress line on stderr by default (at least the first and
// the last, however short the work) and nothing with --progress=false.
class ProgressFlag : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = ::testing::TempDir() + "cli_progress_" + std::to_string(::getpid());
    reference_ = base_ + "_ref.h5";
    const ProgramRun signal = RunProgram(PathOf("cms_signal"), "--shape=doublet --channel=f_y --amplitude=2 --duration=1 "
                                                        "--lead_in=0.5 --tail=0.5 --out=" + reference_);
    ASSERT_EQ(signal.exit_code, 0) << signal.err;
  }
  void TearDown() override {
    for (const char* suffix : {"_ref.h5", "_out.h5"}) std::remove((base_ + suffix).c_str());
  }
  std::string base_, reference_;
};

TEST_F(ProgressFlag, SilencesCmsOffline) {
  const std::string args = "--reference=" + reference_ + " --out=" + base_ + "_out.h5";
  const ProgramRun loud = RunProgram(PathOf("cms_offline"), args);
  ASSERT_EQ(loud.exit_code, 0) << loud.err;
  EXPECT_NE(loud.err.find("cms_offline: iter    0"), std::string::npos) << loud.err;
  const ProgramRun quiet = RunProgram(PathOf("cms_offline"), args + " --progress=false");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
  EXPECT_NE(quiet.out.find("status solved"), std::string::npos) << quiet.out;  // the summary stays
  const ProgramRun noprogress = RunProgram(PathOf("cms_offline"), args + " --noprogress");
  EXPECT_EQ(noprogress.exit_code, 0) << noprogress.err;
  EXPECT_EQ(noprogress.err, "");
}

TEST_F(ProgressFlag, SilencesCmsOnline) {
  const std::string args = "--reference=" + reference_ + " --out=" + base_ + "_out.h5";
  const ProgramRun loud = RunProgram(PathOf("cms_online"), args);
  ASSERT_EQ(loud.exit_code, 0) << loud.err;
  EXPECT_NE(loud.err.find("cms_online: step "), std::string::npos) << loud.err;
  const ProgramRun quiet = RunProgram(PathOf("cms_online"), args + " --progress=false");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
  EXPECT_NE(quiet.out.find("mean stage cost"), std::string::npos) << quiet.out;
}

}  // namespace
}  // namespace cms
