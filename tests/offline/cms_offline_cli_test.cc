// cms_offline as a user runs it: exit codes 0 / 1 / 2, messages naming the file, the output file.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <memory>
#include <string>

#include "io/recording.h"
#include "io/trajectory.h"
#include "offline/offline_solver.h"
#include "tests/offline/offline_test_util.h"

namespace cms {
namespace {

using offline_testing::ScratchPath;
using offline_testing::ShortPulse;

struct CliRun {
  int exit_code;
  std::string output;  // stdout and stderr
};

CliRun RunOffline(const std::string& args) {
  const std::string command = std::string(CMS_OFFLINE_BIN) + " " + args + " 2>&1";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  std::string output;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe.get())) > 0)
    output.append(buffer.data(), n);
  const int status = pclose(pipe.release());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

class CmsOfflineCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    reference_ = ScratchPath("cli_ref.h5");
    WriteRecording(ShortPulse(SignalChannel::kFx, SignalShape::kPulse, 2.0, 1.0), reference_);
    out_ = ScratchPath("cli_sol.h5");
  }
  void TearDown() override {
    std::remove(reference_.c_str());
    std::remove(out_.c_str());
  }
  std::string reference_, out_;
};

TEST_F(CmsOfflineCliTest, SolvesWritesTheTrajectoryAndPrintsTheTable) {
  const CliRun run = RunOffline("--reference=" + reference_ + " --out=" + out_);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("omega_z"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("iter    0"), std::string::npos) << run.output;  // progress
  const Trajectory t = ReadTrajectory(out_);
  EXPECT_EQ(t.model, "SM");
  EXPECT_EQ(t.status, "solved");
  EXPECT_DOUBLE_EQ(t.stage_time, 0.048);
  EXPECT_GT(t.numeric_attributes.at("iterations"), 0);
  EXPECT_TRUE(t.numeric_attributes.count("rms_f_x"));
  EXPECT_TRUE(t.numeric_attributes.count("wall_time"));
  // Warm start from it, AM file for an SM run is refused, and the length must match.
  const CliRun warm =
      RunOffline("--reference=" + reference_ + " --out=" + out_ + "2 --warm_start=" + out_);
  EXPECT_EQ(warm.exit_code, 0) << warm.output;
  const CliRun wrong_model = RunOffline("--reference=" + reference_ + " --out=" + out_ +
                                        "2 --model=am --warm_start=" + out_);
  EXPECT_EQ(wrong_model.exit_code, 2) << wrong_model.output;
  EXPECT_NE(wrong_model.output.find(out_), std::string::npos) << wrong_model.output;
  const CliRun wrong_length = RunOffline("--reference=" + reference_ + " --out=" + out_ +
                                         "2 --stage_steps=2 --warm_start=" + out_);
  EXPECT_EQ(wrong_length.exit_code, 2) << wrong_length.output;
  std::remove((out_ + "2").c_str());
}

TEST_F(CmsOfflineCliTest, OnlineStartKeepsTheLowerObjectiveAndSaysWhichStartItCameFrom) {
  const CliRun run = RunOffline("--reference=" + reference_ + " --out=" + out_ + " --online_start --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("kept: "), std::string::npos) << run.output;
  const Trajectory t = ReadTrajectory(out_);
  const double first = t.numeric_attributes.at("objective_first_start");
  const double online = t.numeric_attributes.at("objective_online_start");
  const std::string start = t.string_attributes.at("start");
  EXPECT_TRUE(start == "first" || start == "online") << start;
  EXPECT_DOUBLE_EQ(t.objective, start == "online" ? online : first);
  EXPECT_LE(t.objective, std::min(first, online));
  EXPECT_EQ(t.string_attributes.at("status_first_start"), "solved");
  EXPECT_EQ(t.string_attributes.at("status_online_start"), "solved");
  // Without the flag the file says nothing about starts.
  ASSERT_EQ(RunOffline("--reference=" + reference_ + " --out=" + out_ + " --quiet").exit_code, 0);
  EXPECT_EQ(ReadTrajectory(out_).string_attributes.count("start"), 0u);
}

TEST_F(CmsOfflineCliTest, OnlineStartRefusesAReferenceNotSampledAtTheControlPeriod) {
  Recording coarse = ShortPulse(SignalChannel::kFx, SignalShape::kPulse, 2.0, 1.0);
  Recording every_other;
  every_other.sample_time = 2.0 * coarse.sample_time;
  const int n = static_cast<int>(coarse.time.size()) / 2;
  every_other.time.resize(n);
  every_other.specific_force.resize(n, 3);
  every_other.angular_velocity.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    every_other.time(i) = coarse.time(2 * i);
    every_other.specific_force.row(i) = coarse.specific_force.row(2 * i);
    every_other.angular_velocity.row(i) = coarse.angular_velocity.row(2 * i);
  }
  WriteRecording(every_other, reference_);
  // Solvable alone (the stage reference interpolates), refused with the online start.
  EXPECT_EQ(RunOffline("--reference=" + reference_ + " --out=" + out_ + " --quiet").exit_code, 0);
  const CliRun run = RunOffline("--reference=" + reference_ + " --out=" + out_ + " --online_start --quiet");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find(reference_), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("--online_start needs the reference sampled at"), std::string::npos) << run.output;
}

TEST_F(CmsOfflineCliTest, EndHoldSolvesTheReferenceWithItsLastSampleHeld) {
  const CliRun plain = RunOffline("--reference=" + reference_ + " --out=" + out_ + " --quiet");
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const Trajectory without = ReadTrajectory(out_);
  EXPECT_EQ(without.numeric_attributes.at("end_hold"), 0.0);
  const CliRun held = RunOffline("--reference=" + reference_ + " --out=" + out_ + " --end_hold=0.96 --quiet");
  ASSERT_EQ(held.exit_code, 0) << held.output;
  const Trajectory with = ReadTrajectory(out_);
  // 0.96 s = 80 samples = 20 stages of 48 ms more, whose reference is the last sample's.
  ASSERT_EQ(with.time.size(), without.time.size() + 20);
  EXPECT_DOUBLE_EQ(with.numeric_attributes.at("end_hold"), 0.96);
  const Eigen::Index last = without.time.size() - 1;
  for (Eigen::Index k = last; k < with.time.size(); ++k) {
    EXPECT_LE((with.y_reference.row(k) - without.y_reference.row(last)).cwiseAbs().maxCoeff(), 1e-12) << k;
  }
  EXPECT_EQ(RunOffline("--reference=" + reference_ + " --out=" + out_ + " --end_hold=-1").exit_code, 2);
}

TEST_F(CmsOfflineCliTest, NotConvergedWritesTheFileAndExitsOne) {
  const CliRun run =
      RunOffline("--reference=" + reference_ + " --out=" + out_ + " --max_iter=2 --quiet");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  const Trajectory t = ReadTrajectory(out_);
  EXPECT_EQ(t.status, "max_iterations");
}

TEST_F(CmsOfflineCliTest, BadInputExitsTwoNamingTheFileOrFlag) {
  Recording short_ref = ShortPulse(SignalChannel::kFx, SignalShape::kPulse, 2.0, 1.0);
  short_ref.time.conservativeResize(3);
  short_ref.specific_force.conservativeResize(3, 3);
  short_ref.angular_velocity.conservativeResize(3, 3);
  const std::string short_path = ScratchPath("cli_short.h5");
  WriteRecording(short_ref, short_path);
  CliRun run = RunOffline("--reference=" + short_path + " --out=" + out_);
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find(short_path), std::string::npos) << run.output;
  std::remove(short_path.c_str());

  Recording odd = ShortPulse(SignalChannel::kFx, SignalShape::kPulse, 2.0, 1.0);
  odd.sample_time = 0.01;
  for (Eigen::Index i = 0; i < odd.time.size(); ++i) odd.time[i] = i * 0.01;
  const std::string odd_path = ScratchPath("cli_odd.h5");
  WriteRecording(odd, odd_path);
  run = RunOffline("--reference=" + odd_path + " --out=" + out_);
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("not an integer multiple"), std::string::npos) << run.output;
  std::remove(odd_path.c_str());

  run = RunOffline("--reference=/nonexistent/ref.h5 --out=" + out_);
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("/nonexistent/ref.h5"), std::string::npos) << run.output;
  run = RunOffline("--reference=" + reference_ + " --out=" + out_ + " --model=xm");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("--model"), std::string::npos) << run.output;
  run = RunOffline("--reference=" + reference_ + " --out=" + out_ + " --no_such_flag=1");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  run = RunOffline("--reference=" + reference_ + " --out=" + out_ +
                   " --warm_start=/nonexistent/w.h5");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("/nonexistent/w.h5"), std::string::npos) << run.output;
}

}  // namespace
}  // namespace cms
