// The cms_model command line: output format, --jacobian, defaults and exit code 2 on bad flags.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "tests/common/run_command.h"

namespace cms {
namespace {

using RunResult = testing::CommandResult;

RunResult RunModel(const std::string& args) { return testing::RunProgram(CMS_MODEL_BIN, args); }

std::vector<std::vector<double>> Numbers(const std::string& text) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<double> row;
    double v;
    while (ls >> v) row.push_back(v);
    rows.push_back(row);
  }
  return rows;
}

// %.10g keeps 10 significant digits.
constexpr double kPrintTolerance = 1e-8;

TEST(CmsModelCli, DefaultsToNeutralStateAtRest) {
  const RunResult r = RunModel("");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = Numbers(r.output);
  ASSERT_EQ(rows.size(), 1u);
  ASSERT_EQ(rows[0].size(), 6u);
  EXPECT_NEAR(rows[0][2], -9.81, kPrintTolerance);
}

TEST(CmsModelCli, MatchesLibraryWithJacobian) {
  const std::string q = "3,0.5,-1.5,0.3,0.4,-0.2,1.0,1.56";
  const std::string v = "0.5,-0.3,0.2,0.1,-0.4,0.6,-1.0,0.005";
  const std::string u = "1,-0.5,0.3,-0.8,0.2,0.9,-0.6,0.05";
  const RunResult r = RunModel("--q=" + q + " --v=" + v + " --u=" + u + " --jacobian");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = Numbers(r.output);
  ASSERT_EQ(rows.size(), 7u);
  VecX x;
  x << 3, 0.5, -1.5, 0.3, 0.4, -0.2, 1.0, 1.56, 0.5, -0.3, 0.2, 0.1, -0.4, 0.6, -1.0, 0.005;
  VecU uu;
  uu << 1, -0.5, 0.3, -0.8, 0.2, 0.9, -0.6, 0.05;
  OutputJacobian J;
  const VecY y = InertialOutputWithJacobian(DefaultParameters(), x, uu, &J);
  for (int i = 0; i < kNy; ++i) EXPECT_NEAR(rows[0][i], y[i], kPrintTolerance * (1 + std::abs(y[i])));
  for (int r6 = 0; r6 < kNy; ++r6) {
    ASSERT_EQ(rows[1 + r6].size(), static_cast<size_t>(kNumOutputArgs));
    for (int c = 0; c < kNumOutputArgs; ++c) {
      EXPECT_NEAR(rows[1 + r6][c], J(r6, c), kPrintTolerance * (1 + std::abs(J(r6, c))));
    }
  }
}

TEST(CmsModelCli, WrongCountExitsTwoNamingTheFlag) {
  const RunResult r = RunModel("--v=1,2,3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--v"), std::string::npos) << r.output;
}

TEST(CmsModelCli, NonNumberExitsTwoNamingTheFlag) {
  const RunResult r = RunModel("--u=0,0,0,x,0,0,0,0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--u"), std::string::npos) << r.output;
  EXPECT_EQ(RunModel("--q=5,1.571,-1.096,0.747,0,0.349,0,").exit_code, 2);  // empty last value
  EXPECT_EQ(RunModel("--q=5,1.571,-1.096,0.747,0,0.349,0,inf").exit_code, 2);
}

}  // namespace
}  // namespace cms
