// Checks shared by the solver's known-solution tests (riccati_ipm_solver_test.cc for the small
// hand-made problems, riccati_ipm_solver_standard_test.cc for the controller's sizes): solve and expect
// kSolved; solve and compare with Ipopt's solution of the same QP as a sparse NLP.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "online/qp/riccati_ipm_solver.h"
#include "tests/qp/ipopt_reference.h"
#include "tests/qp/test_problems.h"

namespace cms::qp::testing {

// The acceptance bar for agreement with Ipopt (relative; see MaxRelativePrimalError).
constexpr double kReferenceTolerance = 1e-6;

template <int NX, int NU>
OcpQpSolution<NX, NU> SolveOrFail(const OcpQp<NX, NU>& qp, const SolverOptions& options = TightOptions()) {
  RiccatiIpmSolver<NX, NU> solver(qp.N, options);
  OcpQpSolution<NX, NU> s(qp.N);
  const SolverStatus status = solver.Solve(qp, &s);
  EXPECT_EQ(status, SolverStatus::kSolved) << solver.summary().FullReport();
  return s;
}

template <int NX, int NU>
void ExpectMatchesIpopt(const OcpQp<NX, NU>& qp, const SolverOptions& options = TightOptions(),
                        double primal_tolerance = kReferenceTolerance) {
  const OcpQpSolution<NX, NU> ours = SolveOrFail(qp, options);
  const IpoptResult ipopt = SolveWithIpopt(ToSparseQp(qp));
  ASSERT_TRUE(ipopt.solved) << "Ipopt status " << ipopt.ipopt_status;
  OcpQpSolution<NX, NU> reference(qp.N);
  FromSparseSolution(ipopt.z, &reference);
  EXPECT_LE(MaxRelativePrimalError(ours, reference), primal_tolerance);
  const double f = Objective(qp, ours), f_ref = Objective(qp, reference);
  EXPECT_NEAR(f, f_ref, kReferenceTolerance * std::max(1.0, std::abs(f_ref)));
  EXPECT_NEAR(f_ref, ipopt.objective, 1e-9 * std::max(1.0, std::abs(f_ref)));  // Same objective.
}

}  // namespace cms::qp::testing
