// scripts/cms_report.py on small hand-made files of every kind (its figures and index page, the same bytes
// for the same input, exit 2 on bad files, its Table II copy against core/parameters.cc),
// scripts/braking_check.py on a stop onto a limit, scripts/preview_start.py and scripts/wrist_way.py on
// hand-made files, and
// cms_table5's quick mode (every row computed, the noise floor near the plant's noise level, the runs it
// writes drawn by cms_report).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/parameters.h"
#include "io/h5_util.h"
#include "io/recording.h"
#include "io/synthetic.h"
#include "io/trajectory.h"
#include "tests/common/run_command.h"

#ifndef CMS_REPORT_SCRIPT
#error "CMS_REPORT_SCRIPT must be defined by tests/report/CMakeLists.txt"
#endif

namespace cms {
namespace {

namespace fs = std::filesystem;
// Debian's interpreter, which has python3-h5py and python3-matplotlib (a pyenv python3 may not).
constexpr char kPython[] = "/usr/bin/python3";
// The limits are printed by Python's repr of the same decimal literals: exact up to parsing.
constexpr double kLimitTolerance = 1e-12;

using testing::CommandResult;

CommandResult RunReport(const std::string& arguments) {
  return testing::RunProgram(kPython, std::string("'") + CMS_REPORT_SCRIPT + "' " + arguments);
}

// A fresh per-process directory (ctest runs the cases of this file in parallel processes).
std::string ScratchDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("cms_report_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The numbers of the JSON array after "key": in text.
std::vector<double> JsonArray(const std::string& text, const std::string& key) {
  std::vector<double> values;
  size_t at = text.find("\"" + key + "\"");
  if (at == std::string::npos) return values;
  at = text.find('[', at);
  const size_t end = text.find(']', at);
  std::string body = text.substr(at + 1, end - at - 1);
  for (char& c : body) {
    if (c == ',') c = ' ';
  }
  std::istringstream in(body);
  double v;
  while (in >> v) values.push_back(v);
  return values;
}

TEST(CmsReport, TableIILimitsAreTheCppDefaults) {
  const CommandResult r = RunReport("--print_limits");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const AxisLimits& limits = DefaultParameters().limits;
  const std::pair<const char*, const VecAxes*> expected[] = {
      {"q_min", &limits.q_min}, {"q_max", &limits.q_max}, {"v_max", &limits.v_max}, {"u_max", &limits.u_max}};
  for (const auto& [key, values] : expected) {
    const std::vector<double> printed = JsonArray(r.output, key);
    ASSERT_EQ(printed.size(), static_cast<size_t>(kNumAxes)) << key << "\n" << r.output;
    for (int i = 0; i < kNumAxes; ++i) EXPECT_NEAR(printed[i], (*values)(i), kLimitTolerance) << key << " " << i;
  }
}

// A reference, an offline-like solution at T and a closed-loop-like run at t_s of it, both SM, and an AM
// run; the outputs follow the reference with small offsets, the run's measurement is the reference 6
// samples late.
class CmsReportFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ScratchDir("files");
    SyntheticSignalOptions o;
    o.shape = SignalShape::kDoublet;
    o.channel = SignalChannel::kFy;
    o.amplitude = 2.0;
    o.lead_in = 0.5;
    o.tail = 0.5;
    const Recording rec = MakeSyntheticSignal(o);
    recording_ = dir_ + "/ref.h5";
    WriteRecording(rec, recording_);
    const CmsParameters p = DefaultParameters();
    const auto make = [&](int step, const std::string& model, bool measured) {
      Trajectory t;
      t.model = model;
      t.stage_time = p.stage_time();
      t.status = "solved";
      const Eigen::Index n = (rec.size() - 1) / step + 1;
      t.time.resize(n);
      t.q.resize(n, kNumAxes);
      t.v = Eigen::MatrixXd::Zero(n, kNumAxes);
      t.u = Eigen::MatrixXd::Zero(n, kNumAxes);
      t.y_reference.resize(n, kNy);
      for (Eigen::Index i = 0; i < n; ++i) {
        t.time(i) = rec.time(i * step);
        t.q.row(i) = p.q_neutral.transpose();
        t.y_reference.row(i) = rec.Output(i * step).transpose();
        t.v(i, 0) = 0.5 * std::sin(t.time(i));  // some axis usage
      }
      t.y_model = t.y_reference.array() + 0.01;
      t.numeric_attributes["sample_time"] = p.sample_time;
      if (measured) {
        t.y_measured.resize(n, kNy);
        for (Eigen::Index i = 0; i < n; ++i) t.y_measured.row(i) = t.y_reference.row(std::max<Eigen::Index>(0, i - 6));
        t.timing_preparation = Eigen::VectorXd::Constant(n, 3e-4);
        t.timing_feedback = Eigen::VectorXd::LinSpaced(n, 2e-4, 2e-3);
        t.string_attributes["plant"] = "vibration";
      }
      return t;
    };
    offline_ = dir_ + "/offline_sm.h5";
    run_ = dir_ + "/run_sm.h5";
    run_am_ = dir_ + "/run_am.h5";
    WriteTrajectory(make(p.stage_steps, "SM", false), offline_);
    WriteTrajectory(make(1, "SM", true), run_);
    WriteTrajectory(make(1, "AM", true), run_am_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_, recording_, offline_, run_, run_am_;
};

TEST_F(CmsReportFiles, DrawsEveryKindWithAnIndexAndTheSameBytesTwice) {
  const std::string inputs = recording_ + " " + offline_ + " " + run_ + " " + run_am_;
  const CommandResult first = RunReport("--out=" + dir_ + "/a " + inputs);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const CommandResult second = RunReport("--out=" + dir_ + "/b " + inputs);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  const std::vector<std::string> expected = {
      "ref_channels", "offline_sm_channels", "offline_sm_axes", "run_sm_channels", "run_sm_axes",
      "run_sm_timing", "run_am_timing", "group1_SM_online_vs_offline", "group1_SM_vs_AM_online"};
  const std::string index = ReadAll(dir_ + "/a/index.html");
  for (const std::string& stem : expected) {
    for (const char* ext : {".png", ".svg"}) {
      const std::string a = dir_ + "/a/" + stem + ext;
      ASSERT_TRUE(fs::exists(a)) << a << "\n" << first.output;
      EXPECT_GT(fs::file_size(a), 1000u) << a;
      EXPECT_EQ(ReadAll(a), ReadAll(dir_ + "/b/" + stem + ext)) << stem << ext << " differs between two runs";
    }
    EXPECT_NE(index.find(stem + ".png"), std::string::npos) << stem << " not on the index page";
  }
  EXPECT_EQ(index, ReadAll(dir_ + "/b/index.html"));
  EXPECT_TRUE(fs::exists(dir_ + "/a/index.md"));
  // The SVG carries no date.
  EXPECT_EQ(ReadAll(dir_ + "/a/run_sm_channels.svg").find("<dc:date>"), std::string::npos);
  // The shifted measurement is the reference: its RMS is 0 in the index's table.
  EXPECT_NE(index.find("measured 72 ms later"), std::string::npos) << index;
}

TEST_F(CmsReportFiles, OverlaysOnlyFilesOfTheSameReference) {
  // Another reference for the AM run: no SM-vs-AM overlay, and the index says there are two references.
  Trajectory other = ReadTrajectory(run_am_);
  other.y_reference.col(1).array() += 0.5;
  WriteTrajectory(other, run_am_);
  const CommandResult r = RunReport("--out=" + dir_ + "/c " + offline_ + " " + run_ + " " + run_am_);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir_ + "/c/group1_SM_online_vs_offline.png"));
  EXPECT_FALSE(fs::exists(dir_ + "/c/group1_SM_vs_AM_online.png"));
  EXPECT_NE(ReadAll(dir_ + "/c/index.html").find("2 different references"), std::string::npos);
}

TEST_F(CmsReportFiles, BadInputExitsTwoAndNamesTheFile) {
  const std::string text = dir_ + "/not_hdf5.h5";
  std::ofstream(text) << "time,f_x\n0,1\n";
  const std::string missing = dir_ + "/missing.h5";
  const std::string wrong = dir_ + "/wrong.h5";
  h5::WriteAtomically(wrong, [](H5::H5File& file) {
    h5::WriteVector(file, "time", Eigen::VectorXd::LinSpaced(5, 0.0, 0.048));
  });
  for (const std::string& bad : {text, missing, wrong}) {
    const CommandResult r = RunReport("--out=" + dir_ + "/d " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.output;
    EXPECT_NE(r.output.find(bad), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("cms_report: error"), std::string::npos) << r.output;
  }
  // A directory that is not a battery of runs: it holds an offline solution.
  fs::create_directories(dir_ + "/not_battery");
  fs::copy_file(offline_, dir_ + "/not_battery/offline_sm.h5");
  const CommandResult r = RunReport("--out=" + dir_ + "/d " + dir_ + "/not_battery");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("not a battery run"), std::string::npos) << r.output;
}

#ifdef CMS_TABLE5_BIN
// The cells of the table row whose first cell is `label` in the section after `heading`.
std::vector<std::string> RowAfter(const std::string& text, const std::string& heading, const std::string& label) {
  const size_t at = text.find(heading);
  if (at == std::string::npos) return {};
  std::istringstream in(text.substr(at));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("| " + label + " |", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream row(line);
    std::string cell;
    while (std::getline(row, cell, '|')) {
      const auto b = cell.find_first_not_of(' '), e = cell.find_last_not_of(' ');
      if (b != std::string::npos) cells.push_back(cell.substr(b, e - b + 1));
    }
    return {cells.begin() + 1, cells.end()};
  }
  return {};
}

// A move of the wrist A5 from rest at +u_max, then braking at u_max onto its upper limit (1e-9 short of
// it), sample by sample in the model of eq. (5): the safety filter's bound, the discrete stop, passes
// every command; the continuous distance v^2 / (2 u_max) refuses the braking's start.
TEST(BrakingCheck, AStopOntoALimitPassesTheDiscreteBoundButNotTheContinuousOne) {
  const CmsParameters p = DefaultParameters();
  const int axis = 5;
  constexpr int kSteps = 60;  // each way: the peak velocity 1.17 rad/s is below v_max
  const Eigen::Index n = 2 * kSteps + 1;
  const double ts = p.sample_time, u_max = p.limits.u_max[axis];
  Trajectory t;
  t.model = "SM";
  t.stage_time = ts;
  t.status = "solved";
  t.time = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) * ts);
  t.q = p.q_neutral.transpose().replicate(n, 1);
  t.v = Eigen::MatrixXd::Zero(n, kNumAxes);
  t.u = Eigen::MatrixXd::Zero(n, kNumAxes);
  for (Eigen::Index i = 0; i + 1 < n; ++i) {
    t.u(i, axis) = i < kSteps ? u_max : -u_max;
    t.v(i + 1, axis) = t.v(i, axis) + ts * t.u(i, axis);
    t.q(i + 1, axis) = t.q(i, axis) + ts * t.v(i + 1, axis);
  }
  t.q.col(axis).array() += p.limits.q_max[axis] - 1e-9 - t.q(n - 1, axis);
  ASSERT_GE(t.q.col(axis).minCoeff(), p.limits.q_min[axis]);
  t.y_reference = Eigen::MatrixXd::Zero(n, kNy);
  t.y_model = t.y_reference;
  t.numeric_attributes["sample_time"] = ts;
  const std::string dir = ScratchDir("braking");
  const std::string file = dir + "/stop.h5";
  WriteTrajectory(t, file);
  const CommandResult r = testing::RunProgram(
      kPython, std::string("'") + CMS_BRAKING_CHECK_SCRIPT + "' --config='" + CMS_DEFAULT_CONFIG + "' '" + file + "'");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("discrete: 0 commands refused"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("continuous: 0 commands refused"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("discrete stop 0 of 1, continuous distance 1 of 1"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

// preview_start.py: the reference of a run and its first 8.64 s, then a 12 ms optimum of that preview
// as a warm start on the default's 48 ms grid over the whole reference: every fourth sample of the
// optimum up to the preview's end, at rest after it; a 48 ms optimum is refused.
TEST(PreviewStart, TheWarmStartIsThePreviewsOptimumOnTheControllersGridAndRestsAfterIt) {
  const CmsParameters p = DefaultParameters();
  const double ts = p.sample_time;
  constexpr int kSamples = 1000, kPreviewSamples = 720, kStageSteps = 4;
  const auto trajectory = [&](int n, unsigned seed) {
    std::srand(seed);
    Trajectory t;
    t.model = "SM";
    t.stage_time = ts;
    t.status = "solved";
    t.time = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) * ts);
    t.q = Eigen::MatrixXd::Random(n, kNumAxes);
    t.v = Eigen::MatrixXd::Random(n, kNumAxes);
    t.u = Eigen::MatrixXd::Random(n, kNumAxes);
    t.y_reference = Eigen::MatrixXd::Random(n, kNy);
    t.y_model = Eigen::MatrixXd::Random(n, kNy);
    t.numeric_attributes["sample_time"] = ts;
    t.numeric_attributes["stage_steps"] = 1.0;
    return t;
  };
  const std::string dir = ScratchDir("preview_start");
  const Trajectory run = trajectory(kSamples, 7);
  WriteTrajectory(run, dir + "/run.h5");
  const std::string script = std::string("'") + CMS_PREVIEW_START_SCRIPT + "' ";
  CommandResult r = testing::RunProgram(
      kPython, script + "reference '" + dir + "/run.h5' '" + dir + "/ref.h5' '" + dir + "/preview.h5'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Recording ref = ReadRecording(dir + "/ref.h5"), preview = ReadRecording(dir + "/preview.h5");
  ASSERT_EQ(ref.time.size(), kSamples);
  ASSERT_EQ(preview.time.size(), kPreviewSamples + 1);
  EXPECT_EQ(ref.sample_time, ts);
  EXPECT_EQ(ref.specific_force, run.y_reference.leftCols<3>());
  EXPECT_EQ(ref.angular_velocity, run.y_reference.rightCols<3>());
  EXPECT_EQ(preview.specific_force, run.y_reference.topLeftCorner(kPreviewSamples + 1, 3));

  // The optimum covers the preview and its hold, as cms_offline --end_hold writes it.
  const Trajectory optimum = trajectory(kPreviewSamples + 1 + 100, 11);
  WriteTrajectory(optimum, dir + "/optimum.h5");
  r = testing::RunProgram(kPython, script + "warm_start '" + dir + "/optimum.h5' '" + dir + "/ref.h5' '" + dir +
                                       "/warm.h5'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Trajectory warm = ReadTrajectory(dir + "/warm.h5");
  const int rows = (kSamples + kStageSteps - 1) / kStageSteps;
  ASSERT_EQ(warm.time.size(), rows);
  EXPECT_DOUBLE_EQ(warm.stage_time, kStageSteps * ts);
  EXPECT_NEAR(warm.time[rows - 1], (rows - 1) * kStageSteps * ts, 1e-12);
  for (int k = 0; k < rows; ++k) {
    const int sample = k * kStageSteps;
    if (sample <= kPreviewSamples) {
      EXPECT_EQ(warm.q.row(k), optimum.q.row(sample)) << "row " << k;
      EXPECT_EQ(warm.v.row(k), optimum.v.row(sample)) << "row " << k;
      EXPECT_EQ(warm.u.row(k), optimum.u.row(sample)) << "row " << k;
    } else {
      EXPECT_EQ(warm.q.row(k), optimum.q.row(kPreviewSamples)) << "row " << k;
      EXPECT_TRUE(warm.v.row(k).isZero()) << "row " << k;
      EXPECT_TRUE(warm.u.row(k).isZero()) << "row " << k;
    }
  }

  // A 48 ms optimum is not what the warm start's rows assume.
  Trajectory coarse = optimum;
  coarse.numeric_attributes["stage_steps"] = 4.0;
  WriteTrajectory(coarse, dir + "/coarse.h5");
  r = testing::RunProgram(kPython, script + "warm_start '" + dir + "/coarse.h5' '" + dir + "/ref.h5' '" + dir +
                                       "/bad.h5'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("12 ms stages"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/bad.h5"));
  fs::remove_all(dir);
}

// gap_table.py --summary on two cms_gap_study files: one with two variants (labelled FILE:VARIANT), one
// older file without the command_chatter column (its chatter cell stays empty).
TEST(GapTable, SummaryCountsTheGapsAndTakesTheLargestChatter) {
  const std::string dir = ScratchDir("gap_table");
  const std::string header =
      "variant,reference,model,plant,gap,step_p99_ms,horizon_s";
  {
    std::ofstream a(dir + "/a.csv");
    a << header << ",command_chatter\n"
      << "default,r1,SM,ideal,1.04,2.0,4.800,0.30\n"
      << "custom,r1,SM,ideal,1.00,3.0,8.640,0.01\n"
      << "default,r2,SM,ideal,1.25,2.5,4.800,0.02\n"
      << "custom,r2,SM,ideal,1.08,3.5,8.640,0.03\n";
    std::ofstream b(dir + "/b.csv");
    b << header << "\n"
      << "default,r1,SM,ideal,1.15,1.0,4.800\n"
      << "default,r2,SM,ideal,1.15,1.5,4.800\n";
  }
  const CommandResult r = testing::RunProgram(
      kPython, std::string("'") + CMS_GAP_TABLE_SCRIPT + "' --summary '" + dir + "/a.csv' '" + dir + "/b.csv'");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // within 1.05 / 1.10 / 1.20, worst, geometric mean, step p99 max, chatter max.
  EXPECT_NE(r.output.find("| a:default | 4.800 | 1 of 2 | 1 of 2 | 1 of 2 | 1.250 | 1.1402 | 2.50 | 0.300 |"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("| a:custom | 8.640 | 1 of 2 | 2 of 2 | 2 of 2 | 1.080 | 1.0392 | 3.50 | 0.030 |"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("| b | 4.800 | 0 of 2 | 0 of 2 | 2 of 2 | 1.150 | 1.1500 | 1.50 |  |"), std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

// --gap=stage_cost_gap counts that column instead of the tracking gap, and refuses a file without it.
TEST(GapTable, StageCostGapCountsTheWholeStageCost) {
  const std::string dir = ScratchDir("gap_table_stage_cost");
  {
    std::ofstream a(dir + "/a.csv");
    a << "variant,reference,model,plant,gap,step_p99_ms,horizon_s,stage_cost_gap\n"
      << "default,r1,SM,ideal,1.60,2.0,8.640,1.02\n"
      << "default,r2,SM,ideal,1.04,2.5,8.640,1.15\n";
    std::ofstream b(dir + "/b.csv");
    b << "variant,reference,model,plant,gap,step_p99_ms,horizon_s\n"
      << "default,r1,SM,ideal,1.15,1.0,4.800\n";
  }
  const std::string script = std::string("'") + CMS_GAP_TABLE_SCRIPT + "' ";
  CommandResult r = testing::RunProgram(kPython, script + "--gap=stage_cost_gap '" + dir + "/a.csv'");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("| r1 | SM ideal | 1.020 |"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("| r2 | SM ideal | 1.150 |"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("| within 1.1 | | 1 of 2 |"), std::string::npos) << r.output;
  r = testing::RunProgram(kPython, script + "--gap=stage_cost_gap '" + dir + "/b.csv'");
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("no 'stage_cost_gap' column"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

// wrist_way.py on three hand-made runs against one optimum whose wrist A4 turns at -0.3 rad/s: the run
// turning the other way, the run 0.1 rad ahead of it and the run on its path are told apart; the gap
// and the share of the excess error in the first 2 s are those of the constant errors put in; a
// variant named with '_' finds its optimum; a run without one exits 2 naming the file it looked for.
TEST(WristWay, TellsTheOtherWayAnEarlyTurnAndTheOptimumsPathApart) {
  const CmsParameters p = DefaultParameters();
  const double ts = p.sample_time;
  constexpr int kSamples = 500, kErrorSamples = 250, kWristAxis = 4;
  constexpr double kRate = -0.3;  // [rad/s] the optimum's turn
  const auto trajectory = [&](double rate, double offset, double early_error, double late_error) {
    Trajectory t;
    t.model = "SM";
    t.stage_time = ts;
    t.status = "solved";
    t.time = Eigen::VectorXd::LinSpaced(kSamples, 0.0, (kSamples - 1) * ts);
    t.q = p.q_neutral.transpose().replicate(kSamples, 1);
    t.q.col(kWristAxis) = offset * Eigen::VectorXd::Ones(kSamples) + rate * t.time;
    t.v = Eigen::MatrixXd::Zero(kSamples, kNumAxes);
    t.u = Eigen::MatrixXd::Zero(kSamples, kNumAxes);
    t.y_reference = Eigen::MatrixXd::Zero(kSamples, kNy);
    t.y_model = t.y_reference;
    t.y_model.col(0).head(kErrorSamples).setConstant(early_error);  // f_x, weight w_y = 1
    t.y_model.col(0).tail(kSamples - kErrorSamples).setConstant(late_error);
    t.numeric_attributes["sample_time"] = ts;
    return t;
  };
  const std::string dir = ScratchDir("wrist_way");
  WriteTrajectory(trajectory(kRate, 0.0, 0.1, 0.1), dir + "/ref_sm_m1_hold10.h5");
  WriteTrajectory(trajectory(-kRate, 0.0, 0.2, 0.1), dir + "/mirror_ref_SM_ideal.h5");
  WriteTrajectory(trajectory(kRate, -0.1, 0.2, 0.1), dir + "/ahead_ref_SM_ideal.h5");
  WriteTrajectory(trajectory(kRate, 0.0, 0.2, 0.1), dir + "/same_ref_SM_ideal.h5");
  const std::string script = std::string("'") + CMS_WRIST_WAY_SCRIPT + "' --config='" + CMS_DEFAULT_CONFIG + "' '" +
                             dir + "' ";
  CommandResult r = testing::RunProgram(
      kPython, script + "'" + dir + "/mirror_ref_SM_ideal.h5' '" + dir + "/ahead_ref_SM_ideal.h5' '" + dir +
                   "/same_ref_SM_ideal.h5'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // gap (250 * 0.04 + 250 * 0.01) / (500 * 0.01) = 2.5; share of the excess in the first 167 samples
  // (2 s): 167 * 0.03 / (250 * 0.03) = 0.67; A4 at 1 s and 4 s (samples 83 and 333).
  EXPECT_NE(r.output.find("mirror_ref_SM_ideal.h5,2.5000,0.67,0.299,-0.299,1.199,-1.199,other way"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("ahead_ref_SM_ideal.h5,2.5000,0.67,-0.399,-0.299,-1.299,-1.199,early turn"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("same_ref_SM_ideal.h5,2.5000,0.67,-0.299,-0.299,-1.199,-1.199,as optimum"),
            std::string::npos)
      << r.output;
  // A variant named with '_' (as one_plan48) finds the same optimum.
  fs::copy_file(dir + "/same_ref_SM_ideal.h5", dir + "/two_plans_ref_SM_ideal.h5");
  r = testing::RunProgram(kPython, script + "'" + dir + "/two_plans_ref_SM_ideal.h5'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("two_plans_ref_SM_ideal.h5,2.5000,0.67,-0.299,-0.299,-1.199,-1.199,as optimum"),
            std::string::npos)
      << r.output;
  fs::rename(dir + "/same_ref_SM_ideal.h5", dir + "/same_other_SM_ideal.h5");
  r = testing::RunProgram(kPython, script + "'" + dir + "/same_other_SM_ideal.h5'");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no optimum " + dir + "/other_sm_m1_hold10.h5"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

// The layout of two setups, on the cheaper one-plan preset (the default's own cells are the next test's).
TEST(CmsTable5, BesideShowsTheSecondSetupsColumnsAndMarkersKeepThePagesOwnText) {
  const std::string dir = ScratchDir("table5_beside");
  const std::string md = dir + "/page.md";
  {
    std::ofstream page(md);
    page << "# A page\n\nOwn text before.\n\n<!-- cms_table5 begin -->\nold table\n<!-- cms_table5 end -->\n"
            "\nOwn text after.\n";
  }
  const CommandResult r = testing::RunProgram(CMS_TABLE5_BIN, "--quick --preset=one_plan48 --beside=paper --out=" + md, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string text = ReadAll(md);
  EXPECT_EQ(text.find("# A page\n\nOwn text before.\n\n<!-- cms_table5 begin -->\n"), 0u) << text;
  EXPECT_NE(text.find("<!-- cms_table5 end -->\n\nOwn text after.\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("old table"), std::string::npos) << text;
  EXPECT_NE(text.find("\n## Results: the paper's Table V in simulation"), std::string::npos) << text;  // demoted
  EXPECT_NE(text.find("--preset=paper"), std::string::npos) << text;
  // Every row: SM, AM, SM paper, AM paper, floor, the four active, floor active, paper SM, paper AM.
  const std::vector<std::string> cells = RowAfter(text, "#### f_y [", "f_y");
  ASSERT_EQ(cells.size(), 12u) << text;
  for (const std::string& c : cells) EXPECT_TRUE(std::isfinite(std::stod(c))) << c;
  // Safety and speed for each setup.
  EXPECT_NE(text.find("- paper AM: 7 runs"), std::string::npos) << text;
  EXPECT_NE(text.find("- one_plan48 AM: 7 runs"), std::string::npos) << text;
  EXPECT_NE(text.find("| one_plan48 AM | "), std::string::npos) << text;
  fs::remove_all(dir);
}

TEST(CmsTable5, QuickModeComputesEveryCellAndWritesRunsTheReportDraws) {
  const std::string dir = ScratchDir("table5");
  const std::string md = dir + "/results.md";
  const CommandResult r =
      testing::RunProgram(CMS_TABLE5_BIN, "--quick --out=" + md + " --runs_dir=" + dir, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string text = ReadAll(md);
  EXPECT_EQ(text, r.output);  // what it prints is what it writes
  // 6 signals (one per channel) and the car, each SM and AM.
  int runs = 0;
  for (const auto& entry : fs::directory_iterator(dir)) runs += entry.path().extension() == ".h5";
  EXPECT_EQ(runs, 14);
  EXPECT_TRUE(fs::exists(dir + "/table5.json"));
  // Every row of every output table has 8 numbers; the noise floor is near the plant's IMU noise
  // (0.02 m/s^2, 0.002 rad/s = 0.115 deg/s per sample): within 15 % over hundreds of samples.
  constexpr double kFloorTolerance = 0.15;
  const char* rows[] = {"f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z", "car"};
  const char* outputs[] = {"f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z"};
  for (int o = 0; o < 6; ++o) {
    const double sigma = o < 3 ? 0.02 : 0.002 * 180.0 / M_PI;
    for (const char* row : rows) {
      const std::vector<std::string> cells = RowAfter(text, std::string("### ") + outputs[o] + " [", row);
      ASSERT_EQ(cells.size(), 8u) << outputs[o] << " " << row << "\n" << text;
      for (const std::string& c : cells) EXPECT_TRUE(std::isfinite(std::stod(c))) << c;
      EXPECT_NEAR(std::stod(cells[2]), sigma, kFloorTolerance * sigma) << outputs[o] << " " << row;
      // The error cannot be far below the noise floor it contains.
      EXPECT_GT(std::stod(cells[0]), 0.5 * std::stod(cells[2])) << outputs[o] << " " << row;
    }
  }
  // The sentences come from the run: the limits, the step counts, the machine.
  EXPECT_NE(text.find("every Table II limit held"), std::string::npos) << text;
  EXPECT_NE(text.find("7 runs"), std::string::npos) << text;
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      const std::string model = line.substr(line.find_first_not_of(' ', line.find(':') + 1));
      EXPECT_NE(text.find(model), std::string::npos) << model;
      break;
    }
  }
  // The report draws the battery and Table V.
  const CommandResult report = RunReport("--out=" + dir + "/report " + dir);
  ASSERT_EQ(report.exit_code, 0) << report.output;
  const std::string stem = dir + "/report/" + fs::path(dir).filename().string();
  EXPECT_TRUE(fs::exists(stem + "_battery_grid.png")) << report.output;
  EXPECT_TRUE(fs::exists(stem + "_table5.svg")) << report.output;
  fs::remove_all(dir);
}

TEST(CmsTable5, BadPlantConfigExitsTwo) {
  const std::string dir = ScratchDir("table5_bad");
  const std::string config = dir + "/plant.cfg";
  std::ofstream(config) << "vibration_tau = 1, 2\n";
  for (const std::string& path : {config, dir + "/missing.cfg"}) {
    const CommandResult r = testing::RunProgram(CMS_TABLE5_BIN, "--quick --out=" + dir + "/r.md --plant_config=" + path);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("--plant_config"), std::string::npos) << r.output;
  }
  fs::remove_all(dir);
}
#endif

}  // namespace
}  // namespace cms
