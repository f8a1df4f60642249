// Seeded random OCP QPs for the solver tests: Gauss-Newton-shaped Hessians C'WC + diagonal (as the
// controller builds them), axis or dense dynamics, bounds around a feasible trajectory so that the
// problem is feasible by construction and a target far outside them makes many bounds active.
#pragma once

#include <Eigen/Core>
#include <random>

#include "online/qp/ocp_qp.h"
#include "online/qp/solver_types.h"

namespace cms::qp::testing {

// The tight tolerances of the reference comparisons. mu <= 1e-12: at a degenerate bound (active with
// a zero multiplier) an interior point's primal error is about sqrt(mu), so 1e-6 relative agreement
// needs mu ~ 1e-12; the iterative refinement and the stable factorisation fallback keep the
// stationarity residual at rounding level there (docs/qp.md, "Accuracy at small mu").
inline SolverOptions TightOptions() {
  SolverOptions o;
  o.tol_stationarity = 1e-7;
  o.tol_equality = o.tol_inequality = 1e-10;
  o.tol_complementarity = 1e-12;
  o.max_iterations = 100;
  return o;
}

struct RandomQpConfig {
  int horizon = 20;
  bool axis_dynamics = true;       // A = [[I, T I, 0], [0, I, 0], [dense]], else dense A, B.
  double infinite_bound_probability = 0.2;
  bool fix_x0 = true;
  int outputs = 6;                 // Rows of C.
  double target_scale = 3.0;       // Size of the tracking target relative to the bound widths.
  double hessian_regularisation = 1e-2;  // Smallest diagonal term added to C'WC.
};

template <int NX, int NU>
OcpQp<NX, NU> RandomGaussNewtonQp(const RandomQpConfig& config, std::mt19937* rng) {
  using Qp = OcpQp<NX, NU>;
  using StateVector = typename Qp::StateVector;
  using InputVector = typename Qp::InputVector;
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto randn = [&](int rows, int cols) {
    Eigen::MatrixXd m(rows, cols);
    for (int j = 0; j < cols; ++j)
      for (int i = 0; i < rows; ++i) m(i, j) = normal(*rng);
    return m;
  };
  const int N = config.horizon;
  Qp qp(N);

  // Dynamics.
  for (int k = 0; k < N; ++k) {
    if (config.axis_dynamics && NX >= 2 * NU) {
      const double T = 0.048;
      qp.A[k].setZero();
      qp.B[k].setZero();
      qp.A[k].template block<NU, NU>(0, 0).setIdentity();
      qp.A[k].template block<NU, NU>(0, NU).setIdentity();
      qp.A[k].template block<NU, NU>(0, NU) *= T;
      qp.A[k].template block<NU, NU>(NU, NU).setIdentity();
      qp.B[k].template topRows<NU>().setIdentity();
      qp.B[k].template topRows<NU>() *= 5.0 * 0.012 * 0.012 * 2;
      qp.B[k].template middleRows<NU>(NU).setIdentity();
      qp.B[k].template middleRows<NU>(NU) *= T;
      constexpr int NW = NX - 2 * NU;
      if constexpr (NW > 0) {
        qp.A[k].template bottomRows<NW>() = 0.1 * randn(NW, NX);
        qp.A[k].template bottomRightCorner<NW, NW>() += 0.9 * Eigen::MatrixXd::Identity(NW, NW);
        qp.B[k].template bottomRows<NW>() = 0.1 * randn(NW, NU);
      }
    } else {
      qp.A[k] = Eigen::MatrixXd::Identity(NX, NX) + 0.1 * randn(NX, NX);
      qp.B[k] = 0.5 * randn(NX, NU);
    }
    qp.b[k] = 0.01 * randn(NX, 1);
  }

  // Feasible reference trajectory and bounds around it.
  StateVector x = randn(NX, 1);
  auto bounds = [&](const auto& z, auto* lo, auto* hi) {
    for (int i = 0; i < z.size(); ++i) {
      (*lo)(i) = uniform(*rng) < config.infinite_bound_probability ? -kInfinity
                                                                     : z(i) - 0.1 - uniform(*rng);
      (*hi)(i) = uniform(*rng) < config.infinite_bound_probability ? kInfinity
                                                                     : z(i) + 0.1 + uniform(*rng);
    }
  };
  for (int k = 0; k <= N; ++k) {
    bounds(x, &qp.x_lower[k], &qp.x_upper[k]);
    if (k == 0 && config.fix_x0) qp.FixInitialState(x);
    if (k == N) break;
    const InputVector u = 0.5 * randn(NU, 1);
    bounds(u, &qp.u_lower[k], &qp.u_upper[k]);
    x = qp.A[k] * x + qp.B[k] * u + qp.b[k];
  }

  // Gauss-Newton Hessian and a tracking gradient towards a target far outside the bounds.
  for (int k = 0; k <= N; ++k) {
    const int nz = k < N ? NX + NU : NX;
    const Eigen::MatrixXd C = randn(config.outputs, nz);
    Eigen::VectorXd w(config.outputs);
    for (int i = 0; i < config.outputs; ++i) w(i) = 0.5 + 1.5 * uniform(*rng);
    Eigen::MatrixXd H = C.transpose() * w.asDiagonal() * C;
    for (int i = 0; i < nz; ++i) H(i, i) += config.hessian_regularisation * (1.0 + 9.0 * uniform(*rng));
    const Eigen::VectorXd target = config.target_scale * randn(nz, 1);
    const Eigen::VectorXd g = -H * target;
    qp.Q[k] = H.topLeftCorner(NX, NX);
    qp.q[k] = g.head(NX);
    if (k < N) {
      qp.S[k] = H.bottomLeftCorner(NU, NX);
      qp.R[k] = H.bottomRightCorner(NU, NU);
      qp.r[k] = g.tail(NU);
    }
  }
  return qp;
}

// Largest |a - b| relative to max(1, |b|) over all stages of x and u.
template <int NX, int NU>
double MaxRelativePrimalError(const OcpQpSolution<NX, NU>& a, const OcpQpSolution<NX, NU>& b) {
  double scale = 1.0;
  for (const auto& v : b.x) scale = std::max(scale, v.template lpNorm<Eigen::Infinity>());
  for (const auto& v : b.u) scale = std::max(scale, v.template lpNorm<Eigen::Infinity>());
  double e = 0.0;
  for (std::size_t k = 0; k < a.x.size(); ++k) e = std::max(e, (a.x[k] - b.x[k]).template lpNorm<Eigen::Infinity>());
  for (std::size_t k = 0; k < a.u.size(); ++k) e = std::max(e, (a.u[k] - b.u[k]).template lpNorm<Eigen::Infinity>());
  return e / scale;
}

}  // namespace cms::qp::testing
