// cms_gap_study (experiments/online/gap_study.cc, docs/gap.md) on a short reference: a variant's filter
// keys reach its closed loop, and --yardstick_restart keeps a second 12 ms optimum, started from the run.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_programs.h"
#include "tests/common/run_command.h"

namespace cms {
namespace {

std::string PathOf(const std::string& name) {
  for (const testing::ProgramPath& p : testing::kPrograms) {
    if (name == p.name) return p.path;
  }
  return "";
}

// Runs a program of the project with stderr merged into *output; returns its exit code.
int RunTool(const std::string& program, const std::string& arguments, std::string* output) {
  const testing::CommandResult r = testing::RunProgram(PathOf(program), arguments);
  *output += r.output;
  return r.exit_code;
}

// The rows of a cms_gap_study CSV, each a map from column name to text.
std::vector<std::map<std::string, std::string>> ReadCsv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream fields(line);
    std::string cell;
    while (std::getline(fields, cell, ',')) cells.push_back(cell);
    if (header.empty()) {
      header = cells;
      continue;
    }
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

class GapStudy : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "gap_study_" + std::to_string(::getpid());
    std::filesystem::create_directories(dir_);
    std::string out;
    // A weak vertical doublet, 1 m/s^2 for 1 s: the encoders' noise is a large part of its error.
    ASSERT_EQ(RunTool("cms_signal", "--shape=doublet --channel=f_z --amplitude=1 --duration=1 --lead_in=1 --tail=1 --out=" +
                                    dir_ + "/fz.h5",
                  &out),
              0)
        << out;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  // The flags every test here shares: the doublet, the default variant, SM on the ideal plant, the
  // yardsticks in the test's directory, the restart on.
  std::string CommonArgs() const {
    return "--references=" + dir_ + "/fz.h5 --variants=default --pairs=sm:ideal --progress=false --yardstick_dir=" +
           dir_ + "/yardsticks --out=" + dir_ + "/study.csv --yardstick_restart ";
  }
  // How many optima started from `variant`'s runs the yardstick cache holds (one per distinct run:
  // ..._from_<variant>_<16 hex digits>.h5).
  int RestartsFrom(const std::string& variant) const {
    const std::string prefix = "fz_sm_m1_hold10_from_" + variant + "_";
    int count = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir_ + "/yardsticks")) {
      const std::string name = entry.path().filename().string();
      if (name.size() == prefix.size() + 16 + 3 && name.compare(0, prefix.size(), prefix) == 0 &&
          name.compare(name.size() - 3, 3, ".h5") == 0) {
        ++count;
      }
    }
    return count;
  }
  std::string dir_;
};

TEST_F(GapStudy, AVariantsFilterKeysReachItsClosedLoopAndTheRestartKeepsASecondOptimum) {
  std::string out;
  const std::string args =
      CommonArgs() + "--custom='kalman.measurement_noise_q = 1e-4,1e-4,1e-4,1e-4,1e-4,1e-4,1e-4,1e-4'";
  ASSERT_EQ(RunTool("cms_gap_study", args, &out), 0) << out;
  const auto rows = ReadCsv(dir_ + "/study.csv");
  ASSERT_EQ(rows.size(), 2u) << out;
  std::map<std::string, std::map<std::string, std::string>> by_variant;
  for (const auto& row : rows) by_variant[row.at("variant")] = row;
  ASSERT_EQ(by_variant.count("custom"), 1u);
  ASSERT_EQ(by_variant.count("default"), 1u);
  const double custom = std::stod(by_variant["custom"].at("online_tracking"));
  const double def = std::stod(by_variant["default"].at("online_tracking"));
  // The filter tuned to the encoders (1e-4) lets their noise through; the default (1e-3) does not
  // (docs/gap.md, "The estimator's share"): the runs differ, so the key reached the run.
  EXPECT_GT(custom, 1.1 * def) << "custom " << custom << ", default " << def;
  // Both rows have the same yardstick; the restart's optimum is solved from the first variant's run.
  EXPECT_EQ(by_variant["custom"].at("best_tracking"), by_variant["default"].at("best_tracking"));
  // The command's chatter (CommandChatter) of each run: a weak signal, a smooth command.
  for (const auto& row : rows) {
    ASSERT_EQ(row.count("command_chatter"), 1u) << out;
    const double chatter = std::stod(row.at("command_chatter"));
    EXPECT_GE(chatter, 0.0);
    EXPECT_LT(chatter, 0.02) << row.at("variant");
  }
  // The whole stage cost of eq. (12): the tracking part plus a state and input part that is positive
  // for a robot that moves, the same yardstick for both rows, and the ratio of the two.
  for (const auto& row : rows) {
    const double online = std::stod(row.at("online_stage_cost"));
    const double best = std::stod(row.at("best_stage_cost"));
    EXPECT_GT(online, std::stod(row.at("online_tracking"))) << row.at("variant");
    EXPECT_GT(best, std::stod(row.at("best_tracking"))) << row.at("variant");
    EXPECT_NEAR(std::stod(row.at("stage_cost_gap")), online / best, 1e-4) << row.at("variant");
  }
  EXPECT_EQ(by_variant["custom"].at("best_stage_cost"), by_variant["default"].at("best_stage_cost"));
  EXPECT_EQ(RestartsFrom("custom"), 1) << out;
  EXPECT_NE(out.find("objective"), std::string::npos) << out;
}

TEST_F(GapStudy, AVariantsWeightsChangeItsControllerNotTheMeasure) {
  std::string out;
  // Every weight of eq. (11) three times (the objective, beta included, nine times): the same
  // controller, the same motion. Measured with the variant's own weights its tracking cost would be
  // nine times the default's; with the yardstick's it is the default's.
  const std::string scaled =
      "w_y = 3, 3, 3, 30, 30, 30;w_u = 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6;"
      "w_q = 0.36, 0, 0.6, 0.6, 0.6, 0.6, 0.6, 300;w_v = 0, 0, 0, 0, 0, 0, 0, 15000;"
      "w_q_terminal = 0.09, 0.09, 0.09, 0.09, 0.09, 0.09, 0.09, 300;"
      "w_v_terminal = 30, 30, 30, 30, 30, 30, 30, 15000;levenberg_marquardt = 2.7;"
      "alternative_plan.levenberg_marquardt = 0.09";
  ASSERT_EQ(RunTool("cms_gap_study", CommonArgs() + "--custom='" + scaled + "'", &out), 0) << out;
  std::map<std::string, std::map<std::string, std::string>> by_variant;
  for (const auto& row : ReadCsv(dir_ + "/study.csv")) by_variant[row.at("variant")] = row;
  ASSERT_EQ(by_variant.size(), 2u) << out;
  // The same motion up to the QP's tolerances (measured: 0.1 %).
  constexpr double kSameMotion = 0.02;
  for (const std::string column : {"online_tracking", "online_stage_cost"}) {
    const double custom = std::stod(by_variant["custom"].at(column));
    const double def = std::stod(by_variant["default"].at(column));
    EXPECT_NEAR(custom / def, 1.0, kSameMotion) << column << ": custom " << custom << ", default " << def;
  }
}

TEST_F(GapStudy, RestartVariantChoosesTheRunTheSecondOptimumStartsFrom) {
  std::string out;
  const std::string common = CommonArgs() + "--custom='levenberg_marquardt = 0.1' ";
  ASSERT_EQ(RunTool("cms_gap_study", common + "--restart_variant=default", &out), 0) << out;
  EXPECT_EQ(RestartsFrom("default"), 1) << out;
  EXPECT_EQ(RestartsFrom("custom"), 0) << out;
  EXPECT_EQ(ReadCsv(dir_ + "/study.csv").size(), 2u) << out;
  std::string bad;
  EXPECT_EQ(RunTool("cms_gap_study", common + "--restart_variant=paper", &bad), 2) << bad;
  EXPECT_NE(bad.find("--restart_variant=paper: 'paper' is not among the variants of this run"), std::string::npos)
      << bad;
  bad.clear();
  EXPECT_EQ(RunTool("cms_gap_study", common + "--restart_variant=default,default", &bad), 2) << bad;
  EXPECT_NE(bad.find("or is named twice"), std::string::npos) << bad;
}

// --problem changes the problem of the runs and of the yardstick alike, and the optima of another
// problem are kept apart (a tag in their names); a controller's key there is bad input that names it.
TEST_F(GapStudy, AProblemKeyChangesTheYardstickAndIsCachedApart) {
  const std::string refs = "--references=" + dir_ + "/fz.h5 --variants=default --pairs=sm:ideal --progress=false " +
                           "--yardstick_dir=" + dir_ + "/yardsticks --out=" + dir_ + "/study.csv ";
  std::string out;
  ASSERT_EQ(RunTool("cms_gap_study", refs, &out), 0) << out;
  const auto built_in = ReadCsv(dir_ + "/study.csv");
  out.clear();
  // Ten times the washout weights: the optimum and the controller both stay closer to x_neut and
  // follow the doublet worse (measured: both tracking costs about 5.4 times the built-in problem's), so
  // the keys reached both.
  ASSERT_EQ(RunTool("cms_gap_study", refs + "--problem='w_q = 1.2, 0, 2, 2, 2, 2, 2, 100'", &out), 0) << out;
  const auto washed_out = ReadCsv(dir_ + "/study.csv");
  ASSERT_EQ(built_in.size(), 1u);
  ASSERT_EQ(washed_out.size(), 1u);
  for (const std::string column : {"best_tracking", "online_tracking"}) {
    EXPECT_GT(std::stod(washed_out[0].at(column)), 2.0 * std::stod(built_in[0].at(column))) << column << "\n" << out;
  }
  int tagged = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir_ + "/yardsticks")) {
    tagged += entry.path().filename().string().find("_hold10_problem") != std::string::npos;
  }
  EXPECT_EQ(tagged, 2) << "the 12 ms and the 48 ms optimum of the other problem";
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/yardsticks/fz_sm_m1_hold10.h5"));
  std::string bad;
  EXPECT_EQ(RunTool("cms_gap_study", refs + "--problem='rti.max_sqp_iterations = 2'", &bad), 2) << bad;
  EXPECT_NE(bad.find("rti.max_sqp_iterations"), std::string::npos) << bad;
}

// The optima's and the runs' folders are created with their parents; one that cannot be is bad input
// that names it, before anything is solved.
TEST_F(GapStudy, CreatesNestedFoldersAndRefusesOneThatCannotBe) {
  const std::string refs = "--references=" + dir_ + "/fz.h5 --variants=default --pairs=sm:ideal --progress=false ";
  std::string out;
  ASSERT_EQ(RunTool("cms_gap_study", refs + "--yardstick_dir=" + dir_ + "/a/b/yardsticks --runs_dir=" + dir_ +
                                         "/c/d/runs --out=" + dir_ + "/nested.csv",
                    &out),
            0)
      << out;
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/a/b/yardsticks/fz_sm_m1_hold10.h5")) << out;
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/c/d/runs/default_fz_SM_ideal.h5")) << out;
  // A kept optimum says its hold as cms_offline's does, so cms_compare compares a kept run with it.
  std::string compared;
  EXPECT_EQ(RunTool("cms_compare", "--run=" + dir_ + "/c/d/runs/default_fz_SM_ideal.h5 --offline=" + dir_ +
                                       "/a/b/yardsticks/fz_sm_m1_hold10.h5",
                    &compared),
            0)
      << compared;
  // 10 s of hold are 833 samples of 12 ms.
  EXPECT_NE(compared.find("holds its last sample for 9.996 s"), std::string::npos) << compared;
  std::string bad;
  EXPECT_EQ(RunTool("cms_gap_study", refs + "--yardstick_dir=" + dir_ + "/fz.h5/yardsticks --out=" + dir_ +
                                         "/bad.csv",
                    &bad),
            2)
      << bad;
  EXPECT_NE(bad.find(dir_ + "/fz.h5/yardsticks: cannot create the folder"), std::string::npos) << bad;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/bad.csv")) << bad;
}

// With two restart variants the yardstick is the best of three starts: both further optima are solved
// (and kept), the variants run in the listed order, and each row has the same yardstick.
TEST_F(GapStudy, TwoRestartVariantsSolveTheOptimumFromBothRuns) {
  std::string out;
  const std::string args = CommonArgs() + "--custom='levenberg_marquardt = 0.1' --restart_variant=custom,default";
  ASSERT_EQ(RunTool("cms_gap_study", args, &out), 0) << out;
  EXPECT_EQ(RestartsFrom("default"), 1) << out;
  EXPECT_EQ(RestartsFrom("custom"), 1) << out;
  const auto rows = ReadCsv(dir_ + "/study.csv");
  ASSERT_EQ(rows.size(), 2u) << out;
  EXPECT_EQ(rows[0].at("variant"), "custom");
  EXPECT_EQ(rows[1].at("variant"), "default");
  EXPECT_EQ(rows[0].at("best_tracking"), rows[1].at("best_tracking"));
}

// The restart's optimum is cached per run, not per variant name: the same variant run again reuses it
// (the same yardstick), the same name with other keys (another run) is solved again.
TEST_F(GapStudy, ARestartIsSolvedAgainWhenTheRunChanges) {
  std::string out;
  ASSERT_EQ(RunTool("cms_gap_study", CommonArgs() + "--custom='levenberg_marquardt = 0.1' --restart_variant=custom", &out),
            0)
      << out;
  const auto first = ReadCsv(dir_ + "/study.csv");
  ASSERT_EQ(RestartsFrom("custom"), 1) << out;
  out.clear();
  ASSERT_EQ(RunTool("cms_gap_study", CommonArgs() + "--custom='levenberg_marquardt = 0.1' --restart_variant=custom", &out),
            0)
      << out;
  EXPECT_EQ(RestartsFrom("custom"), 1) << out;
  EXPECT_EQ(out.find("_from_custom_"), std::string::npos) << "solved again from the same run: " << out;
  const auto again = ReadCsv(dir_ + "/study.csv");
  ASSERT_EQ(again.size(), first.size()) << out;
  for (std::size_t i = 0; i < first.size(); ++i) EXPECT_EQ(again[i].at("best_tracking"), first[i].at("best_tracking"));
  out.clear();
  ASSERT_EQ(RunTool("cms_gap_study", CommonArgs() + "--custom='levenberg_marquardt = 1' --restart_variant=custom", &out),
            0)
      << out;
  EXPECT_EQ(RestartsFrom("custom"), 2) << out;
  EXPECT_NE(out.find("_from_custom_"), std::string::npos) << out;
}

}  // namespace
}  // namespace cms
