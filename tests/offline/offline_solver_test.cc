// SolveOffline on short references: Ipopt's derivative checker, exact tracking of a feasible
// reference, feasibility of the solution, warm starts, SM/AM consistency, bad input.
#include "offline/offline_solver.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "io/errors.h"
#include "io/imu_import.h"
#include "offline/offline_trajectory.h"
#include "tests/offline/offline_test_util.h"

namespace cms {
namespace {

using offline_testing::FeasibleCase;
using offline_testing::MakeFeasibleCase;
using offline_testing::ScratchPath;
using offline_testing::ShortPulse;

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A random iterate (seeded) within the limits, for derivative checks away from the rest state.
OfflineSolution RandomIterate(const CmsParameters& p, OfflineModel model, int K, double T,
                              unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  OfflineSolution s;
  s.model = model;
  s.stage_time = T;
  s.q.resize(K + 1, kNumAxes);
  s.v.resize(K + 1, kNumAxes);
  s.u.resize(K + 1, kNumAxes);
  for (int k = 0; k <= K; ++k) {
    for (int i = 0; i < kNumAxes; ++i) {
      const double mid = 0.5 * (p.limits.q_min[i] + p.limits.q_max[i]);
      const double half = 0.5 * std::min(p.limits.q_max[i] - p.limits.q_min[i], 2.0);
      s.q(k, i) = mid + 0.5 * half * unit(rng);
      // 10 % of v_max: the cabin axis' weights (w_v = 5000) make the cost ~1e3 at 50 %, where
      // the checker's forward differences lose the digits its 1e-4 test needs.
      s.v(k, i) = 0.1 * p.limits.v_max[i] * unit(rng);
      s.u(k, i) = 0.5 * p.limits.u_max[i] * unit(rng);
    }
  }
  return s;
}

// Runs Ipopt's derivative checker (no iterations) and returns its output.
std::string DerivativeCheck(OfflineModel model, const std::string& order, int m) {
  const CmsParameters params = DefaultParameters();
  // 0.3 s of a real-looking reference: a few stages keep the dense finite differences fast.
  Recording ref = ShortPulse(SignalChannel::kFy, SignalShape::kDoublet, 2.0, 0.2);
  const int keep = 4 * m + 1;
  ref.time.conservativeResize(keep);
  ref.specific_force.conservativeResize(keep, 3);
  ref.angular_velocity.conservativeResize(keep, 3);
  OfflineOptions options;
  options.model = model;
  options.stage_steps = m;
  options.hessian = OfflineHessian::kExact;
  options.max_iter = 0;
  options.derivative_test = order;
  const std::string log = ScratchPath("derivative_check_" + ToString(model) + order + ".txt");
  options.ipopt_options = {
      {"output_file", log}, {"file_print_level", "4"}, {"derivative_test_print_all", "no"}};
  const OfflineSolution start = RandomIterate(params, model, 4, m * params.sample_time, 11);
  SolveOffline(params, ref, options, &start);
  const std::string text = ReadAll(log);
  std::remove(log.c_str());
  return text;
}

class DerivativeCheckTest : public ::testing::TestWithParam<OfflineModel> {};

TEST_P(DerivativeCheckTest, IpoptFirstOrderPasses) {
  const std::string out = DerivativeCheck(GetParam(), "first-order", 4);
  EXPECT_NE(out.find("No errors detected by derivative checker"), std::string::npos) << out;
}

TEST_P(DerivativeCheckTest, IpoptSecondOrderPasses) {
  const std::string out = DerivativeCheck(GetParam(), "second-order", 2);
  EXPECT_NE(out.find("Starting derivative checker for second derivatives"), std::string::npos)
      << out;
  EXPECT_NE(out.find("No errors detected by derivative checker"), std::string::npos) << out;
}

INSTANTIATE_TEST_SUITE_P(Models, DerivativeCheckTest,
                         ::testing::Values(OfflineModel::kSm, OfflineModel::kAm),
                         [](const auto& info) { return ToString(info.param); });

// A reference produced by the model itself from the neutral state is reachable: with the state and
// input weights zero the optimizer must reproduce it.
class FeasibleTrackingTest : public ::testing::TestWithParam<OfflineModel> {};

TEST_P(FeasibleTrackingTest, TracksAFeasibleReferenceAlmostExactly) {
  CmsParameters params = DefaultParameters();
  params.w_q.setZero();
  params.w_v.setZero();
  params.w_u.setZero();
  params.w_q_terminal.setZero();
  params.w_v_terminal.setZero();
  // The generated motion does not end at rest: drop the terminal velocity bound for this test.
  params.limits.v_max_terminal = params.limits.v_max;
  constexpr int kStages = 50, kM = 4;  // 2.4 s
  const FeasibleCase c = MakeFeasibleCase(params, GetParam(), kStages, kM, 5);
  OfflineOptions options;
  options.model = GetParam();
  options.stage_steps = kM;
  options.tol = 1e-10;  // tracking to 1e-4 RMS needs the optimum to well below that
  const OfflineSolution s = SolveOffline(params, c.reference, options);
  ASSERT_EQ(s.summary.status, OfflineStatus::kSolved) << s.summary.FullReport();
  constexpr double kTrackingRms = 1e-4;  // [m/s^2, rad/s] the acceptance figure
  for (int ch = 0; ch < 6; ++ch)
    EXPECT_LT(s.summary.rms_error[ch], kTrackingRms) << "channel " << ch;
}

INSTANTIATE_TEST_SUITE_P(Models, FeasibleTrackingTest,
                         ::testing::Values(OfflineModel::kSm, OfflineModel::kAm),
                         [](const auto& info) { return ToString(info.param); });

// A demanding reference (a 4 m/s^2 lateral doublet, beyond the sustained reach of the rails) makes
// the solution run into its limits; it must still satisfy the dynamics and every bound.
class FeasibilityTest : public ::testing::TestWithParam<OfflineModel> {};

TEST_P(FeasibilityTest, SolutionSatisfiesDynamicsAndBounds) {
  const CmsParameters p = DefaultParameters();
  const Recording ref = ShortPulse(SignalChannel::kFy, SignalShape::kDoublet, 4.0, 3.0);
  OfflineOptions options;
  options.model = GetParam();
  const OfflineSolution s = SolveOffline(p, ref, options);
  ASSERT_EQ(s.summary.status, OfflineStatus::kSolved) << s.summary.FullReport();
  const int K = s.num_stages();
  // SolveOffline sets bound_relax_factor = 0: Ipopt's iterates stay strictly inside the bounds.
  constexpr double kBoundSlack = 0.0;
  // [m, m/s, w]: the dynamics are satisfied to round-off (Ipopt's constraint violation ~1e-12).
  constexpr double kDynamicsTolerance = 1e-9;
  EXPECT_LT(s.summary.max_dynamics_violation, kDynamicsTolerance);
  const double T = s.stage_time;
  const double cq = 0.5 * (s.stage_steps + 1) * s.stage_steps * p.sample_time * p.sample_time;
  bool touched_a_limit = false;
  for (int k = 0; k <= K; ++k) {
    for (int i = 0; i < kNumAxes; ++i) {
      const double slack_q = kBoundSlack * std::max(1.0, std::abs(p.limits.q_max[i]));
      EXPECT_GE(s.q(k, i), p.limits.q_min[i] - slack_q) << k << " " << i;
      EXPECT_LE(s.q(k, i), p.limits.q_max[i] + slack_q) << k << " " << i;
      const double v_bound =
          k == K ? std::min(p.limits.v_max[i], p.limits.v_max_terminal[i]) : p.limits.v_max[i];
      EXPECT_LE(std::abs(s.v(k, i)), v_bound + kBoundSlack) << k << " " << i;
      EXPECT_LE(std::abs(s.u(k, i)), p.limits.u_max[i] + kBoundSlack) << k << " " << i;
      if (k < K) {
        // Axis dynamics (eq. 6) directly on the stored rows.
        EXPECT_NEAR(s.q(k + 1, i), s.q(k, i) + T * s.v(k, i) + cq * s.u(k, i), kDynamicsTolerance);
        EXPECT_NEAR(s.v(k + 1, i), s.v(k, i) + T * s.u(k, i), kDynamicsTolerance);
        touched_a_limit |= std::abs(s.u(k, i)) > p.limits.u_max[i] * (1 - 1e-3) ||
                           s.q(k, i) > p.limits.q_max[i] - 1e-3 ||
                           s.q(k, i) < p.limits.q_min[i] + 1e-3;
      }
    }
  }
  EXPECT_TRUE(touched_a_limit) << "the reference was meant to be beyond reach";
  EXPECT_EQ(Eigen::VectorXd(s.q.row(0).transpose()), p.q_neutral);
  EXPECT_TRUE(s.v.row(0).isZero(0.0));
  EXPECT_TRUE(s.u.row(K).isZero(0.0));
}

INSTANTIATE_TEST_SUITE_P(Models, FeasibilityTest,
                         ::testing::Values(OfflineModel::kSm, OfflineModel::kAm),
                         [](const auto& info) { return ToString(info.param); });

class WarmStartTest : public ::testing::TestWithParam<OfflineModel> {};

TEST_P(WarmStartTest, FromASolutionFileConvergesInVeryFewIterations) {
  const CmsParameters p = DefaultParameters();
  const Recording ref = ShortPulse(SignalChannel::kFx, SignalShape::kPulse, 2.0, 1.0);
  OfflineOptions options;
  options.model = GetParam();
  const OfflineSolution cold = SolveOffline(p, ref, options);
  ASSERT_EQ(cold.summary.status, OfflineStatus::kSolved);
  const std::string path = ScratchPath("warm_" + ToString(GetParam()) + ".h5");
  WriteOfflineSolution(cold, path);
  const OfflineSolution from_file = ReadOfflineSolution(path);
  std::remove(path.c_str());
  const OfflineSolution warm = SolveOffline(p, ref, options, &from_file);
  ASSERT_EQ(warm.summary.status, OfflineStatus::kSolved) << warm.summary.FullReport();
  // "Very few": a primal-only warm start (the file holds no multipliers) still has to rebuild the
  // bound multipliers from a small barrier parameter.
  constexpr int kFewIterations = 10;
  EXPECT_LE(warm.summary.iterations, kFewIterations)
      << "cold start took " << cold.summary.iterations;
  EXPECT_LT(warm.summary.iterations, cold.summary.iterations);
  constexpr double kSameOptimum = 1e-6;  // relative, both solved to tol 1e-6
  EXPECT_NEAR(warm.summary.objective, cold.summary.objective,
              kSameOptimum * cold.summary.objective);
  // In process, with Ipopt's multipliers, it takes fewer still.
  const OfflineSolution warm_in_process = SolveOffline(p, ref, options, &cold);
  EXPECT_EQ(warm_in_process.summary.status, OfflineStatus::kSolved);
  EXPECT_LE(warm_in_process.summary.iterations, warm.summary.iterations);
}

INSTANTIATE_TEST_SUITE_P(Models, WarmStartTest,
                         ::testing::Values(OfflineModel::kSm, OfflineModel::kAm),
                         [](const auto& info) { return ToString(info.param); });

TEST(OfflineConsistencyTest, AmWithoutVibrationEqualsSm) {
  const CmsParameters p = offline_testing::WithoutVibration(DefaultParameters());
  const Recording ref = ShortPulse(SignalChannel::kOmegaZ, SignalShape::kTriangle, 1.0, 1.0);
  OfflineOptions options;
  options.tol = 1e-9;
  const OfflineSolution sm = SolveOffline(p, ref, options);
  options.model = OfflineModel::kAm;
  const OfflineSolution am = SolveOffline(p, ref, options);
  ASSERT_EQ(sm.summary.status, OfflineStatus::kSolved) << sm.summary.FullReport();
  ASSERT_EQ(am.summary.status, OfflineStatus::kSolved) << am.summary.FullReport();
  // Same problem in other variables: both optima agree to the solver tolerance.
  constexpr double kSameSolution = 1e-5;
  EXPECT_NEAR(am.summary.objective, sm.summary.objective, 1e-7 * sm.summary.objective);
  EXPECT_LT((am.q - sm.q).lpNorm<Eigen::Infinity>(), kSameSolution);
  EXPECT_LT((am.v - sm.v).lpNorm<Eigen::Infinity>(), kSameSolution);
  EXPECT_LT((am.u - sm.u).lpNorm<Eigen::Infinity>(), kSameSolution);
  EXPECT_LT((am.y_model - sm.y_model).lpNorm<Eigen::Infinity>(), kSameSolution);
}

TEST(OfflineConsistencyTest, AmDiffersFromSmWithTheVibrationModel) {
  // The converse, so that the test above can fail: with Table IV's model the solutions differ.
  const CmsParameters p = DefaultParameters();
  const Recording ref = ShortPulse(SignalChannel::kFx, SignalShape::kDoublet, 2.0, 1.0);
  OfflineOptions options;
  const OfflineSolution sm = SolveOffline(p, ref, options);
  options.model = OfflineModel::kAm;
  const OfflineSolution am = SolveOffline(p, ref, options);
  EXPECT_GT((am.u - sm.u).lpNorm<Eigen::Infinity>(), 1e-2);
}

TEST(OfflineInputTest, ReferenceTooShortForOneStage) {
  const CmsParameters p = DefaultParameters();
  Recording r = ShortPulse(SignalChannel::kFx, SignalShape::kPulse, 1.0, 1.0);
  r.time.conservativeResize(4);  // 3 steps < m = 4
  r.specific_force.conservativeResize(4, 3);
  r.angular_velocity.conservativeResize(4, 3);
  try {
    SolveOffline(p, r, OfflineOptions());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("too short for one stage"), std::string::npos) << e.what();
  }
  // One more sample is one stage: fine.
  EXPECT_EQ(
      StageReference(p, ShortPulse(SignalChannel::kFx, SignalShape::kPulse, 1.0, 1.0), 4).size() >
          1,
      true);
}

TEST(OfflineInputTest, SampleTimeNotAMultipleOfTs) {
  const CmsParameters p = DefaultParameters();
  Recording r = ShortPulse(SignalChannel::kFx, SignalShape::kPulse, 1.0, 1.0);
  r.sample_time = 0.010;
  EXPECT_THROW(StageReference(p, r, 4), InputError);
  r.sample_time = 0.018;  // 1.5 ts
  EXPECT_THROW(StageReference(p, r, 4), InputError);
}

TEST(OfflineInputTest, ReferenceAtTwiceTsIsInterpolatedAtTheStageTimes) {
  const CmsParameters p = DefaultParameters();
  Recording r = ShortPulse(SignalChannel::kFx, SignalShape::kTriangle, 1.0, 1.0);
  r.sample_time = 2 * p.sample_time;
  Eigen::VectorXd times;
  const std::vector<VecY> ref = StageReference(p, r, 3, &times);  // T = 1.5 recording samples
  ASSERT_GT(ref.size(), 3u);
  EXPECT_DOUBLE_EQ(ref[1][0], 0.5 * (r.specific_force(1, 0) + r.specific_force(2, 0)));
  EXPECT_DOUBLE_EQ(ref[2][0], r.specific_force(3, 0));
  EXPECT_NEAR(times[2], r.time[0] + 6 * p.sample_time, 1e-12);
}

TEST(OfflineInputTest, WarmStartOfAnotherModelOrLength) {
  const CmsParameters p = DefaultParameters();
  const Recording ref = ShortPulse(SignalChannel::kFx, SignalShape::kPulse, 1.0, 1.0);
  const Eigen::Index K = static_cast<Eigen::Index>(StageReference(p, ref, 4).size()) - 1;
  OfflineSolution other_model = RandomIterate(p, OfflineModel::kAm, K, 0.048, 1);
  EXPECT_THROW(SolveOffline(p, ref, OfflineOptions(), &other_model), InputError);
  OfflineSolution other_length = RandomIterate(p, OfflineModel::kSm, K - 1, 0.048, 1);
  EXPECT_THROW(SolveOffline(p, ref, OfflineOptions(), &other_length), InputError);
  OfflineSolution other_stage = RandomIterate(p, OfflineModel::kSm, K, 0.036, 1);
  EXPECT_THROW(SolveOffline(p, ref, OfflineOptions(), &other_stage), InputError);
}

TEST(OfflineOptionsTest, ValidateRejectsNonsense) {
  std::string why;
  OfflineOptions o;
  EXPECT_TRUE(o.Validate(&why));
  o.tol = 0;
  EXPECT_FALSE(o.Validate(&why));
  EXPECT_NE(why.find("tol"), std::string::npos);
  o = OfflineOptions();
  o.derivative_test = "second-order";  // needs the exact Hessian
  EXPECT_FALSE(o.Validate(&why));
  o.hessian = OfflineHessian::kExact;
  EXPECT_TRUE(o.Validate(&why));
  o = OfflineOptions();
  o.hybrid_stall_iterations = -1;
  EXPECT_FALSE(o.Validate(&why));
  o = OfflineOptions();
  o.hybrid_stall_ratio = 0.0;
  EXPECT_FALSE(o.Validate(&why));
  OfflineHessian h;
  EXPECT_TRUE(ParseOfflineHessian("hybrid", &h));
  EXPECT_EQ(h, OfflineHessian::kHybrid);
  EXPECT_TRUE(ParseOfflineHessian("lbfgs", &h));
  EXPECT_EQ(h, OfflineHessian::kLbfgs);
  EXPECT_FALSE(ParseOfflineHessian("newton", &h));
  EXPECT_EQ(ToString(OfflineStatus::kNotSolved), "not_solved");
  EXPECT_EQ(OfflineSummary().status, OfflineStatus::kNotSolved);
}

TEST(OfflineSolverTest, NotConvergedIsReportedNotThrown) {
  const CmsParameters p = DefaultParameters();
  const Recording ref = ShortPulse(SignalChannel::kFx, SignalShape::kPulse, 2.0, 1.0);
  OfflineOptions options;
  options.max_iter = 2;
  const OfflineSolution s = SolveOffline(p, ref, options);
  EXPECT_EQ(s.summary.status, OfflineStatus::kMaxIterations);
  EXPECT_FALSE(Converged(s.summary.status));
  EXPECT_EQ(s.q.rows(), s.num_stages() + 1);
  const Trajectory t = ToTrajectory(s);
  EXPECT_EQ(t.status, "max_iterations");
  EXPECT_EQ(t.model, "SM");
}

TEST(OfflineSolverTest, LbfgsRunsAndDescends) {
  // Ipopt's L-BFGS is no match for this problem (Table III's weights span 1e-2 to 2.5e7, see
  // docs/offline.md): it is an option, so check only that it is wired and makes progress.
  const CmsParameters p = DefaultParameters();
  const Recording ref = ShortPulse(SignalChannel::kOmegaX, SignalShape::kTriangleDoublet, 0.3, 1.0);
  OfflineOptions options;
  options.hessian = OfflineHessian::kLbfgs;
  options.max_iter = 0;
  const OfflineSolution start = SolveOffline(p, ref, options);
  options.max_iter = 20;
  const OfflineSolution lbfgs = SolveOffline(p, ref, options);
  EXPECT_EQ(lbfgs.summary.iterations, 20);
  EXPECT_LT(lbfgs.summary.objective, 0.7 * start.summary.objective);
  EXPECT_LT(lbfgs.summary.max_dynamics_violation, 1e-9);
}

TEST(OfflineSolverTest, ExactAndHybridHessiansReachTheGaussNewtonOptimum) {
  const CmsParameters p = DefaultParameters();
  Recording ref = ShortPulse(SignalChannel::kFz, SignalShape::kPulse, 1.0, 0.5);
  OfflineOptions options;
  options.tol = 1e-8;
  options.stage_steps = 8;  // few stages: the exact Hessian costs about a millisecond a stage
  options.hessian = OfflineHessian::kGaussNewton;
  const OfflineSolution gn = SolveOffline(p, ref, options);
  options.hessian = OfflineHessian::kExact;
  const OfflineSolution exact = SolveOffline(p, ref, options);
  ASSERT_EQ(exact.summary.status, OfflineStatus::kSolved) << exact.summary.FullReport();
  EXPECT_NEAR(exact.summary.objective, gn.summary.objective, 1e-6 * gn.summary.objective);
  options.hessian = OfflineHessian::kHybrid;
  options.hybrid_switch_mu = 1e-6;  // switch early, so that the exact part surely runs
  options.hybrid_stall_iterations = 0;  // on mu alone
  const OfflineSolution hybrid = SolveOffline(p, ref, options);
  ASSERT_EQ(hybrid.summary.status, OfflineStatus::kSolved) << hybrid.summary.FullReport();
  EXPECT_GE(hybrid.summary.exact_hessian_from, 0);
  EXPECT_NEAR(hybrid.summary.objective, gn.summary.objective, 1e-6 * gn.summary.objective);
}

TEST(OfflineSolverTest, DefaultHybridStaysGaussNewtonWhereItConvergesFast) {
  // The first 8 s of the bundled city drive: Gauss-Newton gains x0.2-0.3 an iteration once mu is
  // at its floor (22 iterations), so the default (hybrid) never switches and takes its iterates.
  const CmsParameters p = DefaultParameters();
  const Recording drive = LoadBundledRecording();
  const Eigen::Index keep = 8.0 / drive.sample_time + 1;
  Recording ref = drive;
  ref.time.conservativeResize(keep);
  ref.specific_force.conservativeResize(keep, 3);
  ref.angular_velocity.conservativeResize(keep, 3);
  OfflineOptions options;
  ASSERT_EQ(options.hessian, OfflineHessian::kHybrid);
  const OfflineSolution hybrid = SolveOffline(p, ref, options);
  ASSERT_EQ(hybrid.summary.status, OfflineStatus::kSolved) << hybrid.summary.FullReport();
  EXPECT_EQ(hybrid.summary.exact_hessian_from, -1);
  options.hessian = OfflineHessian::kGaussNewton;
  const OfflineSolution gn = SolveOffline(p, ref, options);
  EXPECT_EQ(gn.summary.exact_hessian_from, -1);
  EXPECT_EQ(hybrid.summary.iterations, gn.summary.iterations);
  EXPECT_EQ(hybrid.summary.objective, gn.summary.objective);  // the same iterates
}

TEST(OfflineSolverTest, DefaultHybridSwitchesWhenGaussNewtonStalls) {
  // The paper's 1 s f_x pulse at 4 m/s^2, beyond the simulator's reach: at the barrier floor
  // Gauss-Newton gains only x0.8-0.9 an iteration (86 iterations measured); the default switches
  // to the exact Hessian once that is seen over 3 iterations and converges in 24.
  const CmsParameters p = DefaultParameters();
  SyntheticSignalOptions pulse;  // as cms_signal makes it: 3 s at rest before, 5 s after
  pulse.shape = SignalShape::kPulse;
  pulse.channel = SignalChannel::kFx;
  pulse.amplitude = 4.0;
  pulse.duration = 1.0;
  const Recording ref = MakeSyntheticSignal(pulse);
  OfflineOptions options;
  const OfflineSolution hybrid = SolveOffline(p, ref, options);
  ASSERT_EQ(hybrid.summary.status, OfflineStatus::kSolved) << hybrid.summary.FullReport();
  EXPECT_GE(hybrid.summary.exact_hessian_from, 0);
  options.hessian = OfflineHessian::kGaussNewton;
  const OfflineSolution gn = SolveOffline(p, ref, options);
  ASSERT_EQ(gn.summary.status, OfflineStatus::kSolved) << gn.summary.FullReport();
  // Measured 24 against 86; half is a wide margin for rounding differences.
  EXPECT_LT(hybrid.summary.iterations, gn.summary.iterations / 2);
  EXPECT_GT(hybrid.summary.exact_hessian_from, hybrid.summary.iterations / 2);  // not at once
  EXPECT_NEAR(hybrid.summary.objective, gn.summary.objective, 1e-6 * gn.summary.objective);
  EXPECT_LT(hybrid.summary.max_dynamics_violation, 1e-9);
}

TEST(OfflineSolverTest, RefinementOnDemandReachesTheSameOptimum) {
  // SolveOffline sets min_refinement_steps = 0 (Ipopt refines only when a solve misses its
  // residual test); Ipopt's default forces one refinement a solve. Same problem, same optimum.
  const CmsParameters p = DefaultParameters();
  const Recording ref = ShortPulse(SignalChannel::kFx, SignalShape::kDoublet, 2.0, 1.0);
  OfflineOptions options;
  const OfflineSolution on_demand = SolveOffline(p, ref, options);
  options.ipopt_options = {{"min_refinement_steps", "1"}};
  const OfflineSolution forced = SolveOffline(p, ref, options);
  ASSERT_EQ(on_demand.summary.status, OfflineStatus::kSolved) << on_demand.summary.FullReport();
  ASSERT_EQ(forced.summary.status, OfflineStatus::kSolved) << forced.summary.FullReport();
  EXPECT_NEAR(on_demand.summary.objective, forced.summary.objective,
              1e-8 * forced.summary.objective);
  EXPECT_LE(std::abs(on_demand.summary.iterations - forced.summary.iterations), 2);
  EXPECT_LT(on_demand.summary.max_dynamics_violation, 1e-9);
}

}  // namespace
}  // namespace cms
