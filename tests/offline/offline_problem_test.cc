// The offline NLP's derivatives against central differences (STYLE 5), its sparsity structures, and
// the Gauss-Newton / exact Hessian relation.
#include "offline/offline_problem.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <set>
#include <utility>

#include "core/parameters.h"
#include "offline/offline_solver.h"
#include "tests/offline/offline_test_util.h"

namespace cms {
namespace {

// Central differences with step h = cbrt(eps) * max(1, |z|) have truncation error O(h^2 f''') ~
// 1e-10 and rounding error O(eps / h) ~ 1e-11 relative to the function's scale (O(1) here).
constexpr double kCentralDifferenceTolerance = 1e-6;

struct Case {
  OfflineModel model;
  int m;
};

class OfflineProblemTest : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    params_ = DefaultParameters();
    const Case c = GetParam();
    std::mt19937 rng(7);
    std::normal_distribution<double> normal(0.0, 1.0);
    constexpr int kStages = 3;
    std::vector<VecY> ref(kStages + 1);
    for (auto& y : ref) {
      for (int i = 0; i < kNy; ++i) y[i] = normal(rng);
      y[2] -= 9.81;
    }
    problem_ = MakeOfflineProblem(params_, c.model, c.m, ref, params_.x_neutral());
    // A random point away from the rest state (every term of y active), within the limits.
    const int n = problem_->num_variables();
    z_.resize(n);
    std::vector<double> lo(n), hi(n);
    problem_->Bounds(lo.data(), hi.data());
    std::uniform_real_distribution<double> unit(0.2, 0.8);
    for (int i = 0; i < n; ++i) {
      const double l = std::max(lo[i], -2.0), h = std::min(hi[i], 2.0);
      z_[i] = l == h ? l : l + unit(rng) * (h - l);
    }
    lambda_.resize(problem_->num_constraints());
    for (int i = 0; i < lambda_.size(); ++i) lambda_[i] = normal(rng);
  }

  double Objective(const Eigen::VectorXd& z) {
    problem_->Linearize(z.data());
    return problem_->Objective();
  }
  Eigen::VectorXd Constraints(const Eigen::VectorXd& z) {
    problem_->Linearize(z.data());
    Eigen::VectorXd g(problem_->num_constraints());
    problem_->Constraints(z.data(), g.data());
    return g;
  }
  Eigen::MatrixXd DenseJacobian(const Eigen::VectorXd& z) {
    problem_->Linearize(z.data());
    const int nnz = problem_->jacobian_nonzeros();
    std::vector<int> rows(nnz), cols(nnz);
    std::vector<double> values(nnz);
    problem_->JacobianStructure(rows.data(), cols.data());
    problem_->JacobianValues(values.data());
    Eigen::MatrixXd J =
        Eigen::MatrixXd::Zero(problem_->num_constraints(), problem_->num_variables());
    for (int i = 0; i < nnz; ++i) J(rows[i], cols[i]) += values[i];
    return J;
  }
  // Gradient of the Lagrangian sigma f + lambda' g.
  Eigen::VectorXd LagrangianGradient(const Eigen::VectorXd& z, double sigma) {
    problem_->Linearize(z.data());
    Eigen::VectorXd grad(problem_->num_variables());
    problem_->Gradient(grad.data());
    return sigma * grad + DenseJacobian(z).transpose() * lambda_;
  }
  Eigen::MatrixXd DenseHessian(HessianMode mode, double sigma, const Eigen::VectorXd& lambda) {
    problem_->Linearize(z_.data());
    const int nnz = problem_->hessian_nonzeros();
    std::vector<int> rows(nnz), cols(nnz);
    std::vector<double> values(nnz);
    problem_->HessianStructure(rows.data(), cols.data());
    problem_->HessianValues(mode, sigma, lambda.data(), values.data());
    const int n = problem_->num_variables();
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < nnz; ++i) {
      H(rows[i], cols[i]) += values[i];
      if (rows[i] != cols[i]) H(cols[i], rows[i]) += values[i];
    }
    return H;
  }
  static double Step(double z) {
    return std::cbrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, std::abs(z));
  }

  CmsParameters params_;
  std::unique_ptr<OfflineProblem> problem_;
  Eigen::VectorXd z_, lambda_;
};

TEST_P(OfflineProblemTest, GradientMatchesCentralDifferences) {
  problem_->Linearize(z_.data());
  Eigen::VectorXd grad(problem_->num_variables());
  problem_->Gradient(grad.data());
  for (int i = 0; i < z_.size(); ++i) {
    Eigen::VectorXd zp = z_, zm = z_;
    const double h = Step(z_[i]);
    zp[i] += h;
    zm[i] -= h;
    const double fd = (Objective(zp) - Objective(zm)) / (2 * h);
    EXPECT_NEAR(grad[i], fd, kCentralDifferenceTolerance * std::max(1.0, std::abs(fd)))
        << "variable " << i;
  }
}

TEST_P(OfflineProblemTest, ConstraintJacobianMatchesCentralDifferences) {
  const Eigen::MatrixXd J = DenseJacobian(z_);
  for (int i = 0; i < z_.size(); ++i) {
    Eigen::VectorXd zp = z_, zm = z_;
    const double h = Step(z_[i]);
    zp[i] += h;
    zm[i] -= h;
    const Eigen::VectorXd fd = (Constraints(zp) - Constraints(zm)) / (2 * h);
    EXPECT_LT((J.col(i) - fd).lpNorm<Eigen::Infinity>(), kCentralDifferenceTolerance)
        << "variable " << i;
  }
}

TEST_P(OfflineProblemTest, ConstraintsVanishOnASimulatedTrajectory) {
  // PackTrajectory re-simulates w for AM; with x_{k+1} = F(x_k, u_k) for the axes the residual is
  // 0.
  const offline_testing::FeasibleCase c = offline_testing::MakeFeasibleCase(
      params_, GetParam().model, problem_->num_stages(), GetParam().m, 3);
  const Eigen::VectorXd z = problem_->PackTrajectory(c.q, c.v, c.u);
  constexpr double kRoundOff = 1e-12;  // a few operations on O(1) numbers
  EXPECT_LT(Constraints(z).lpNorm<Eigen::Infinity>(), kRoundOff);
  EXPECT_LT(problem_->MaxDynamicsViolation(z.data()), kRoundOff);
}

TEST_P(OfflineProblemTest, ExactHessianMatchesCentralDifferencesOfTheLagrangianGradient) {
  constexpr double kSigma = 0.7;
  const Eigen::MatrixXd H = DenseHessian(HessianMode::kExact, kSigma, lambda_);
  for (int i = 0; i < z_.size(); ++i) {
    Eigen::VectorXd zp = z_, zm = z_;
    const double h = Step(z_[i]);
    zp[i] += h;
    zm[i] -= h;
    const Eigen::VectorXd fd =
        (LagrangianGradient(zp, kSigma) - LagrangianGradient(zm, kSigma)) / (2 * h);
    EXPECT_LT((H.col(i) - fd).lpNorm<Eigen::Infinity>(),
              kCentralDifferenceTolerance * std::max(1.0, fd.lpNorm<Eigen::Infinity>()))
        << "column " << i;
  }
}

TEST_P(OfflineProblemTest, GaussNewtonIsTheExactHessianWithoutResidualCurvature) {
  // With lambda = 0 the exact Hessian is GN plus sum (W r)_i d^2 y_i: they differ, and the
  // difference is symmetric-indefinite in general; with a zero residual they agree. Build a zero
  // residual by taking the reference equal to the model output at z.
  problem_->Linearize(z_.data());
  std::vector<VecY> ref(problem_->num_stages() + 1);
  for (int k = 0; k <= problem_->num_stages(); ++k) ref[k] = problem_->StageOutput(k);
  problem_ = MakeOfflineProblem(params_, GetParam().model, GetParam().m, ref, params_.x_neutral());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(problem_->num_constraints());
  const Eigen::MatrixXd gn = DenseHessian(HessianMode::kGaussNewton, 1.0, zero);
  const Eigen::MatrixXd exact = DenseHessian(HessianMode::kExact, 1.0, zero);
  constexpr double kRoundOff = 1e-10;
  EXPECT_LT((gn - exact).lpNorm<Eigen::Infinity>(),
            kRoundOff * std::max(1.0, gn.lpNorm<Eigen::Infinity>()));
  // GN is positive semi-definite (a sum of J' W J and diagonal weights).
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(gn);
  EXPECT_GT(eig.eigenvalues().minCoeff(), -kRoundOff * eig.eigenvalues().maxCoeff());
}

TEST_P(OfflineProblemTest, StructuresAreInRangeLowerTriangularAndUnique) {
  const int n = problem_->num_variables(), m = problem_->num_constraints();
  std::vector<int> rows(problem_->jacobian_nonzeros()), cols(rows.size());
  problem_->JacobianStructure(rows.data(), cols.data());
  std::set<std::pair<int, int>> seen;
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_TRUE(rows[i] >= 0 && rows[i] < m && cols[i] >= 0 && cols[i] < n);
    EXPECT_TRUE(seen.insert({rows[i], cols[i]}).second) << "duplicate Jacobian entry " << i;
  }
  rows.assign(problem_->hessian_nonzeros(), 0);
  cols.assign(rows.size(), 0);
  problem_->HessianStructure(rows.data(), cols.data());
  seen.clear();
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_TRUE(rows[i] >= 0 && rows[i] < n && cols[i] >= 0 && cols[i] <= rows[i]);
    EXPECT_TRUE(seen.insert({rows[i], cols[i]}).second) << "duplicate Hessian entry " << i;
  }
}

TEST_P(OfflineProblemTest, BoundsFixTheInitialStateAndTightenTheTerminalVelocity) {
  const int n = problem_->num_variables();
  std::vector<double> lo(n), hi(n);
  problem_->Bounds(lo.data(), hi.data());
  const VecX x0 = params_.x_neutral();
  for (int i = 0; i < problem_->state_size(); ++i) {
    EXPECT_EQ(lo[i], hi[i]);
    EXPECT_EQ(lo[i], i < kNx ? x0[i] : 0.0);
  }
  const int xK = problem_->XOffset(problem_->num_stages());
  for (int i = 0; i < kNumAxes; ++i) {
    const double bound = std::min(params_.limits.v_max[i], params_.limits.v_max_terminal[i]);
    EXPECT_EQ(hi[xK + kNumAxes + i], bound);
    EXPECT_EQ(lo[xK + kNumAxes + i], -bound);
    EXPECT_EQ(hi[problem_->UOffset(0) + i], params_.limits.u_max[i]);
    EXPECT_EQ(hi[problem_->XOffset(1) + i], params_.limits.q_max[i]);
    EXPECT_EQ(lo[problem_->XOffset(1) + kNumAxes + i], -params_.limits.v_max[i]);
  }
}

INSTANTIATE_TEST_SUITE_P(Models, OfflineProblemTest,
                         ::testing::Values(Case{OfflineModel::kSm, 1}, Case{OfflineModel::kSm, 4},
                                           Case{OfflineModel::kAm, 1}, Case{OfflineModel::kAm, 3}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return ToString(info.param.model) + "_m" + std::to_string(info.param.m);
                         });

}  // namespace
}  // namespace cms
