// Export and import of OCP QPs (ocp_qp.h) to HDF5, so that a QP that failed online can be replayed
// offline and fed to other solvers (h5py, MATLAB, HPIPM's Python interface). Layout (docs/qp.md):
//
//   <group>/            attributes N, nx, nu (float64 scalars), and optionally status (string)
//     Q   (N+1, nx, nx)   S (N, nu, nx)   R (N, nu, nu)
//     q   (N+1, nx)       r (N, nu)
//     A   (N, nx, nx)     B (N, nx, nu)   b (N, nx)
//     x_lower, x_upper (N+1, nx)   u_lower, u_upper (N, nu)      (+-inf where unbounded)
//     solution/x (N+1, nx), solution/u (N, nu), solution/pi (N, nx),
//     solution/lam_x_lower, lam_x_upper (N+1, nx), solution/lam_u_lower, lam_u_upper (N, nu)  [optional]
//
// Row k of every dataset is stage k; matrices are row-major as h5py shows them (Q[k] is Q_k). Not for
// the real-time path: these functions allocate and throw cms::InputError on bad files.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "online/qp/ocp_qp.h"

namespace cms::qp {

// An OCP QP with run-time sizes, as stored in a file: the bridge between the fixed-size OcpQp and
// HDF5. Vectors are stacked as rows: q.row(k) = q_k'.
struct OcpQpData {
  int N = 0, nx = 0, nu = 0;
  std::vector<Eigen::MatrixXd> Q, S, R, A, B;
  Eigen::MatrixXd q, r, b, x_lower, x_upper, u_lower, u_upper;
};

struct OcpQpSolutionData {
  Eigen::MatrixXd x, u, pi, lam_x_lower, lam_x_upper, lam_u_lower, lam_u_upper;
  std::string status;  // Empty if not known.
};

// Writes one QP (and optionally a solution) per group to a new file, atomically (a temporary file
// renamed into place). Group "" or "/" is the root. Throws cms::InputError on failure.
void SaveOcpQps(const std::string& path,
                const std::vector<std::pair<std::string, OcpQpData>>& qps,
                const std::vector<const OcpQpSolutionData*>& solutions = {});
void SaveOcpQp(const std::string& path, const OcpQpData& qp, const OcpQpSolutionData* solution = nullptr);

// Reads the QP in `group` of `path`; if solution != nullptr and the file has one, fills it (else
// leaves it empty). Throws cms::InputError naming file and dataset for missing or mis-shaped data.
OcpQpData LoadOcpQpData(const std::string& path, const std::string& group = "/",
                        OcpQpSolutionData* solution = nullptr);

// ---- Conversions between fixed-size and run-time-sized QPs -------------------------------------

namespace internal {
// Stage vectors v[k] (n entries each) as the rows of one matrix, the file layout.
template <typename Vectors>
Eigen::MatrixXd StackRows(const Vectors& v, int n) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(v.size()), n);
  for (std::size_t k = 0; k < v.size(); ++k) m.row(static_cast<Eigen::Index>(k)) = v[k].transpose();
  return m;
}
}  // namespace internal

template <int NX, int NU>
OcpQpData ToData(const OcpQp<NX, NU>& qp) {
  OcpQpData d;
  d.N = qp.N;
  d.nx = NX;
  d.nu = NU;
  d.Q.assign(qp.Q.begin(), qp.Q.end());
  d.S.assign(qp.S.begin(), qp.S.end());
  d.R.assign(qp.R.begin(), qp.R.end());
  d.A.assign(qp.A.begin(), qp.A.end());
  d.B.assign(qp.B.begin(), qp.B.end());
  d.q = internal::StackRows(qp.q, NX);
  d.r = internal::StackRows(qp.r, NU);
  d.b = internal::StackRows(qp.b, NX);
  d.x_lower = internal::StackRows(qp.x_lower, NX);
  d.x_upper = internal::StackRows(qp.x_upper, NX);
  d.u_lower = internal::StackRows(qp.u_lower, NU);
  d.u_upper = internal::StackRows(qp.u_upper, NU);
  return d;
}

template <int NX, int NU>
OcpQpSolutionData ToData(const OcpQpSolution<NX, NU>& s, const std::string& status = "") {
  OcpQpSolutionData d;
  d.x = internal::StackRows(s.x, NX);
  d.u = internal::StackRows(s.u, NU);
  d.pi = internal::StackRows(s.pi, NX);
  d.lam_x_lower = internal::StackRows(s.lam_x_lower, NX);
  d.lam_x_upper = internal::StackRows(s.lam_x_upper, NX);
  d.lam_u_lower = internal::StackRows(s.lam_u_lower, NU);
  d.lam_u_upper = internal::StackRows(s.lam_u_upper, NU);
  d.status = status;
  return d;
}

// Throws std::invalid_argument if the sizes in d differ from NX, NU (e.g. a 22-state file loaded
// into a 16-state QP).
template <int NX, int NU>
OcpQp<NX, NU> FromData(const OcpQpData& d) {
  if (d.nx != NX || d.nu != NU)
    throw std::invalid_argument("FromData: file has nx=" + std::to_string(d.nx) + " nu=" + std::to_string(d.nu) +
                                ", expected nx=" + std::to_string(NX) + " nu=" + std::to_string(NU));
  OcpQp<NX, NU> qp(d.N);
  for (int k = 0; k <= d.N; ++k) {
    qp.Q[k] = d.Q[k];
    qp.q[k] = d.q.row(k).transpose();
    qp.x_lower[k] = d.x_lower.row(k).transpose();
    qp.x_upper[k] = d.x_upper.row(k).transpose();
    if (k == d.N) break;
    qp.S[k] = d.S[k];
    qp.R[k] = d.R[k];
    qp.A[k] = d.A[k];
    qp.B[k] = d.B[k];
    qp.r[k] = d.r.row(k).transpose();
    qp.b[k] = d.b.row(k).transpose();
    qp.u_lower[k] = d.u_lower.row(k).transpose();
    qp.u_upper[k] = d.u_upper.row(k).transpose();
  }
  return qp;
}

template <int NX, int NU>
void FromData(const OcpQpSolutionData& d, OcpQpSolution<NX, NU>* s) {
  const int N = static_cast<int>(d.u.rows());
  s->Resize(N);
  for (int k = 0; k <= N; ++k) {
    s->x[k] = d.x.row(k).transpose();
    if (d.lam_x_lower.rows() == N + 1) {
      s->lam_x_lower[k] = d.lam_x_lower.row(k).transpose();
      s->lam_x_upper[k] = d.lam_x_upper.row(k).transpose();
    }
    if (k == N) break;
    s->u[k] = d.u.row(k).transpose();
    if (d.pi.rows() == N) s->pi[k] = d.pi.row(k).transpose();
    if (d.lam_u_lower.rows() == N) {
      s->lam_u_lower[k] = d.lam_u_lower.row(k).transpose();
      s->lam_u_upper[k] = d.lam_u_upper.row(k).transpose();
    }
  }
}

}  // namespace cms::qp
