// StageCost and MeanStageCost on hand-computed cases, and the cms_compare binary on two small hand-made
// trajectories: the numbers of its table and the exit code 2 of every kind of bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/parameters.h"
#include "io/errors.h"
#include "io/h5_util.h"
#include "tests/common/run_command.h"
#include "io/trajectory.h"
#include "online/stage_cost.h"

#ifndef CMS_COMPARE_BIN
#error "CMS_COMPARE_BIN must be defined by tests/online/components.cmake"
#endif

namespace cms {
namespace {

// Sums of a few squares of exactly representable numbers, and 6 printed significant digits.
constexpr double kExact = 1e-12;
constexpr double kPrinted = 1e-5;  // relative, for "%.6g"

CmsParameters HandWeights() {
  CmsParameters p = DefaultParameters();
  p.w_y << 1, 2, 3, 4, 5, 6;
  p.w_q.setConstant(0.5);
  p.w_v.setConstant(2.0);
  p.w_u.setConstant(0.1);
  return p;
}

TEST(StageCost, HandComputedCases) {
  const CmsParameters p = HandWeights();
  const VecY y_ref = VecY::Zero();
  const VecX x_ref = p.x_neutral();
  // All on reference: zero.
  EXPECT_EQ(StageCost(p, y_ref, y_ref, x_ref, x_ref, VecU::Zero()), 0.0);
  // Output only: (1 * 1)^2 + (6 * 1)^2 = 37.
  VecY y = VecY::Zero();
  y(0) = 1.0;
  y(5) = -1.0;
  EXPECT_NEAR(StageCost(p, y, y_ref, x_ref, x_ref, VecU::Zero()), 37.0, kExact);
  // State only: (0.5 * 2)^2 + (2 * 1)^2 = 5.
  VecX x = x_ref;
  x(0) += 2.0;
  x(kNumAxes + 3) = 1.0;
  EXPECT_NEAR(StageCost(p, y_ref, y_ref, x, x_ref, VecU::Zero()), 5.0, kExact);
  // Input only, u_hat = 0: (0.1 * 10)^2 = 1.
  VecU u = VecU::Zero();
  u(2) = 10.0;
  EXPECT_NEAR(StageCost(p, y_ref, y_ref, x_ref, x_ref, u), 1.0, kExact);
  // All three add up.
  EXPECT_NEAR(StageCost(p, y, y_ref, x, x_ref, u), 43.0, kExact);
  // The reference is subtracted, not the output scaled: shifting both changes nothing.
  EXPECT_NEAR(StageCost(p, y + VecY::Constant(3.0), y_ref + VecY::Constant(3.0), x, x_ref, u), 43.0, kExact);
}

// A trajectory of n rows every dt, at the neutral state, at rest, with y_reference(i) = ramp
// (c + 1) t_i and y_model = y_reference + model_error(c).
Trajectory MakeTrajectory(int n, double dt, const VecY& model_error) {
  const CmsParameters p = DefaultParameters();
  Trajectory t;
  t.model = "SM";
  t.stage_time = 0.048;
  t.status = "solved";
  t.time.resize(n);
  t.q.resize(n, kNumAxes);
  t.v = Eigen::MatrixXd::Zero(n, kNumAxes);
  t.u = Eigen::MatrixXd::Zero(n, kNumAxes);
  t.y_reference.resize(n, kNy);
  t.y_model.resize(n, kNy);
  for (int i = 0; i < n; ++i) {
    t.time(i) = i * dt;
    t.q.row(i) = p.q_neutral.transpose();
    for (int c = 0; c < kNy; ++c) {
      t.y_reference(i, c) = (c + 1) * t.time(i);
      t.y_model(i, c) = t.y_reference(i, c) + model_error(c);
    }
  }
  return t;
}

TEST(MeanStageCost, AveragesOverRowsAndWindow) {
  const CmsParameters p = HandWeights();
  VecY error = VecY::Zero();
  error(1) = 0.5;  // (2 * 0.5)^2 = 1 per row
  Trajectory t = MakeTrajectory(4, 0.012, error);
  t.u(3, 0) = 10.0;  // row 3 adds (0.1 * 10)^2 = 1
  EXPECT_NEAR(MeanStageCost(p, t, p.x_neutral()), (1.0 + 1.0 + 1.0 + 2.0) / 4.0, kExact);
  // Window [0.012, 0.024]: rows 1 and 2 only.
  EXPECT_NEAR(MeanStageCost(p, t, p.x_neutral(), OutputSource::kModel, 0.012, 0.024), 1.0, kExact);
  // No /y_measured: asking for it is an error.
  EXPECT_THROW(MeanStageCost(p, t, p.x_neutral(), OutputSource::kMeasured), InputError);
  t.y_measured = t.y_reference;
  EXPECT_NEAR(MeanStageCost(p, t, p.x_neutral(), OutputSource::kMeasured), 0.25, kExact);
  // The same signal sampled four times finer has the same mean stage cost (the point of the average).
  const Trajectory fine = MakeTrajectory(13, 0.003, error);
  const Trajectory coarse = MakeTrajectory(4, 0.012, error);
  EXPECT_NEAR(MeanStageCost(p, fine, p.x_neutral()), MeanStageCost(p, coarse, p.x_neutral()), kExact);
}

// The state and input part and the output part add up to the stage cost, row by row and over a window.
TEST(MeanStateInputCost, WithMeanOutputCostIsMeanStageCost) {
  const CmsParameters p = HandWeights();
  VecY error = VecY::Zero();
  error(2) = 0.25;
  Trajectory t = MakeTrajectory(5, 0.012, error);
  t.q(1, 0) += 2.0;  // (0.5 * 2)^2 = 1
  t.v(2, 3) = 1.0;   // (2 * 1)^2 = 4
  t.u(4, 2) = 10.0;  // (0.1 * 10)^2 = 1
  EXPECT_NEAR(MeanStateInputCost(p, t, p.x_neutral()), (1.0 + 4.0 + 1.0) / 5.0, kExact);
  EXPECT_NEAR(MeanStateInputCost(p, t, p.x_neutral(), 0.012, 0.024), (1.0 + 4.0) / 2.0, kExact);
  for (const auto& [begin, end] : {std::pair{-1.0, 1.0}, std::pair{0.024, 0.048}}) {
    EXPECT_NEAR(MeanOutputCost(p, t, OutputSource::kModel, begin, end) +
                    MeanStateInputCost(p, t, p.x_neutral(), begin, end),
                MeanStageCost(p, t, p.x_neutral(), OutputSource::kModel, begin, end), kExact);
  }
  EXPECT_THROW(MeanStateInputCost(p, t, p.x_neutral(), 1.0, 2.0), InputError);
}

// An IMU that lags the reference by each channel's delay is aligned to it exactly: row i of channel c
// is the IMU at row i + d_c, and the rows past the end of the largest delay are dropped.
TEST(ImuAlignedWithReference, ShiftsEachChannelByItsDelay) {
  const CmsParameters p = DefaultParameters();
  constexpr int kRows = 40;
  const std::array<int, kNy> delay = {8, 6, 6, 6, 6, 0};
  Trajectory run = MakeTrajectory(kRows, 0.012, VecY::Zero());
  run.y_measured.resize(kRows, kNy);
  for (int i = 0; i < kRows; ++i) {
    for (int c = 0; c < kNy; ++c) {
      run.y_reference(i, c) = std::sin(0.3 * i + c);
      run.y_measured(i, c) = std::sin(0.3 * (i - delay[c]) + c);  // the reference d_c rows late
    }
  }
  EXPECT_GT(MeanOutputCost(p, run, OutputSource::kMeasured), 0.1);
  const Trajectory aligned = ImuAlignedWithReference(run, delay);
  ASSERT_EQ(aligned.time.size(), kRows - 8);
  EXPECT_EQ(aligned.time(kRows - 9), run.time(kRows - 9));
  EXPECT_NEAR(MeanOutputCost(p, aligned, OutputSource::kMeasured), 0.0, kExact);
  EXPECT_EQ(aligned.y_measured(0, 0), run.y_measured(8, 0));
  EXPECT_EQ(aligned.y_measured(0, 5), run.y_measured(0, 5));
  // No delay: the run's own rows.
  const Trajectory same = ImuAlignedWithReference(run, {});
  EXPECT_EQ(same.y_measured, run.y_measured);
  // A run no longer than the delay has no aligned row; a run without an IMU and a negative delay are refused.
  Trajectory short_run = MakeTrajectory(8, 0.012, VecY::Zero());
  short_run.y_measured = short_run.y_reference;
  EXPECT_THROW(ImuAlignedWithReference(short_run, delay), InputError);
  EXPECT_THROW(ImuAlignedWithReference(MakeTrajectory(kRows, 0.012, VecY::Zero()), delay), InputError);
  std::array<int, kNy> negative = delay;
  negative[2] = -1;
  EXPECT_THROW(ImuAlignedWithReference(run, negative), InputError);
}

TEST(CommandChatter, IsTheAmplitudeOfAnAlternatingAcceleration) {
  Trajectory t = MakeTrajectory(200, 0.012, VecY::Zero());
  // Axis 2: a ramp (zero second difference) plus 0.3 (-1)^i; axis 5: 0.1 (-1)^i; the rest at 0.
  for (Eigen::Index i = 0; i < t.u.rows(); ++i) {
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    t.u(i, 1) = 0.01 * static_cast<double>(i) + 0.3 * sign;
    t.u(i, 4) = 0.1 * sign;
  }
  int axis = -1;
  EXPECT_NEAR(CommandChatter(t, &axis), 0.3, kExact);
  EXPECT_EQ(axis, 1);
  // A smooth command, u = sin(2 pi t): its second difference / 4 is at most (2 pi t_s)^2 / 4.
  for (Eigen::Index i = 0; i < t.u.rows(); ++i) {
    t.u.row(i).setConstant(std::sin(2.0 * M_PI * 0.012 * static_cast<double>(i)));
  }
  EXPECT_LT(CommandChatter(t), 4.0 * M_PI * M_PI * 0.012 * 0.012 / 4.0);
  EXPECT_GT(CommandChatter(t), 0.0);
  // Fewer than three rows: no second difference.
  EXPECT_EQ(CommandChatter(MakeTrajectory(2, 0.012, VecY::Zero())), 0.0);
}

using RunResult = cms::testing::CommandResult;

RunResult RunCompare(const std::string& arguments, bool with_stderr = true) {
  return cms::testing::RunProgram(CMS_COMPARE_BIN, arguments, with_stderr);
}

// Per-process names: ctest runs the test cases of this file in parallel processes.
std::string Scratch(const std::string& name) {
  return ::testing::TempDir() + "cms_compare_test_" + std::to_string(::getpid()) + "_" + name;
}

// The cells of the table row whose first cell is `label`, without the label.
std::vector<std::string> Row(const std::string& output, const std::string& label) {
  std::istringstream in(output);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    std::string cell;
    while (std::getline(row, cell, '|')) {
      const auto b = cell.find_first_not_of(' '), e = cell.find_last_not_of(' ');
      cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
    }
    if (cells.size() > 2 && cells[0].empty() && cells[1] == label) return {cells.begin() + 2, cells.end()};
  }
  return {};
}

constexpr int kRunRows = 41;  // 0 .. 0.48 s at t_s
constexpr double kTs = 0.012;
constexpr int kOfflineRows = 11;  // 0 .. 0.48 s at T
constexpr double kStage = 0.048;
constexpr int kShift = 6;  // 72 ms / 12 ms

class CmsCompareCli : public ::testing::Test {
 protected:
  void SetUp() override {
    run_path_ = Scratch("run.h5");
    offline_path_ = Scratch("offline.h5");
    for (int c = 0; c < kNy; ++c) {
      run_error_(c) = 0.1 * (c + 1);
      offline_error_(c) = 0.05 * (c + 1);
    }
    run_ = MakeTrajectory(kRunRows, kTs, run_error_);
    // The measurement is the reference seen 72 ms late (held at its first value before).
    run_.y_measured.resize(kRunRows, kNy);
    for (int i = 0; i < kRunRows; ++i) run_.y_measured.row(i) = run_.y_reference.row(std::max(0, i - kShift));
    WriteTrajectory(run_, run_path_);
    offline_ = MakeTrajectory(kOfflineRows, kStage, offline_error_);
    WriteTrajectory(offline_, offline_path_);
  }
  void TearDown() override {
    std::remove(run_path_.c_str());
    std::remove(offline_path_.c_str());
  }
  std::string run_path_, offline_path_;
  VecY run_error_, offline_error_;
  Trajectory run_, offline_;
};

TEST_F(CmsCompareCli, PrintsRmsAndMeanStageCost) {
  const RunResult r = RunCompare("--run=" + run_path_ + " --offline=" + offline_path_, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("its own /y_reference"), std::string::npos) << r.output;
  const char* channels[kNy] = {"f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z"};
  for (int c = 0; c < kNy; ++c) {
    const std::vector<std::string> row = Row(r.output, channels[c]);
    ASSERT_EQ(row.size(), 5u) << channels[c] << "\n" << r.output;  // unit and 4 numbers
    // A constant error has that RMS.
    EXPECT_NEAR(std::stod(row[1]), run_error_(c), kPrinted * run_error_(c)) << channels[c];
    EXPECT_NEAR(std::stod(row[2]), offline_error_(c), kPrinted * offline_error_(c)) << channels[c];
    // Raw measurement: error -(c+1) t_i for the first 6 rows, -(c+1) 0.072 after.
    double sum = 0.0;
    for (int i = 0; i < kRunRows; ++i) {
      const double e = (c + 1) * (i < kShift ? i * kTs : kShift * kTs);
      sum += e * e;
    }
    const double raw = std::sqrt(sum / kRunRows);
    EXPECT_NEAR(std::stod(row[3]), raw, kPrinted * raw) << channels[c];
    // Shifted back by 6 samples the measurement is the reference: 0.
    EXPECT_NEAR(std::stod(row[4]), 0.0, kExact) << channels[c];
  }
  // Mean stage cost at the neutral state at rest: sum_c (w_y,c e_c)^2 per row.
  const CmsParameters p = DefaultParameters();
  const double cost_run = (p.w_y.array() * run_error_.array()).square().sum();
  const double cost_offline = (p.w_y.array() * offline_error_.array()).square().sum();
  const std::vector<std::string> cost = Row(r.output, "mean stage cost");
  ASSERT_EQ(cost.size(), 3u) << r.output;
  EXPECT_NEAR(std::stod(cost[0]), cost_run, kPrinted * cost_run);
  EXPECT_NEAR(std::stod(cost[1]), cost_offline, kPrinted * cost_offline);
  EXPECT_NEAR(std::stod(cost[2]), 4.0, kPrinted * 4.0);  // errors twice as large
}

TEST_F(CmsCompareCli, WithoutMeasurementThereAreNoMeasuredColumns) {
  run_.y_measured.resize(0, kNy);
  WriteTrajectory(run_, run_path_);
  const RunResult r = RunCompare("--run=" + run_path_ + " --offline=" + offline_path_, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Row(r.output, "f_x").size(), 3u) << r.output;  // unit and 2 numbers
}

TEST_F(CmsCompareCli, ConfigChangesTheWeights) {
  const std::string config = Scratch("weights.cfg");
  std::ofstream(config) << "w_y = 2, 2, 2, 10, 10, 10\nkalman.initial_std_q = 0.5\nplant.seed = 3\n";
  const RunResult r =
      RunCompare("--run=" + run_path_ + " --offline=" + offline_path_ + " --config=" + config, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  VecY w;
  w << 2, 2, 2, 10, 10, 10;
  const double cost_run = (w.array() * run_error_.array()).square().sum();
  EXPECT_NEAR(std::stod(Row(r.output, "mean stage cost")[0]), cost_run, kPrinted * cost_run);
  std::remove(config.c_str());
}

void ExpectBadInput(const std::string& arguments, const std::vector<std::string>& parts) {
  const RunResult r = RunCompare(arguments);
  EXPECT_EQ(r.exit_code, 2) << arguments << "\n" << r.output;
  for (const std::string& part : parts) {
    EXPECT_NE(r.output.find(part), std::string::npos) << "'" << part << "' not in:\n" << r.output;
  }
}

TEST_F(CmsCompareCli, BadInputExitsWithTwoAndNamesTheFile) {
  const std::string missing = Scratch("does_not_exist.h5");
  ExpectBadInput("--run=" + missing + " --offline=" + offline_path_, {missing});
  ExpectBadInput("--run=" + run_path_ + " --offline=" + missing, {missing});
  ExpectBadInput("--run=" + run_path_, {"--offline"});
  ExpectBadInput("--offline=" + offline_path_, {"--run"});
  ExpectBadInput("--run=" + run_path_ + " --offline=" + offline_path_ + " --bogus=1", {"--bogus"});

  // A file without the trajectory datasets.
  const std::string wrong = Scratch("wrong_datasets.h5");
  h5::WriteAtomically(wrong, [](H5::H5File& file) {
    h5::WriteVector(file, "time", Eigen::VectorXd::LinSpaced(5, 0.0, 0.048));
    h5::WriteAttribute(file, "model", "SM");
    h5::WriteAttribute(file, "stage_time", 0.012);
    h5::WriteAttribute(file, "status", "solved");
    h5::WriteAttribute(file, "objective", 0.0);
  });
  ExpectBadInput("--run=" + wrong + " --offline=" + offline_path_, {wrong});
  std::remove(wrong.c_str());

  // An offline solution covering only half of the run: another recording length.
  const std::string half = Scratch("half.h5");
  WriteTrajectory(MakeTrajectory(6, kStage, offline_error_), half);
  ExpectBadInput("--run=" + run_path_ + " --offline=" + half, {half, run_path_, "different recording lengths"});
  // Starting two stages late.
  Trajectory late = MakeTrajectory(kOfflineRows, kStage, offline_error_);
  late.time.array() += 2 * kStage;
  WriteTrajectory(late, half);
  ExpectBadInput("--run=" + run_path_ + " --offline=" + half, {half, "different recording lengths"});
  // One stage short: the offline solution of a recording of 37 to 40 samples, not of this run's 41.
  WriteTrajectory(MakeTrajectory(kOfflineRows - 1, kStage, offline_error_), half);
  ExpectBadInput("--run=" + run_path_ + " --offline=" + half, {"different recording lengths"});
  std::remove(half.c_str());

  // A bad config value names the key.
  const std::string config = Scratch("bad.cfg");
  std::ofstream(config) << "w_y = 1, 2\n";
  ExpectBadInput("--run=" + run_path_ + " --offline=" + offline_path_ + " --config=" + config, {"w_y"});
  std::remove(config.c_str());
}

TEST_F(CmsCompareCli, RunRowsPastTheLastStageAreTheSameRecording) {
  // A recording of 41 to 44 samples has the same 11 stages: the run's last rows lie past the last stage.
  Trajectory longer = MakeTrajectory(kRunRows + 3, kTs, run_error_);
  WriteTrajectory(longer, run_path_);
  const RunResult r = RunCompare("--run=" + run_path_ + " --offline=" + offline_path_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // Four more rows is another stage: refused.
  WriteTrajectory(MakeTrajectory(kRunRows + 4, kTs, run_error_), run_path_);
  ExpectBadInput("--run=" + run_path_ + " --offline=" + offline_path_, {"different recording lengths"});
}

TEST_F(CmsCompareCli, AnOfflineSolutionWithAnEndHoldIsComparedOverTheRunsSamples) {
  // cms_offline --end_hold=0.24: five more stages past the recording's end, attribute end_hold.
  const RunResult plain = RunCompare("--run=" + run_path_ + " --offline=" + offline_path_);
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  Trajectory held = MakeTrajectory(kOfflineRows + 5, kStage, offline_error_);
  WriteTrajectory(held, offline_path_);
  ExpectBadInput("--run=" + run_path_ + " --offline=" + offline_path_, {"different recording lengths"});
  held.numeric_attributes["end_hold"] = 5 * kStage;
  WriteTrajectory(held, offline_path_);
  const RunResult r = RunCompare("--run=" + run_path_ + " --offline=" + offline_path_);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("holds its last sample for 0.24 s"), std::string::npos) << r.output;
  // The same rows in the window, so the same figures as without the hold.
  EXPECT_EQ(Row(r.output, "mean stage cost"), Row(plain.output, "mean stage cost")) << r.output;
  EXPECT_EQ(Row(r.output, "f_x"), Row(plain.output, "f_x")) << r.output;
  // A hold does not make a shorter run the same recording.
  WriteTrajectory(MakeTrajectory(kRunRows - 8, kTs, run_error_), run_path_);
  ExpectBadInput("--run=" + run_path_ + " --offline=" + offline_path_, {"different recording lengths"});
}

TEST_F(CmsCompareCli, RefusesDifferentReferences) {
  // One value of one channel at one common sample time (t = 0.24 s, stage 5, run row 20) differs.
  Trajectory other = offline_;
  other.y_reference(5, 4) += 1e-3;
  WriteTrajectory(other, offline_path_);
  ExpectBadInput("--run=" + run_path_ + " --offline=" + offline_path_,
                 {"different references", "omega_y", "0.24", run_path_, offline_path_});
  // A difference at a run row between stages is not seen by the offline solution: accepted.
  WriteTrajectory(offline_, offline_path_);
  Trajectory run = run_;
  run.y_reference(21, 0) += 1.0;
  WriteTrajectory(run, run_path_);
  EXPECT_EQ(RunCompare("--run=" + run_path_ + " --offline=" + offline_path_).exit_code, 0);
  // Rounding (a relative 1e-13) is not a difference.
  run = run_;
  run.y_reference(20, 0) *= 1.0 + 1e-13;
  WriteTrajectory(run, run_path_);
  EXPECT_EQ(RunCompare("--run=" + run_path_ + " --offline=" + offline_path_).exit_code, 0);
}

TEST_F(CmsCompareCli, RefusesDifferentSampleTimes) {
  // The offline solution states another controller sample time.
  Trajectory other = offline_;
  other.numeric_attributes["sample_time"] = 0.016;
  WriteTrajectory(other, offline_path_);
  ExpectBadInput("--run=" + run_path_ + " --offline=" + offline_path_, {"different sample times", "0.016"});
  // The same sample time stated is accepted.
  other.numeric_attributes["sample_time"] = kTs;
  WriteTrajectory(other, offline_path_);
  EXPECT_EQ(RunCompare("--run=" + run_path_ + " --offline=" + offline_path_).exit_code, 0);
  // A run whose rows are 24 ms apart but which states t_s = 12 ms.
  Trajectory coarse = MakeTrajectory(21, 2 * kTs, run_error_);
  coarse.numeric_attributes["sample_time"] = kTs;
  WriteTrajectory(coarse, run_path_);
  ExpectBadInput("--run=" + run_path_ + " --offline=" + offline_path_, {"different sample times"});
}

TEST_F(CmsCompareCli, SaysWhenTheModelsDiffer) {
  Trajectory am = offline_;
  am.model = "AM";
  WriteTrajectory(am, offline_path_);
  const RunResult r = RunCompare("--run=" + run_path_ + " --offline=" + offline_path_, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("the models differ"), std::string::npos) << r.output;
  // The same models: no such line.
  WriteTrajectory(offline_, offline_path_);
  EXPECT_EQ(RunCompare("--run=" + run_path_ + " --offline=" + offline_path_, false).output.find("models differ"),
            std::string::npos);
}

TEST_F(CmsCompareCli, SaysEachFilesStageLengthAndWhenTheOfflineGridIsCoarser) {
  // The fixture's offline solution has 48 ms stages: the optimum on that grid, not the best achievable
  // motion at 12 ms.
  const RunResult coarse = RunCompare("--run=" + run_path_ + " --offline=" + offline_path_, false);
  ASSERT_EQ(coarse.exit_code, 0) << coarse.output;
  EXPECT_NE(coarse.output.find("stages of T = 4 t_s"), std::string::npos) << coarse.output;
  EXPECT_NE(coarse.output.find("not the best achievable motion"), std::string::npos) << coarse.output;
  // An offline solution on the run's own 12 ms grid: stages of one sample, no such line.
  Trajectory fine = MakeTrajectory(kRunRows, kTs, offline_error_);
  fine.stage_time = kTs;
  WriteTrajectory(fine, offline_path_);
  const RunResult same = RunCompare("--run=" + run_path_ + " --offline=" + offline_path_, false);
  ASSERT_EQ(same.exit_code, 0) << same.output;
  EXPECT_NE(same.output.find("stages of T = 1 t_s"), std::string::npos) << same.output;
  EXPECT_EQ(same.output.find("not the best achievable"), std::string::npos) << same.output;
}

}  // namespace
}  // namespace cms
