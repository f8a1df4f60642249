// Seeded random OCP QPs with Gauss-Newton-shaped Hessians (C'WC + diagonal), solved by our solver and by
// Ipopt as a sparse NLP: primal solution and objective agree to 1e-6 relative. Sizes: the controller's
// (16, 8) and (22, 8) with axis dynamics (structured kernels), and small dense cases.
#include <gtest/gtest.h>

#include <random>

#include "online/qp/riccati_ipm_solver.h"
#include "tests/qp/ipopt_reference.h"
#include "tests/qp/test_problems.h"
#include "tests/qp/test_solvers.h"

namespace cms::qp {
namespace {

// The acceptance bar (relative, see MaxRelativePrimalError in test_problems.h).
constexpr double kReferenceTolerance = 1e-6;

using testing::TightOptions;

template <int NX, int NU>
void CheckRandomQps(bool axis_dynamics, int horizon, int count, unsigned seed) {
  std::mt19937 rng(seed);
  testing::RandomQpConfig config;
  config.horizon = horizon;
  config.axis_dynamics = axis_dynamics;
  RiccatiIpmSolver<NX, NU> solver(horizon, TightOptions());
  SolverOptions stable_options = TightOptions();
  stable_options.stable_factorization = true;
  RiccatiIpmSolver<NX, NU> stable(horizon, stable_options);
  for (int i = 0; i < count; ++i) {
    config.fix_x0 = i % 3 != 2;  // Every third problem with a free, bounded x_0.
    const OcpQp<NX, NU> qp = testing::RandomGaussNewtonQp<NX, NU>(config, &rng);
    OcpQpSolution<NX, NU> ours(horizon);
    ASSERT_EQ(solver.Solve(qp, &ours), SolverStatus::kSolved) << i << "\n" << solver.summary().FullReport();
    if (axis_dynamics && NX >= 2 * NU) {
      EXPECT_EQ(solver.summary().num_structured_stages, horizon);
    }
    const testing::IpoptResult ipopt = testing::SolveWithIpopt(testing::ToSparseQp(qp));
    ASSERT_TRUE(ipopt.solved) << i << " Ipopt status " << ipopt.ipopt_status;
    OcpQpSolution<NX, NU> reference(horizon);
    testing::FromSparseSolution(ipopt.z, &reference);
    EXPECT_LE(testing::MaxRelativePrimalError(ours, reference), kReferenceTolerance) << i;
    const double f = Objective(qp, ours), f_ref = Objective(qp, reference);
    EXPECT_NEAR(f, f_ref, kReferenceTolerance * std::max(1.0, std::abs(f_ref))) << i;
    // The problems must exercise the bounds: count the active ones in the reference.
    int active = 0;
    for (int k = 1; k <= horizon; ++k) {
      active += ((reference.x[k] - qp.x_lower[k]).array() < 1e-7).count() +
                ((qp.x_upper[k] - reference.x[k]).array() < 1e-7).count();
    }
    EXPECT_GT(active, 0) << i;
    // The stable (Joseph-form) factorisation on every iteration reaches the same solution.
    OcpQpSolution<NX, NU> stable_solution(horizon);
    ASSERT_EQ(stable.Solve(qp, &stable_solution), SolverStatus::kSolved) << i << "\n"
                                                                      << stable.summary().FullReport();
    EXPECT_EQ(stable.summary().stable_factorizations, stable.summary().iterations) << i;
    EXPECT_LE(testing::MaxRelativePrimalError(stable_solution, reference), kReferenceTolerance) << i;
  }
}

TEST(RandomQpVsIpopt, AxisDynamics16x8) { CheckRandomQps<16, 8>(true, 30, 4, 101); }
TEST(RandomQpVsIpopt, AxisDynamicsWithDenseRows22x8) { CheckRandomQps<22, 8>(true, 30, 4, 202); }
TEST(RandomQpVsIpopt, DenseDynamics22x8) { CheckRandomQps<22, 8>(false, 20, 3, 303); }
TEST(RandomQpVsIpopt, SmallAxis4x2) { CheckRandomQps<4, 2>(true, 40, 6, 404); }
TEST(RandomQpVsIpopt, SmallDense3x2) { CheckRandomQps<3, 2>(false, 25, 6, 505); }
TEST(RandomQpVsIpopt, LongHorizon) { CheckRandomQps<4, 2>(true, 400, 2, 606); }

}  // namespace
}  // namespace cms::qp
