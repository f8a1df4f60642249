// Reference solutions for the QP tests: an OCP QP written as a general sparse QP and solved by Ipopt
// (MUMPS) with tight tolerances, independent of our Riccati recursion (STYLE.md item 6).
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

#include "online/qp/ocp_qp.h"

namespace cms::qp::testing {

// minimise 1/2 z'Hz + g'z  s.t.  E z = c,  lower <= z <= upper (+-inf allowed).
struct SparseQp {
  int num_variables = 0;
  int num_constraints = 0;
  std::vector<Eigen::Triplet<double>> hessian;   // Lower triangle (row >= col) of H.
  Eigen::VectorXd gradient;
  std::vector<Eigen::Triplet<double>> jacobian;  // E.
  Eigen::VectorXd rhs;                           // c.
  Eigen::VectorXd lower, upper;
};

struct IpoptResult {
  bool solved = false;  // Ipopt returned Solve_Succeeded.
  int ipopt_status = 0;
  int iterations = 0;
  double objective = 0.0;
  Eigen::VectorXd z;
};

// Tolerance tol on Ipopt's scaled NLP error (also used for the constraint violation and
// complementarity); no bound relaxation, so that active bounds are met exactly.
IpoptResult SolveWithIpopt(const SparseQp& qp, double tol = 1e-10);

// Variables ordered [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N]; constraints
// x_{k+1} - A_k x_k - B_k u_k = b_k.
template <int NX, int NU>
SparseQp ToSparseQp(const OcpQp<NX, NU>& qp) {
  SparseQp s;
  const int stage = NX + NU;
  s.num_variables = qp.N * stage + NX;
  s.num_constraints = qp.N * NX;
  s.gradient.resize(s.num_variables);
  s.lower.resize(s.num_variables);
  s.upper.resize(s.num_variables);
  s.rhs.resize(s.num_constraints);
  for (int k = 0; k <= qp.N; ++k) {
    const int ox = k * stage, ou = ox + NX;
    for (int i = 0; i < NX; ++i)
      for (int j = 0; j <= i; ++j)
        if (qp.Q[k](i, j) != 0.0) s.hessian.emplace_back(ox + i, ox + j, qp.Q[k](i, j));
    s.gradient.segment(ox, NX) = qp.q[k];
    s.lower.segment(ox, NX) = qp.x_lower[k];
    s.upper.segment(ox, NX) = qp.x_upper[k];
    if (k == qp.N) break;
    for (int i = 0; i < NU; ++i) {
      for (int j = 0; j < NX; ++j)
        if (qp.S[k](i, j) != 0.0) s.hessian.emplace_back(ou + i, ox + j, qp.S[k](i, j));
      for (int j = 0; j <= i; ++j)
        if (qp.R[k](i, j) != 0.0) s.hessian.emplace_back(ou + i, ou + j, qp.R[k](i, j));
    }
    s.gradient.segment(ou, NU) = qp.r[k];
    s.lower.segment(ou, NU) = qp.u_lower[k];
    s.upper.segment(ou, NU) = qp.u_upper[k];
    const int row = k * NX, onext = (k + 1) * stage;
    for (int i = 0; i < NX; ++i) {
      s.jacobian.emplace_back(row + i, onext + i, 1.0);
      for (int j = 0; j < NX; ++j)
        if (qp.A[k](i, j) != 0.0) s.jacobian.emplace_back(row + i, ox + j, -qp.A[k](i, j));
      for (int j = 0; j < NU; ++j)
        if (qp.B[k](i, j) != 0.0) s.jacobian.emplace_back(row + i, ou + j, -qp.B[k](i, j));
    }
    s.rhs.segment(row, NX) = qp.b[k];
  }
  return s;
}

// Splits z (ordered as in ToSparseQp) into solution->x, solution->u.
template <int NX, int NU>
void FromSparseSolution(const Eigen::VectorXd& z, OcpQpSolution<NX, NU>* solution) {
  const int stage = NX + NU;
  for (int k = 0; k <= solution->N; ++k) {
    solution->x[k] = z.segment<NX>(k * stage);
    if (k < solution->N) solution->u[k] = z.segment<NU>(k * stage + NX);
  }
}

}  // namespace cms::qp::testing
