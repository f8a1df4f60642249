// End-to-end tests of the live runtime on loopback: cms_live against cms_robot_sim (and cms_vehicle_sim).
// Every run is bounded by `timeout`; the robot's motion is checked against Table II from the robot's own
// log rows, independently of the controller's safety filter; every live log must read back.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>

#include "core/parameters.h"
#include "io/h5_util.h"
#include "io/imu_import.h"
#include "io/recording.h"
#include "tests/common/recording_util.h"
#include "io/trajectory.h"

namespace cms {
namespace {

using cms::testing::FirstSeconds;

// RSI numbers carry six decimals of degrees and millimetres; through the closed loop the positions agree
// to about 1e-7 rad.
constexpr double kRsiRounding = 1e-6;
constexpr double kLimitTolerance = 1e-9;
constexpr double kDegree = 1e-6 * M_PI / 180.0;  // 1e-6 degrees in rad

std::string Bin(const std::string& name) {
  const char* dir = std::getenv("CMS_BIN_DIR");
  return std::string(dir != nullptr ? dir : "build/bin") + "/" + name;
}


std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Worst excursion beyond Table II of the robot's motion: positions and velocities of every row; applied
// accelerations of the rows before the robot's first late answer (a late answer makes the robot hold its
// position, a stop of its own, not a command). +inf if a value is not finite.
double WorstExcursion(const CmsParameters& p, const Trajectory& t, const Eigen::VectorXd& late) {
  if (!t.q.allFinite() || !t.v.allFinite() || !t.u.allFinite()) return std::numeric_limits<double>::infinity();
  double worst = -std::numeric_limits<double>::infinity();
  bool any_late = false;
  for (int i = 0; i < t.q.rows(); ++i) {
    any_late = any_late || late[i] != 0.0;
    for (int a = 0; a < kNumAxes; ++a) {
      worst = std::max({worst, t.q(i, a) - p.limits.q_max[a], p.limits.q_min[a] - t.q(i, a),
                        std::abs(t.v(i, a)) - p.limits.v_max[a]});
      if (!any_late) worst = std::max(worst, std::abs(t.u(i, a)) - p.limits.u_max[a]);
    }
  }
  return worst;
}

class LiveSession : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("cms_live_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    port_ = 20000 + static_cast<int>(::getpid() % 20000) * 2;
    const CmsParameters p = DefaultParameters();
    WriteRecording(FirstSeconds(LoadBundledRecording(p.sample_time), 2.0), Path("ref.h5"));
    // Faster washout ends for tests, and noise-free robot sensors for the comparison with cms_online.
    // Faster washout ends; overruns (a datagram already waiting when the cycle is done) are left to the
    // benchmark: on a shared test machine a few in a row are a scheduling matter, not a fault to test.
    std::ofstream(Path("live.cfg")) << "cycle.neutral_position_tolerance = 0.01\n"
                                       "cycle.rest_velocity_tolerance = 0.001\n"
                                       "supervisor.max_consecutive_overruns = 1000\n";
    std::ofstream(Path("noise0.cfg")) << "plant.position_noise = 0\nplant.velocity_noise = 0\n";
    // cms_online with the margins cms_live keeps for the RSI numbers' six decimals (1e-6 mm, 1e-6 deg),
    // and its first plan prepared as cms_live prepares it (one Gauss-Newton iteration in its cycle, not
    // converged before the run).
    std::ofstream(Path("online.cfg")) << std::setprecision(17) << "plant.position_noise = 0\nplant.velocity_noise = 0\n"
                                         "rti.first_plan_max_iterations = 1\n"
                                         "rti.command_resolution = 1e-9, " << kDegree << ", " << kDegree << ", "
                                      << kDegree << ", " << kDegree << ", " << kDegree << ", " << kDegree << ", 1e-9\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  struct Result {
    int live_exit = -1, robot_exit = -1;
    std::string live_output, robot_output;
  };
  // Starts cms_live, then the robot (and the vehicle, if vehicle_args is not empty); waits for all.
  Result Run(const std::string& live_args, const std::string& robot_args,
             const std::string& vehicle_args = "", const std::string& during = "") {
    std::ostringstream script;
    script << "cd '" << dir_.string() << "'\n"
           << "timeout 120 '" << Bin("cms_live") << "' --progress=false --robot_port=" << port_
           << " --connect_timeout=20 --hold_time=0.1 " << live_args << " > live.txt 2>&1 & lp=$!\n"
           << "sleep 0.4\n";
    if (!vehicle_args.empty()) {
      script << "timeout 120 '" << Bin("cms_vehicle_sim") << "' --controller_port=" << port_ + 1 << " "
             << vehicle_args << " > vehicle.txt 2>&1 & vp=$!\n";
    }
    script << "timeout 120 '" << Bin("cms_robot_sim") << "' --controller_port=" << port_ << " --log=robot.h5 "
           << robot_args << " > robot.txt 2>&1 & rp=$!\n"
           << during << "\n"
           << "wait $rp; rr=$?\nwait $lp; lr=$?\n"
           << (vehicle_args.empty() ? "" : "wait $vp\n") << "echo $lr $rr > codes.txt\n";
    std::ofstream(Path("run.sh")) << script.str();
    EXPECT_EQ(std::system(("bash '" + Path("run.sh") + "'").c_str()), 0);
    Result r;
    std::istringstream(Slurp(Path("codes.txt"))) >> r.live_exit >> r.robot_exit;
    r.live_output = Slurp(Path("live.txt"));
    r.robot_output = Slurp(Path("robot.txt"));
    return r;
  }
  // The robot's log within the limits (its rows and its own check), the live log readable.
  void ExpectSafeAndLogged(const Result& r) {
    const CmsParameters p = DefaultParameters();
    const Trajectory robot = ReadTrajectory(Path("robot.h5"));
    H5::H5File file = h5::OpenForReading(Path("robot.h5"));
    const Eigen::VectorXd late = h5::ReadVector(file, "robot/late", robot.time.size());
    EXPECT_LE(WorstExcursion(p, robot, late), kLimitTolerance) << r.live_output << r.robot_output;
    // The robot's own check of every correction it received (position, velocity, acceleration).
    EXPECT_EQ(h5::ReadDoubleAttribute(file.openGroup("robot"), "limit_violations"), 0.0) << r.robot_output;
    const Trajectory live = ReadTrajectory(Path("live.h5"));
    EXPECT_GT(live.time.size(), 10);
    EXPECT_NE(live.status, "running");
    H5::H5File live_file = h5::OpenForReading(Path("live.h5"));
    EXPECT_EQ(h5::ReadVector(live_file, "live/latency_answer", h5::kAnySize).size(), live.time.size());
    EXPECT_EQ(h5::ReadDoubleAttribute(live_file.openGroup("live"), "records_lost"), 0.0);
  }
  std::filesystem::path dir_;
  int port_ = 0;
};

TEST_F(LiveSession, RobotMotionEqualsTheClosedLoopSimulationWhenNoAnswerIsLate) {
  const std::string online = "'" + Bin("cms_online") + "' --progress=false --reference=" + Path("ref.h5") +
                             " --out=" + Path("online.h5") + " --config=" + Path("online.cfg") + " > /dev/null";
  ASSERT_EQ(std::system(online.c_str()), 0);
  const Trajectory sim = ReadTrajectory(Path("online.h5"));
  // A late answer (the robot holds) or a late second plan changes the motion; on a loaded machine one
  // can happen, so the session is repeated, at most three times, until none was late while the
  // reference ran.
  double diff = std::numeric_limits<double>::infinity();
  for (int attempt = 0; attempt < 3; ++attempt) {
    const Result r = Run("--reference=ref.h5 --log=live.h5 --config=live.cfg",
                         "--duration=25 --config=noise0.cfg --max_late=5");
    ASSERT_EQ(r.live_exit, 0) << r.live_output;
    ExpectSafeAndLogged(r);
    const Trajectory robot = ReadTrajectory(Path("robot.h5"));
    H5::H5File file = h5::OpenForReading(Path("robot.h5"));
    ASSERT_GE(robot.q.rows(), sim.q.rows());
    // The robot counts late answers once cms_live has ended; only those while the reference ran count.
    const double late = h5::ReadVector(file, "robot/late", robot.time.size()).head(sim.q.rows()).sum();
    if (late > 0) {
      std::printf("attempt %d: %g late answers while the reference ran; repeating\n", attempt, late);
      continue;
    }
    // The default's second plan on the worker thread: one late is not compared in its cycle, which
    // changes the motion too.
    if (r.live_output.find(", 0 second plans late") == std::string::npos) {
      std::printf("attempt %d: a second plan was late; repeating\n", attempt);
      continue;
    }
    diff = (robot.q.topRows(sim.q.rows()) - sim.q).cwiseAbs().maxCoeff();
    break;
  }
  EXPECT_LE(diff, kRsiRounding);
  RecordProperty("max_position_difference", std::to_string(diff));
  // cms_compare takes the live log's cueing rows against the offline optimum of the same reference.
  const std::string offline = "'" + Bin("cms_offline") + "' --reference=" + Path("ref.h5") + " --out=" +
                              Path("offline.h5") + " --quiet > /dev/null";
  ASSERT_EQ(std::system(offline.c_str()), 0);
  const std::string compare = "'" + Bin("cms_compare") + "' --run=" + Path("live.h5") + " --offline=" +
                              Path("offline.h5") + " > " + Path("compare.txt") + " 2>&1";
  EXPECT_EQ(std::system(compare.c_str()), 0) << Slurp(Path("compare.txt"));
  EXPECT_NE(Slurp(Path("compare.txt")).find("cueing rows"), std::string::npos) << Slurp(Path("compare.txt"));
}

struct RobotFault {
  const char* name;
  const char* robot_args;
  int live_exit;  // expected
};

class LiveRobotFaults : public LiveSession, public ::testing::WithParamInterface<RobotFault> {};

TEST_P(LiveRobotFaults, KeepTheLimitsAndLeaveACompleteLog) {
  const RobotFault f = GetParam();
  const Result r = Run("--reference=ref.h5 --log=live.h5 --config=live.cfg --model=am",
                       std::string("--duration=25 --max_late=20 --plant=vibration ") + f.robot_args);
  EXPECT_EQ(r.live_exit, f.live_exit) << f.name << "\n" << r.live_output << r.robot_output;
  ExpectSafeAndLogged(r);
}

INSTANTIATE_TEST_SUITE_P(
    EveryKind, LiveRobotFaults,
    ::testing::Values(RobotFault{"lost", "--lose_fraction=0.05", 0},
                      RobotFault{"late", "--late_answer_at=1.0:2", 0},
                      RobotFault{"garbage", "--garbage_at=1.0:2", 0},
                      RobotFault{"garbage_run", "--garbage_at=1.0:10", 1},
                      RobotFault{"nan", "--nan_position_at=1.0:2", 0},
                      RobotFault{"nan_run", "--nan_position_at=1.0:10", 1},
                      // The robot holds after a late answer while its positions are unusable: the
                      // controller follows the hold from the refused datagrams' Delay and setpoint.
                      RobotFault{"late_in_nan", "--nan_position_at=1.0:2 --late_answer_at=1.0:1", 0},
                      RobotFault{"jump", "--position_jump_at=1.0:20", 1}),
    [](const auto& info) { return std::string(info.param.name); });

TEST_F(LiveSession, SigtermMidRunWashesOutAndExitsZero) {
  const CmsParameters p = DefaultParameters();
  WriteRecording(FirstSeconds(LoadBundledRecording(p.sample_time), 20.0), Path("ref.h5"));
  const Result r = Run("--reference=ref.h5 --log=live.h5 --config=live.cfg", "--duration=40 --max_late=5",
                       "", "sleep 3; kill -TERM $lp");
  EXPECT_EQ(r.live_exit, 0) << r.live_output << r.robot_output;
  EXPECT_NE(r.live_output.find("stop_request"), std::string::npos) << r.live_output;
  ExpectSafeAndLogged(r);
}

TEST_F(LiveSession, VehicleStreamEndsWithItsEndOfSessionFlag) {
  const Result r = Run("--vehicle_port=" + std::to_string(port_ + 1) + " --log=live.h5 --config=live.cfg",
                       "--duration=25 --max_late=5", "--reference=ref.h5 --end_flag=true --start_delay=0.5");
  EXPECT_EQ(r.live_exit, 0) << r.live_output << r.robot_output;
  EXPECT_NE(r.live_output.find("end_of_reference"), std::string::npos) << r.live_output;
  ExpectSafeAndLogged(r);
}

TEST_F(LiveSession, VehicleLinkFallingSilentWashesOutAndExitsOne) {
  const Result r = Run("--vehicle_port=" + std::to_string(port_ + 1) + " --log=live.h5 --config=live.cfg",
                       "--duration=25 --max_late=5",
                       "--reference=ref.h5 --end_flag=false --start_delay=0.5 --silence_at=1.0:5");
  EXPECT_EQ(r.live_exit, 1) << r.live_output << r.robot_output;
  EXPECT_NE(r.live_output.find("reference_stale"), std::string::npos) << r.live_output;
  ExpectSafeAndLogged(r);
}

// The deadline-aware preparation (docs/online.md, "Advanced-step feedback") on a simulated slow machine:
// every Gauss-Newton iteration lasts at least 4 ms and up to 4 may run in one preparation. Within the
// 6 ms budget the loop runs one (a second would end past it), the answers go out in time and the
// session ends normally; without the budget the preparations last 16 ms, longer than the cycle, and
// the robot stops after its late answers.
TEST_F(LiveSession, DeadlineAwareIterationsNeverMakeTheAnswerLate) {
  std::ofstream(Path("slow.cfg")) << "cycle.neutral_position_tolerance = 0.01\n"
                                     "cycle.rest_velocity_tolerance = 0.001\n"
                                     "supervisor.max_consecutive_overruns = 1000\n"
                                     "rti.max_sqp_iterations = 4\n"
                                     "rti.injected_iteration_delay = 0.004\n";
  std::ofstream(Path("unbounded.cfg")) << Slurp(Path("slow.cfg")) << "rti.preparation_budget = 1\n";
  const Result in_budget = Run("--reference=ref.h5 --log=live.h5 --config=slow.cfg", "--duration=25 --max_late=20");
  EXPECT_EQ(in_budget.live_exit, 0) << in_budget.live_output << in_budget.robot_output;
  EXPECT_NE(in_budget.live_output.find("end_of_reference"), std::string::npos) << in_budget.live_output;
  ExpectSafeAndLogged(in_budget);
  // The robot's late answers during the session: its log without the final run of them, the cycles
  // after cms_live ended (it keeps sending until --max_late).
  const auto late_in_session = [&] {
    const Eigen::VectorXd late = h5::ReadVector(h5::OpenForReading(Path("robot.h5")), "robot/late");
    Eigen::Index end = late.size();
    while (end > 0 && late(end - 1) != 0.0) --end;
    return late.head(end).sum();
  };
  const long reference_cycles = std::lround(2.0 / DefaultParameters().sample_time);
  // Late answers are this shared machine's stalls, a few at most, never the preparation's.
  EXPECT_LE(late_in_session(), 10.0) << in_budget.robot_output;
  const Result unbounded =
      Run("--reference=ref.h5 --log=live.h5 --config=unbounded.cfg", "--duration=25 --max_late=20");
  EXPECT_EQ(unbounded.live_exit, 1) << unbounded.live_output;
  EXPECT_EQ(unbounded.live_output.find("end_of_reference"), std::string::npos) << unbounded.live_output;
  // The robot stopped on late answers before the reference was through.
  EXPECT_LT(ReadTrajectory(Path("robot.h5")).time.size(), reference_cycles) << unbounded.robot_output;
}

// Two plans, each preparation slowed to 7 ms: one after the other they would take 14 ms, beyond the 12 ms
// cycle; with the second plan on the worker thread (alternative_plan.parallel = 1) both fit, and the
// answers stay on time while both are prepared and compared.
TEST_F(LiveSession, TwoPlansInParallelKeepTheAnswersOnTime) {
  std::ofstream(Path("two.cfg")) << "cycle.neutral_position_tolerance = 0.01\n"
                                    "cycle.rest_velocity_tolerance = 0.001\n"
                                    "supervisor.max_consecutive_overruns = 1000\n"
                                    "alternative_plan.enabled = 1\n"
                                    "alternative_plan.parallel = 1\n"
                                    "rti.injected_iteration_delay = 0.007\n";
  const Result r = Run("--reference=ref.h5 --log=live.h5 --config=two.cfg", "--duration=25 --max_late=20");
  EXPECT_EQ(r.live_exit, 0) << r.live_output << r.robot_output;
  EXPECT_NE(r.live_output.find("end_of_reference"), std::string::npos) << r.live_output;
  ExpectSafeAndLogged(r);
  const Eigen::VectorXd late = h5::ReadVector(h5::OpenForReading(Path("robot.h5")), "robot/late");
  Eigen::Index end = late.size();
  while (end > 0 && late(end - 1) != 0.0) --end;  // the cycles after cms_live ended
  EXPECT_LE(late.head(end).sum(), 10.0) << r.robot_output;  // this shared machine's stalls, a few at most
  const Eigen::VectorXd preparation = h5::ReadVector(h5::OpenForReading(Path("live.h5")), "timing/preparation");
  // Every preparation lasts about one slowed plan (7 ms), not two: startup and washout prepare one plan,
  // cueing both in parallel.
  std::vector<double> p(preparation.data(), preparation.data() + preparation.size());
  std::sort(p.begin(), p.end());
  ASSERT_FALSE(p.empty());
  std::printf("preparation median %.2f ms, p99 %.2f ms\n", 1e3 * p[p.size() / 2], 1e3 * p[p.size() * 99 / 100]);
  EXPECT_GT(p[p.size() / 2], 0.007);
  EXPECT_LT(p[p.size() / 2], 0.0115);
}

TEST(CmsLive, BadInputIsExitTwo) {
  for (const char* args : {"--bogus_flag=1", "", "--reference=x.h5 --vehicle_port=5000",
                           "--reference=/nonexistent.h5", "--vehicle_port=70000", "--reference=a.h5 extra"}) {
    const std::string command = "timeout 20 '" + Bin("cms_live") + "' --progress=false " + args + " 2>&1";
    FILE* pipe = ::popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    char buffer[512];
    std::string output;
    while (std::fgets(buffer, sizeof(buffer), pipe)) output += buffer;
    const int status = ::pclose(pipe);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << args << ": " << output;
  }
}

}  // namespace
}  // namespace cms
