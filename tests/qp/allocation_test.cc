// Solve() never allocates (STYLE.md item 3): cold and warm starts, both problem sizes, and the failure
// paths. Also checks that the allocation guard itself counts what it should.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "online/qp/riccati_ipm_solver.h"
#include "online/qp/standard_problems.h"
#include "tests/common/allocation_counter.h"

namespace cms::qp {
namespace {

using cms::testing::AllocationGuard;
using cms::testing::CountAllocations;

TEST(AllocationGuard, CountsNewMallocAndEigen) {
  AllocationGuard guard;
  auto p = std::make_unique<int>(3);
  std::vector<double> v(100);
  EXPECT_EQ(guard.allocations(), 2) << guard.Report();
  guard.Reset();
  EXPECT_EQ(guard.allocations(), 0);
  if (cms::testing::MallocIsCounted()) {
    // Eigen's heap storage goes through malloc, not operator new.
    EXPECT_EQ(CountAllocations([] { Eigen::MatrixXd m(50, 50); m.setZero(); }), 1);
  }
  EXPECT_EQ(CountAllocations([] { Eigen::Matrix<double, 22, 22> m; m.setIdentity(); }), 0);
}

template <int NX>
void ExpectNoAllocation(WarmStart mode, SolverOptions options = SolverOptions()) {
  const OcpQp<NX, 8> qp = MakeStandardProblem<NX>();
  options.warm_start = mode;
  RiccatiIpmSolver<NX, 8> solver(qp.N, options);
  OcpQpSolution<NX, 8> solution(qp.N);
  RiccatiIpmSolver<NX, 8> cold(qp.N);
  ASSERT_EQ(cold.Solve(qp, &solution), SolverStatus::kSolved);  // The warm start's guess.
  solution.ShiftOneStage();
  SolverStatus status = SolverStatus::kNotSolved;
  AllocationGuard guard;
  status = solver.Solve(qp, &solution);
  const std::int64_t allocations = guard.allocations();
  EXPECT_EQ(status, SolverStatus::kSolved);
  EXPECT_EQ(allocations, 0) << "NX=" << NX << " " << ToString(mode) << ": " << guard.Report();
}

TEST(RiccatiIpmSolver, SolveDoesNotAllocate) {
  ExpectNoAllocation<16>(WarmStart::kCold);
  ExpectNoAllocation<16>(WarmStart::kPrimal);
  ExpectNoAllocation<16>(WarmStart::kPrimalDual);
  ExpectNoAllocation<22>(WarmStart::kCold);
  ExpectNoAllocation<22>(WarmStart::kPrimalDual);
}

TEST(RiccatiIpmSolver, RefinementAndStableFactorizationDoNotAllocate) {
  SolverOptions tight;  // Small mu: the iterative refinement runs.
  tight.tol_complementarity = 1e-12;
  tight.tol_stationarity = 1e-9;
  ExpectNoAllocation<16>(WarmStart::kCold, tight);
  ExpectNoAllocation<22>(WarmStart::kCold, tight);
  SolverOptions stable = tight;
  stable.stable_factorization = true;
  ExpectNoAllocation<22>(WarmStart::kCold, stable);
}

TEST(RiccatiIpmSolver, FailingSolveDoesNotAllocate) {
  OcpQp<16, 8> qp = MakeStandardProblem<16>();
  RiccatiIpmSolver<16, 8> solver(qp.N);
  OcpQpSolution<16, 8> solution(qp.N);
  qp.Q[4](1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(CountAllocations([&] { solver.Solve(qp, &solution); }), 0);
  qp = MakeStandardProblem<16>();
  Eigen::Matrix<double, 16, 1> x0 = qp.x_lower[0];
  x0(0) = 9.09;
  x0(8) = 1.47;
  qp.FixInitialState(x0);
  SolverStatus status = SolverStatus::kNotSolved;
  EXPECT_EQ(CountAllocations([&] { status = solver.Solve(qp, &solution); }), 0);
  EXPECT_EQ(status, SolverStatus::kPrimalInfeasible);
}

}  // namespace
}  // namespace cms::qp
