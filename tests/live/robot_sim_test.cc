// cms_robot_sim against a tiny in-test controller on 127.0.0.1 (docs/live.md): a normal session ends
// with exit 0 and a log of the right rows; a controller that stops answering makes the robot stop after
// --max_late late answers with exit 1; answers from another port are dropped; bad input exits 2.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>

#include "core/parameters.h"
#include "io/h5_util.h"
#include "io/trajectory.h"
#include "online/live/rsi_protocol.h"
#include "online/live/udp_socket.h"
#include "tests/common/run_command.h"

namespace cms::live {
namespace {

constexpr double kSampleTime = 0.012;

std::string BinDir() {
  if (const char* dir = std::getenv("CMS_BIN_DIR")) return dir;
  char path[PATH_MAX] = {0};
  const ssize_t n = ::readlink("/proc/self/exe", path, sizeof(path) - 1);
  std::string exe(path, n > 0 ? n : 0);
  return exe.substr(0, exe.rfind('/')) + "/../bin";  // build/tests/x -> build/bin
}

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/robot_sim_test_" + std::to_string(::getpid()) + "_" + name;
}

// Answers every <Rob> datagram with a correction of A1 that grows by `a1_step` degrees per answer
// (0: zero corrections), until `answers` datagrams were answered (then it keeps receiving and stays
// silent) or it is stopped; from a second socket if `from_other_port`.
class Responder {
 public:
  Responder(long answers, bool from_other_port, double a1_step = 0.0)
      : answers_(answers), from_other_port_(from_other_port), a1_step_(a1_step) {
    socket_.Open(UdpAddress::Parse("127.0.0.1", 0));
    other_.Open(UdpAddress::Parse("127.0.0.1", 0));
    thread_ = std::thread([this] { Run(); });
  }
  ~Responder() {
    stop_ = true;
    thread_.join();
  }
  int port() const { return socket_.local_port(); }
  long received() const { return received_; }
  long bad() const { return bad_; }

 private:
  void Run() {
    RsiParser parser;
    char in[kMaxDatagramSize + 1], out[kMaxDatagramSize + 1];
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (!stop_ && std::chrono::steady_clock::now() < deadline) {
      std::size_t size = 0;
      UdpAddress from;
      if (socket_.Receive(in, sizeof(in), &size, &from, 0.05) != UdpReceiveStatus::kDatagram) continue;
      ++received_;
      RobotDatagram robot;
      if (parser.ParseRobot(in, size, &robot) != RsiParseStatus::kOk) {
        ++bad_;
        continue;
      }
      if (received_ > answers_) continue;
      CorrectionDatagram answer;
      answer.ipoc = robot.ipoc;
      answer.correction[1] = a1_step_ * received_;
      const int n = FormatCorrection(answer, out, sizeof(out));
      (from_other_port_ ? other_ : socket_).Send(out, n, from);
    }
  }

  long answers_;
  bool from_other_port_;
  double a1_step_;
  UdpSocket socket_, other_;
  std::atomic<bool> stop_{false};
  std::atomic<long> received_{0}, bad_{0};
  std::thread thread_;
};

TEST(RobotSimTest, SessionWithZeroCorrectionsEndsNormally) {
  Responder responder(1000000, false);
  const std::string log = TempPath("normal.h5");
  const auto start = std::chrono::steady_clock::now();
  const cms::testing::CommandResult result = cms::testing::RunProgram(
      BinDir() + "/cms_robot_sim",
      "--controller_port=" + std::to_string(responder.port()) + " --duration=1 --log=" + log);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_GE(elapsed, 0.95);  // real time: one datagram per t_s
  const long rows = std::lround(std::ceil(1.0 / kSampleTime));  // 84
  const Trajectory trajectory = ReadTrajectory(log);
  ASSERT_EQ(trajectory.time.size(), rows);
  EXPECT_EQ(trajectory.status, "completed");
  EXPECT_EQ(trajectory.y_measured.rows(), rows);
  EXPECT_NEAR(trajectory.time(rows - 1), (rows - 1) * kSampleTime, 1e-12);
  EXPECT_EQ(responder.received(), rows);
  EXPECT_EQ(responder.bad(), 0);
  // Zero corrections: the robot stays at x_neutral; the ideal plant's IMU reads the rest value.
  const CmsParameters params = DefaultParameters();
  for (long i = 0; i < rows; ++i) {
    EXPECT_LT((trajectory.q.row(i).transpose() - params.q_neutral).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_NEAR(trajectory.y_model(rows - 1, 2), -9.81, 1e-6);
  H5::H5File file = h5::OpenForReading(log);
  const Eigen::VectorXd ipoc = h5::ReadVector(file, "robot/ipoc", rows);
  const Eigen::VectorXd late = h5::ReadVector(file, "robot/late", rows);
  for (long i = 1; i < rows; ++i) EXPECT_EQ(ipoc(i) - ipoc(i - 1), 12.0);  // ms, as a KUKA counts
  // An answer is late only if this loaded machine delayed the responder by a whole cycle.
  EXPECT_LE(late.sum(), rows / 10.0);
  EXPECT_EQ(h5::ReadDoubleAttribute(file.openGroup("robot"), "limit_violations"), 0.0);
  std::remove(log.c_str());
}

TEST(RobotSimTest, StopsWithExitOneWhenTheAnswersStop) {
  constexpr long kAnswered = 25;
  constexpr int kMaxLate = 10;
  Responder responder(kAnswered, false);
  const std::string log = TempPath("late.h5");
  const auto start = std::chrono::steady_clock::now();
  const cms::testing::CommandResult result = cms::testing::RunProgram(
      BinDir() + "/cms_robot_sim", "--controller_port=" + std::to_string(responder.port()) +
                                        " --duration=20 --max_late=" + std::to_string(kMaxLate) +
                                        " --log=" + log);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(result.exit_code, 1) << result.output;
  EXPECT_LT(elapsed, 5.0);  // ~35 cycles = 0.42 s, not the 20 s asked for
  const Trajectory trajectory = ReadTrajectory(log);
  EXPECT_EQ(trajectory.status, "stopped_late");
  // It stops kMaxLate cycles after the last answer, or a little earlier if the last answers were late.
  EXPECT_GE(trajectory.time.size(), kAnswered + kMaxLate - 3);
  EXPECT_LE(trajectory.time.size(), kAnswered + kMaxLate);
  H5::H5File file = h5::OpenForReading(log);
  const Eigen::VectorXd late = h5::ReadVector(file, "robot/late");
  const Eigen::VectorXd delay = h5::ReadVector(file, "robot/delay");
  EXPECT_EQ(late.tail(kMaxLate).sum(), kMaxLate);
  EXPECT_GE(delay(delay.size() - 1), kMaxLate);
  std::remove(log.c_str());
}

TEST(RobotSimTest, AnswersFromAnotherPortAreDroppedAndCounted) {
  Responder responder(1000000, true);
  const std::string log = TempPath("foreign.h5");
  const cms::testing::CommandResult result = cms::testing::RunProgram(
      BinDir() + "/cms_robot_sim",
      "--controller_port=" + std::to_string(responder.port()) + " --duration=5 --max_late=5 --log=" + log);
  ASSERT_EQ(result.exit_code, 1) << result.output;
  H5::H5File file = h5::OpenForReading(log);
  EXPECT_GE(h5::ReadDoubleAttribute(file.openGroup("robot"), "foreign"), 4.0);
  EXPECT_EQ(h5::ReadDoubleAttribute(file.openGroup("robot"), "late"), 5.0);
  std::remove(log.c_str());
}

TEST(RobotSimTest, RobotSideLimitCheckFlagsATooFastCorrection) {
  // 2 degrees per 12 ms on A1 is 2.9 rad/s, above its 1.18 rad/s of Table II.
  Responder responder(1000000, false, 2.0);
  const std::string log = TempPath("fast.h5");
  const cms::testing::CommandResult result = cms::testing::RunProgram(
      BinDir() + "/cms_robot_sim",
      "--controller_port=" + std::to_string(responder.port()) + " --duration=0.3 --log=" + log);
  ASSERT_EQ(result.exit_code, 1) << result.output;
  EXPECT_NE(result.output.find("velocity"), std::string::npos) << result.output;
  H5::H5File file = h5::OpenForReading(log);
  EXPECT_GE(h5::ReadDoubleAttribute(file.openGroup("robot"), "limit_violations"), 10.0);
  std::remove(log.c_str());
}

TEST(RobotSimTest, SigintEndsTheSessionWithTheLogWritten) {
  Responder responder(1000000, false);
  const std::string log = TempPath("sigint.h5");
  // timeout(1) sends SIGINT after 0.6 s and, with --preserve-status, exits with the program's status.
  const cms::testing::CommandResult result = cms::testing::RunProgram(
      "timeout", "--preserve-status -s INT 0.6 '" + BinDir() + "/cms_robot_sim' --controller_port=" +
                     std::to_string(responder.port()) + " --duration=30 --log=" + log);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const Trajectory trajectory = ReadTrajectory(log);
  EXPECT_EQ(trajectory.status, "interrupted");
  EXPECT_GT(trajectory.time.size(), 10);
  EXPECT_LT(trajectory.time.size(), 30.0 / kSampleTime / 2);
  std::remove(log.c_str());
}

TEST(RobotSimTest, ItsOwnStallPausesRobotTimeInsteadOfCountingLateAnswers) {
  // SIGSTOP for 0.3 s (25 cycles) mid-session: without the pause the robot would send the missed cycles
  // back to back, each with no time left for its answer, and stop after --max_late=5 of them.
  Responder responder(1000000, false);
  const std::string log = TempPath("stall.h5"), script = TempPath("stall.sh");
  {
    std::FILE* f = std::fopen(script.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fprintf(f,
                 "'%s/cms_robot_sim' --controller_port=%d --duration=1.5 --max_late=5 --log='%s' & p=$!\n"
                 "sleep 0.4; kill -STOP $p; sleep 0.3; kill -CONT $p; wait $p\n",
                 BinDir().c_str(), responder.port(), log.c_str());
    std::fclose(f);
  }
  const cms::testing::CommandResult result = cms::testing::RunProgram("bash", "'" + script + "'");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  H5::H5File file = h5::OpenForReading(log);
  const H5::Group robot = file.openGroup("robot");
  EXPECT_GE(h5::ReadDoubleAttribute(robot, "own_overruns"), 1.0) << result.output;
  EXPECT_LT(h5::ReadDoubleAttribute(robot, "late"), 5.0) << result.output;
  EXPECT_EQ(ReadTrajectory(log).time.size(), std::lround(std::ceil(1.5 / kSampleTime)));  // no cycle skipped
  std::remove(log.c_str());
  std::remove(script.c_str());
}

TEST(RobotSimTest, BadInputExitsTwo) {
  const std::string program = BinDir() + "/cms_robot_sim";
  EXPECT_EQ(cms::testing::RunProgram(program, "--initial_q=5,1.571,-1.096,0.747,0,0.349,0,1.7").exit_code, 2)
      << "axis 7 above its limit of 1.6 m";
  EXPECT_EQ(cms::testing::RunProgram(program, "--initial_q=1,2,3").exit_code, 2);
  EXPECT_EQ(cms::testing::RunProgram(program, "--plant=wobbly").exit_code, 2);
  EXPECT_EQ(cms::testing::RunProgram(program, "--garbage_at=1:x").exit_code, 2);
  EXPECT_EQ(cms::testing::RunProgram(program, "--controller_host=robot.local").exit_code, 2);
  EXPECT_EQ(cms::testing::RunProgram(BinDir() + "/cms_vehicle_sim", "--silence_at=3").exit_code, 2);
  EXPECT_EQ(cms::testing::RunProgram(BinDir() + "/cms_vehicle_sim", "--reference=/nonexistent.h5").exit_code, 2);
}

}  // namespace
}  // namespace cms::live
