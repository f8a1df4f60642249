// Known-solution QPs for the Riccati interior-point solver at small sizes: unconstrained LQR against
// the textbook Riccati recursion, separable problems whose solution is a projection, fixed / partially
// fixed / free x_0, infinite bounds, degenerate and ill-conditioned cases, a non-convex problem, and
// the solver's option checks. The controller's sizes (standard problems, warm start, infeasible and
// non-finite data): riccati_ipm_solver_standard_test.cc, in the same test program.
#include "online/qp/riccati_ipm_solver.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "tests/qp/ipopt_reference.h"
#include "tests/qp/solver_checks.h"
#include "tests/qp/test_problems.h"
#include "tests/qp/test_solvers.h"

namespace cms::qp {
namespace {

using testing::ExpectMatchesIpopt;
using testing::MaxRelativePrimalError;
using testing::SolveOrFail;
using testing::TightOptions;

// Closed-form and projection solutions are exact; the interior-point iterate at the tight tolerances
// below is within about 1e-9 of them in the primal variables on these well-scaled problems.
constexpr double kExactTolerance = 1e-8;

// ---- Unconstrained LQR -----------------------------------------------------------------------------

TEST(RiccatiIpmSolver, UnconstrainedLqrMatchesRiccatiClosedForm) {
  constexpr int NX = 4, NU = 2, N = 30;
  std::mt19937 rng(1);
  std::normal_distribution<double> normal;
  auto randn = [&](int r, int c) {
    Eigen::MatrixXd m(r, c);
    for (int i = 0; i < m.size(); ++i) m(i) = normal(rng);
    return m;
  };
  OcpQp<NX, NU> qp(N);
  const Eigen::Matrix4d A = Eigen::Matrix4d::Identity() + 0.2 * randn(4, 4);
  const Eigen::Matrix<double, 4, 2> B = randn(4, 2);
  Eigen::MatrixXd C = randn(6, 6);
  Eigen::MatrixXd H = C.transpose() * C + 0.1 * Eigen::MatrixXd::Identity(6, 6);
  for (int k = 0; k < N; ++k) {
    qp.A[k] = A;
    qp.B[k] = B;
    qp.Q[k] = H.topLeftCorner(4, 4);
    qp.S[k] = H.bottomLeftCorner(2, 4);
    qp.R[k] = H.bottomRightCorner(2, 2);
  }
  qp.Q[N] = 2.0 * Eigen::Matrix4d::Identity();
  const Eigen::Vector4d x0(1.0, -2.0, 0.5, 3.0);
  qp.FixInitialState(x0);

  // Textbook Riccati recursion with cross term S.
  std::vector<Eigen::Matrix4d> P(N + 1);
  std::vector<Eigen::Matrix<double, 2, 4>> K(N);
  P[N] = qp.Q[N];
  for (int k = N - 1; k >= 0; --k) {
    const Eigen::Matrix2d Rb = qp.R[k] + B.transpose() * P[k + 1] * B;
    const Eigen::Matrix<double, 2, 4> Sb = qp.S[k] + B.transpose() * P[k + 1] * A;
    K[k] = Rb.ldlt().solve(Sb);
    P[k] = qp.Q[k] + A.transpose() * P[k + 1] * A - Sb.transpose() * K[k];
  }

  RiccatiIpmSolver<NX, NU> solver(N, TightOptions());
  OcpQpSolution<NX, NU> s(N);
  ASSERT_EQ(solver.Solve(qp, &s), SolverStatus::kSolved);
  EXPECT_EQ(solver.summary().num_bounds, 0);
  EXPECT_TRUE(solver.summary().x0_eliminated);
  EXPECT_LE(solver.summary().iterations, 1);  // No bounds: one exact Newton step.
  const double f_closed = 0.5 * x0.dot(P[0] * x0);
  EXPECT_NEAR(Objective(qp, s), f_closed, kExactTolerance * std::abs(f_closed));
  Eigen::Vector4d x = x0;
  for (int k = 0; k < N; ++k) {
    const Eigen::Vector2d u = -K[k] * x;
    EXPECT_LE((s.u[k] - u).lpNorm<Eigen::Infinity>(), kExactTolerance * (1.0 + u.norm())) << k;
    EXPECT_LE((s.x[k] - x).lpNorm<Eigen::Infinity>(), kExactTolerance * (1.0 + x.norm())) << k;
    // The dynamics multiplier is the gradient of the cost-to-go at x_{k+1}.
    x = A * x + B * u;
    EXPECT_LE((s.pi[k] - P[k + 1] * x).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + (P[k + 1] * x).norm()));
  }
}

// ---- Separable problems: the solution is a projection ------------------------------------------

// A = 0, B = 0: x_{k+1} = b_k. With Q = diag(a), q = -a .* t and R = diag(c), r = -c .* s, the solution
// is x_0 = clip(t, bounds) (x_0 free), u_k = clip(s_k, bounds), x_{k+1} = b_k.
struct ProjectionProblem {
  static constexpr int NX = 3, NU = 2, N = 6;
  OcpQp<NX, NU> qp{N};
  OcpQpSolution<NX, NU> expected{N};
};

ProjectionProblem MakeProjectionProblem() {
  ProjectionProblem p;
  auto& qp = p.qp;
  for (int k = 0; k <= qp.N; ++k) {
    qp.Q[k] = Eigen::Vector3d(1.0, 2.0, 3.0).asDiagonal();
    if (k < qp.N) {
      qp.A[k].setZero();
      qp.B[k].setZero();
      qp.b[k] = Eigen::Vector3d(0.1 * k, -0.2, 0.3);
      qp.R[k] = Eigen::Vector2d(1.0, 4.0).asDiagonal();
      const Eigen::Vector2d target(3.0 * std::sin(k), 2.0 * std::cos(k));
      qp.r[k] = -(qp.R[k] * target);
      qp.u_lower[k] = Eigen::Vector2d(-1.0, -kInfinity);
      qp.u_upper[k] = Eigen::Vector2d(1.0, 0.5);
      p.expected.u[k] = target.cwiseMax(qp.u_lower[k]).cwiseMin(qp.u_upper[k]);
      p.expected.x[k + 1] = qp.b[k];
    }
  }
  const Eigen::Vector3d t(5.0, -5.0, 0.2);
  qp.q[0] = -(qp.Q[0] * t);
  qp.x_lower[0] = Eigen::Vector3d(-1.0, -1.0, -1.0);
  qp.x_upper[0] = Eigen::Vector3d(1.0, kInfinity, 1.0);
  p.expected.x[0] = t.cwiseMax(qp.x_lower[0]).cwiseMin(qp.x_upper[0]);
  // Stages 1..N: x is determined by b; wide bounds, quadratic terms without influence on the argmin.
  for (int k = 1; k <= qp.N; ++k) {
    qp.x_lower[k].setConstant(-10.0);
    qp.x_upper[k].setConstant(10.0);
  }
  return p;
}

TEST(RiccatiIpmSolver, ActiveBoundsGiveTheProjection) {
  const ProjectionProblem p = MakeProjectionProblem();
  RiccatiIpmSolver<3, 2> solver(p.qp.N, TightOptions());
  OcpQpSolution<3, 2> s(p.qp.N);
  ASSERT_EQ(solver.Solve(p.qp, &s), SolverStatus::kSolved) << solver.summary().FullReport();
  EXPECT_FALSE(solver.summary().x0_eliminated);
  EXPECT_LE(MaxRelativePrimalError(s, p.expected), kExactTolerance);
  // Multipliers of the active bounds: the gradient that the bound holds back.
  // u_0 target (0, 2): u_0[1] = 0.5 is held by lam_upper = R (2 - 0.5) = 6.
  EXPECT_NEAR(s.lam_u_upper[0](1), 6.0, 1e-7);
  EXPECT_NEAR(s.lam_u_lower[0](1), 0.0, 1e-12);  // Infinite bound: multiplier exactly zero.
  // x_0[0]: target 5, bound 1, Q = 1: lam = 4.
  EXPECT_NEAR(s.lam_x_upper[0](0), 4.0, 1e-7);
}

TEST(RiccatiIpmSolver, DegenerateBoundsWithZeroMultiplier) {
  // Targets exactly on the bounds: active with zero multiplier (no strict complementarity), and an
  // input fixed by equal bounds at an interior stage.
  ProjectionProblem p = MakeProjectionProblem();
  for (int k = 0; k < p.qp.N; ++k) {
    const Eigen::Vector2d target(1.0, 0.5);  // Exactly the upper bounds.
    p.qp.r[k] = -(p.qp.R[k] * target);
    p.expected.u[k] = target;
  }
  p.qp.u_lower[3](0) = p.qp.u_upper[3](0) = -0.25;
  p.expected.u[3](0) = -0.25;
  const OcpQpSolution<3, 2> s = SolveOrFail(p.qp);
  // Without strict complementarity the primal error of an interior point (ours and Ipopt's) is about
  // sqrt(mu), not mu: measured 1.6e-6 from the exact solution at TightOptions' mu <= 1e-12, and 4.7e-6
  // from Ipopt's (whose own error dominates). Hence a named looser bound for this case.
  constexpr double kDegenerateTolerance = 1e-5;
  EXPECT_LE(MaxRelativePrimalError(s, p.expected), kDegenerateTolerance);
  ExpectMatchesIpopt(p.qp, TightOptions(), kDegenerateTolerance);
}

TEST(RiccatiIpmSolver, FixedPartiallyFixedAndFreeInitialState) {
  std::mt19937 rng(7);
  testing::RandomQpConfig config;
  config.horizon = 15;
  config.axis_dynamics = false;
  OcpQp<5, 3> qp = testing::RandomGaussNewtonQp<5, 3>(config, &rng);
  ExpectMatchesIpopt(qp);  // Fully fixed: eliminated.
  {
    RiccatiIpmSolver<5, 3> solver(qp.N, TightOptions());
    OcpQpSolution<5, 3> s(qp.N);
    solver.Solve(qp, &s);
    EXPECT_TRUE(solver.summary().x0_eliminated);
    EXPECT_EQ(s.x[0], qp.x_lower[0]);  // Held exactly.
  }
  OcpQp<5, 3> partial = qp;
  partial.x_lower[0](1) -= 0.5;
  partial.x_upper[0](3) = kInfinity;
  partial.x_lower[0](3) = -kInfinity;
  ExpectMatchesIpopt(partial);
  OcpQp<5, 3> free = qp;
  free.x_lower[0].setConstant(-kInfinity);
  free.x_upper[0].setConstant(kInfinity);
  ExpectMatchesIpopt(free);
}

TEST(RiccatiIpmSolver, InfiniteBoundsEverywhereButSome) {
  std::mt19937 rng(11);
  testing::RandomQpConfig config;
  config.horizon = 25;
  config.infinite_bound_probability = 0.8;
  ExpectMatchesIpopt(testing::RandomGaussNewtonQp<4, 2>(config, &rng));
  config.infinite_bound_probability = 1.0;  // Only x_0 fixed: one Newton step.
  ExpectMatchesIpopt(testing::RandomGaussNewtonQp<4, 2>(config, &rng));
}

TEST(RiccatiIpmSolver, IllConditionedHessian) {
  std::mt19937 rng(13);
  testing::RandomQpConfig config;
  config.horizon = 20;
  config.hessian_regularisation = 1e-6;
  config.outputs = 3;  // C'WC of rank 3 < nx + nu: the regularisation sets the small eigenvalues.
  OcpQp<6, 3> qp = testing::RandomGaussNewtonQp<6, 3>(config, &rng);
  // Spread the scales of the variables over 4 orders of magnitude (with the rank-deficient C'WC the
  // Hessian condition number is about 1e10). Not done: a scaling-aware initial point; with 6 decades
  // (gradients of 1e7) the cold start needs more than 100 iterations.
  Eigen::Matrix<double, 6, 1> dx;
  dx << 1e2, 1.0, 1e-2, 10.0, 0.1, 1.0;
  for (int k = 0; k <= qp.N; ++k) {
    qp.Q[k] = dx.asDiagonal() * qp.Q[k] * dx.asDiagonal();
    qp.q[k] = dx.asDiagonal() * qp.q[k];
    if (k < qp.N) qp.S[k] = qp.S[k] * dx.asDiagonal();
  }
  ExpectMatchesIpopt(qp);
}

// ---- Failures are reported, not crashed on (more in riccati_ipm_solver_standard_test.cc) ----------

TEST(RiccatiIpmSolver, NonConvexProblemFailsFactorization) {
  OcpQp<2, 1> qp(4);
  for (int k = 0; k < 4; ++k) {
    qp.R[k].setConstant(-1.0);
    qp.r[k].setConstant(1.0);  // Else u = 0 is a stationary point and the first iterate.
    qp.B[k].setOnes();
  }
  qp.FixInitialState(Eigen::Vector2d(1.0, 0.0));
  RiccatiIpmSolver<2, 1> solver(4);
  OcpQpSolution<2, 1> s(4);
  EXPECT_EQ(solver.Solve(qp, &s), SolverStatus::kFactorizationFailed);
}

TEST(SolverTypes, StatusNamesAndOptionChecks) {
  EXPECT_STREQ(ToString(SolverStatus::kSolved), "solved");
  EXPECT_STREQ(ToString(SolverStatus::kPrimalInfeasible), "primal_infeasible");
  EXPECT_EQ(to_string(SolverStatus::kNonFiniteData), "non_finite_data");
  EXPECT_STREQ(ToString(SolverStatus::kNotSolved), "not_solved");
  EXPECT_STREQ(ToString(SolverStatus::kMaxIterations), "max_iterations");
  EXPECT_STREQ(ToString(SolverStatus::kMinStep), "min_step");
  EXPECT_STREQ(ToString(SolverStatus::kNonFiniteIterate), "non_finite_iterate");
  EXPECT_STREQ(ToString(SolverStatus::kFactorizationFailed), "factorization_failed");
  std::string why;
  EXPECT_TRUE(SolverOptions().IsValid(&why));
  SolverOptions o;
  o.fraction_to_boundary = 1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("fraction_to_boundary"), std::string::npos);
  o = SolverOptions();
  o.tol_complementarity = 0.0;
  EXPECT_FALSE(o.IsValid(nullptr));
  EXPECT_THROW((RiccatiIpmSolver<2, 1>(5, o)), std::invalid_argument);
  EXPECT_THROW((RiccatiIpmSolver<2, 1>(0)), std::invalid_argument);
}

}  // namespace
}  // namespace cms::qp
