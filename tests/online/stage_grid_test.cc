// The online stage grid (docs/online.md, "The stage grid"): fine stages of one sample, stages of m
// samples and coarse stages of coarse_stage_steps samples; each stage model's transition over a coarse
// stage equals its m-sample stages composed, value and Jacobians.
#include <gtest/gtest.h>

#include <random>

#include "core/config.h"
#include "core/parameters.h"
#include "online/controller_model.h"

namespace cms {
namespace {

// Composition of two stages in floating point against one: rounding only.
constexpr double kCompositionTolerance = 1e-10;

TEST(StageGrid, DefaultIsFortyEightFineFortyEightMediumAndSixtyCoarseStagesOverEightPointSixFourSeconds) {
  const CmsParameters p = DefaultParameters();
  ASSERT_EQ(p.horizon, 156);
  for (int k = 0; k < p.horizon; ++k) {
    const int expected = k < 48 ? 1 : k < 96 ? p.stage_steps : p.coarse_stage_steps;
    EXPECT_EQ(p.steps_of_stage(k), expected) << k;
    EXPECT_EQ(p.stage_offset(k + 1) - p.stage_offset(k), expected) << k;
  }
  EXPECT_EQ(p.stage_offset(0), 0);
  EXPECT_EQ(p.stage_offset(48), 48);
  EXPECT_EQ(p.stage_offset(96), 48 + 48 * 4);
  EXPECT_EQ(p.stage_offset(156), 48 + 48 * 4 + 60 * 8);  // 720 samples
  EXPECT_NEAR(p.horizon_time(), 8.64, 1e-12);
}

TEST(StageGrid, UniformGridWithoutFineAndCoarseStages) {
  CmsParameters p = DefaultParameters();
  p.horizon = 60;
  p.fine_stages = p.coarse_stages = 0;
  for (int k = 0; k <= p.horizon; ++k) EXPECT_EQ(p.stage_offset(k), k * p.stage_steps);
  EXPECT_NEAR(p.horizon_time(), 2.88, 1e-12);
}

// ApplyConfig validates the result (its errors name the key).
void Apply(const std::string& text) {
  ConfigFile config = ConfigFile::Parse(text, "test.cfg");
  CmsParameters p = DefaultParameters();
  ApplyConfig(config, &p);
}

TEST(StageGrid, ConfigRejectsCoarseStagesBeyondTheHorizon) {
  EXPECT_THROW(Apply("horizon = 30\nfine_stages = 16\ncoarse_stages = 15\n"), ConfigError);
  EXPECT_NO_THROW(Apply("horizon = 30\nfine_stages = 16\ncoarse_stages = 14\n"));
  EXPECT_THROW(Apply("coarse_stage_steps = 0\n"), ConfigError);
}

template <typename Model>
void ExpectCoarseStageIsTwoStagesComposed(unsigned seed) {
  CmsParameters p = DefaultParameters();
  ASSERT_EQ(p.coarse_stage_steps, 2 * p.stage_steps);
  const Model model(p, p.stage_steps);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  using State = typename Model::State;
  State x = State::Zero();
  x.template head<kNx>() = p.x_neutral();
  for (int i = 0; i < Model::kStateSize; ++i) x[i] += (i < kNumAxes ? 0.05 : 0.1) * unit(rng);
  VecU u;
  for (int i = 0; i < kNu; ++i) u[i] = 0.5 * p.limits.u_max[i] * unit(rng);
  LinearizedStage<Model::kStateSize> first, second, coarse;
  model.Linearize(x, u, p.stage_steps, &first);
  model.Linearize(first.x_next, u, p.stage_steps, &second);
  model.Linearize(x, u, p.coarse_stage_steps, &coarse);
  const auto scale = [](const auto& m) { return 1.0 + m.cwiseAbs().maxCoeff(); };
  EXPECT_LE((coarse.x_next - second.x_next).cwiseAbs().maxCoeff(), kCompositionTolerance * scale(second.x_next));
  // d x_2 / d x_0 = A(x_1) A(x_0); d x_2 / d u = A(x_1) B(x_0) + B(x_1) (u held over both).
  const auto A = (second.A * first.A).eval();
  const auto B = (second.A * first.B + second.B).eval();
  EXPECT_LE((coarse.A - A).cwiseAbs().maxCoeff(), kCompositionTolerance * scale(A));
  EXPECT_LE((coarse.B - B).cwiseAbs().maxCoeff(), kCompositionTolerance * scale(B));
  // The output is that of the stage's first node.
  EXPECT_LE((coarse.y - first.y).cwiseAbs().maxCoeff(), kCompositionTolerance * scale(first.y));
  EXPECT_LE((coarse.C_x - first.C_x).cwiseAbs().maxCoeff(), kCompositionTolerance * scale(first.C_x));
}

TEST(StageGrid, CoarseStageIsTwoStagesComposedSm) { ExpectCoarseStageIsTwoStagesComposed<PlainStageModel>(3); }
TEST(StageGrid, CoarseStageIsTwoStagesComposedAm) {
  ExpectCoarseStageIsTwoStagesComposed<AugmentedStageModel>(5);
}

}  // namespace
}  // namespace cms
