// The Riccati interior-point solver at the controller's sizes (n_x = 16, 22; n_u = 8): the standard
// problems against Ipopt at tight and default tolerances, structured against dense kernels, warm
// start, and failures reported rather than crashed on (infeasible, non-finite data and iterates,
// iteration limit). Small known-solution problems: riccati_ipm_solver_test.cc.
#include "online/qp/riccati_ipm_solver.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <limits>

#include "online/qp/standard_problems.h"
#include "tests/qp/ipopt_reference.h"
#include "tests/qp/solver_checks.h"
#include "tests/qp/test_problems.h"
#include "tests/qp/test_solvers.h"

namespace cms::qp {
namespace {

using testing::ExpectMatchesIpopt;
using testing::kReferenceTolerance;
using testing::MaxRelativePrimalError;
using testing::TightOptions;

TEST(RiccatiIpmSolver, StandardProblemsMatchIpopt) {
  // The rail position at the horizon end has curvature 2 * 0.03^2 (Table III): a stationarity
  // residual r moves it by about r / 2e-3, hence the tighter tol_stationarity.
  SolverOptions options = TightOptions();
  options.tol_stationarity = 1e-9;
  ExpectMatchesIpopt(MakeStandardProblem<16>(), options, kReferenceTolerance);
  ExpectMatchesIpopt(MakeStandardProblem<22>(), options, kReferenceTolerance);
}

TEST(RiccatiIpmSolver, DefaultTolerancesOnStandardProblems) {
  // What the controller runs (mu <= 1e-8). The objective agrees to 1e-6 relative; the primal error is
  // largest in weakly weighted directions (the rail position at the horizon end, weight 0.03^2), where
  // a residual of 1e-9 moves the solution by about 1e-5: bound it by this named tolerance.
  constexpr double kDefaultPrimalTolerance = 1e-4;
  const OcpQp<22, 8> qp = MakeStandardProblem<22>();
  RiccatiIpmSolver<22, 8> solver(qp.N);
  OcpQpSolution<22, 8> ours(qp.N);
  ASSERT_EQ(solver.Solve(qp, &ours), SolverStatus::kSolved);
  EXPECT_LE(solver.summary().iterations, 15);
  const testing::IpoptResult ipopt = testing::SolveWithIpopt(testing::ToSparseQp(qp));
  ASSERT_TRUE(ipopt.solved);
  OcpQpSolution<22, 8> reference(qp.N);
  testing::FromSparseSolution(ipopt.z, &reference);
  EXPECT_LE(MaxRelativePrimalError(ours, reference), kDefaultPrimalTolerance);
  EXPECT_NEAR(Objective(qp, ours), ipopt.objective, kReferenceTolerance * std::abs(ipopt.objective));
}

TEST(RiccatiIpmSolver, StructuredAndDenseKernelsAgree) {
  const OcpQp<22, 8> qp = MakeStandardProblem<22>();
  SolverOptions dense = TightOptions();
  dense.exploit_structure = false;
  RiccatiIpmSolver<22, 8> a(qp.N, TightOptions()), b(qp.N, dense);
  OcpQpSolution<22, 8> sa(qp.N), sb(qp.N);
  ASSERT_EQ(a.Solve(qp, &sa), SolverStatus::kSolved);
  ASSERT_EQ(b.Solve(qp, &sb), SolverStatus::kSolved);
  EXPECT_EQ(a.summary().num_structured_stages, qp.N);
  EXPECT_EQ(b.summary().num_structured_stages, 0);
  EXPECT_EQ(a.summary().iterations, b.summary().iterations);
  EXPECT_LE(MaxRelativePrimalError(sa, sb), 1e-9);  // Same iterates up to rounding.
}

// ---- Warm start ---------------------------------------------------------------------------------

TEST(RiccatiIpmSolver, WarmStartFromShiftedSolution) {
  StandardProblemConfig config;
  const OcpQp<16, 8> qp = MakeStandardProblem<16>(config);
  SolverOptions tight = TightOptions();
  tight.tol_stationarity = 1e-9;  // See StandardProblemsMatchIpopt.
  RiccatiIpmSolver<16, 8> cold(qp.N, tight);
  OcpQpSolution<16, 8> s(qp.N);
  ASSERT_EQ(cold.Solve(qp, &s), SolverStatus::kSolved);
  config.time_offset = 0.048;
  OcpQp<16, 8> next = MakeStandardProblem<16>(config);
  next.FixInitialState(s.x[1]);
  OcpQpSolution<16, 8> reference(qp.N);
  ASSERT_EQ(cold.Solve(next, &reference), SolverStatus::kSolved);
  for (WarmStart mode : {WarmStart::kPrimal, WarmStart::kPrimalDual}) {
    SolverOptions options = tight;
    options.warm_start = mode;
    RiccatiIpmSolver<16, 8> warm(qp.N, options);
    OcpQpSolution<16, 8> guess = s;
    guess.ShiftOneStage();
    ASSERT_EQ(warm.Solve(next, &guess), SolverStatus::kSolved) << ToString(mode);
    // Same weakly determined direction as in StandardProblemsMatchIpopt.
    EXPECT_LE(MaxRelativePrimalError(guess, reference), 1e-5) << ToString(mode);
    EXPECT_LE(warm.summary().iterations, cold.summary().iterations + 2) << ToString(mode);
  }
}

// ---- Failures are reported, not crashed on --------------------------------------------------------

TEST(RiccatiIpmSolver, InfeasibleProblemIsReported) {
  // x_1 = x_0 + u_0 with x_0 = 0, |u_0| <= 1 and x_1 >= 5.
  OcpQp<1, 1> tiny(3);
  for (int k = 0; k < 3; ++k) {
    tiny.B[k].setOnes();
    tiny.R[k].setOnes();
    tiny.u_lower[k].setConstant(-1.0);
    tiny.u_upper[k].setConstant(1.0);
  }
  for (int k = 0; k <= 3; ++k) tiny.Q[k].setOnes();
  tiny.FixInitialState(Eigen::Matrix<double, 1, 1>::Zero());
  tiny.x_lower[1].setConstant(5.0);
  RiccatiIpmSolver<1, 1> s1(3);
  OcpQpSolution<1, 1> sol1(3);
  EXPECT_EQ(s1.Solve(tiny, &sol1), SolverStatus::kPrimalInfeasible) << s1.summary().FullReport();

  // The rail 1 cm before its end at full speed cannot stop within its acceleration limit.
  OcpQp<16, 8> qp = MakeStandardProblem<16>();
  Eigen::Matrix<double, 16, 1> x0 = qp.x_lower[0];
  x0(0) = 9.09;
  x0(8) = 1.47;
  qp.FixInitialState(x0);
  RiccatiIpmSolver<16, 8> solver(qp.N);
  OcpQpSolution<16, 8> s(qp.N);
  EXPECT_EQ(solver.Solve(qp, &s), SolverStatus::kPrimalInfeasible) << solver.summary().FullReport();

  // Crossed bounds are infeasible before any iteration.
  qp = MakeStandardProblem<16>();
  qp.u_lower[5](2) = 1.0;
  qp.u_upper[5](2) = 0.5;
  EXPECT_EQ(solver.Solve(qp, &s), SolverStatus::kPrimalInfeasible);
  EXPECT_EQ(solver.summary().iterations, 0);
}

// A NaN in a warm-start iterate (x, u or pi) must end the solve as non_finite_iterate, not as a
// "solved" or a crash: the residual norms have to propagate it (they are the only check).
TEST(RiccatiIpmSolver, NonFiniteWarmStartIterateIsReported) {
  const OcpQp<22, 8> qp = MakeStandardProblem<22>();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int which = 0; which < 3; ++which) {
    SolverOptions options;
    options.warm_start = WarmStart::kPrimalDual;
    RiccatiIpmSolver<22, 8> solver(qp.N, options);
    OcpQpSolution<22, 8> s(qp.N);
    if (which == 0) s.x[17](19) = nan;  // A vibration state: reaches rx, ru, e only via products.
    if (which == 1) s.u[30](2) = nan;
    if (which == 2) s.pi[44](20) = nan;
    EXPECT_EQ(solver.Solve(qp, &s), SolverStatus::kNonFiniteIterate) << which;
  }
}

TEST(RiccatiIpmSolver, NonFiniteDataIsReported) {
  const OcpQp<16, 8> good = MakeStandardProblem<16>();
  RiccatiIpmSolver<16, 8> solver(good.N);
  OcpQpSolution<16, 8> s(good.N);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<OcpQp<16, 8>> bad(6, good);
  bad[0].Q[3](2, 2) = nan;
  bad[1].q[good.N](0) = kInfinity;
  bad[2].A[10](4, 1) = nan;
  bad[3].x_lower[7](3) = nan;
  bad[4].u_lower[2](0) = kInfinity;  // A lower bound of +inf.
  bad[5].b[0](0) = -kInfinity;
  for (std::size_t i = 0; i < bad.size(); ++i) {
    EXPECT_EQ(solver.Solve(bad[i], &s), SolverStatus::kNonFiniteData) << i;
  }
  EXPECT_EQ(solver.Solve(good, &s), SolverStatus::kSolved);  // Still usable afterwards.
}

TEST(RiccatiIpmSolver, MaxIterationsAndSummary) {
  const OcpQp<16, 8> qp = MakeStandardProblem<16>();
  SolverOptions options;
  options.max_iterations = 2;
  RiccatiIpmSolver<16, 8> solver(qp.N, options);
  EXPECT_EQ(solver.summary().status, SolverStatus::kNotSolved);
  OcpQpSolution<16, 8> s(qp.N);
  EXPECT_EQ(solver.Solve(qp, &s), SolverStatus::kMaxIterations);
  EXPECT_EQ(solver.summary().iterations, 2);
  EXPECT_EQ(solver.summary().iteration_stats.size(), 3u);  // Two steps and the final residuals.
  EXPECT_NE(solver.summary().BriefReport().find("status=max_iterations"), std::string::npos);
  EXPECT_THROW(solver.Solve(MakeStandardProblem<16>(StandardProblemConfig{30}), &s),
               std::invalid_argument);
}

}  // namespace
}  // namespace cms::qp
