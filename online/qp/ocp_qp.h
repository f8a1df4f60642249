// The optimal-control-structured quadratic program (OCP QP) that the online RTI controller solves at
// every 12 ms step (paper Sec. III-D, the QP of eq. (11) after Gauss-Newton linearisation), and its
// primal-dual solution.
//
//   minimise   sum_{k=0}^{N-1} 1/2 [x_k; u_k]' [Q_k S_k'; S_k R_k] [x_k; u_k] + q_k' x_k + r_k' u_k
//              + 1/2 x_N' Q_N x_N + q_N' x_N
//   subject to x_{k+1} = A_k x_k + B_k u_k + b_k,          k = 0..N-1
//              x_lower_k <= x_k <= x_upper_k,              k = 0..N
//              u_lower_k <= u_k <= u_upper_k,              k = 0..N-1
//
// Bounds may be +-infinity. x_0 fixed by x_lower_0 == x_upper_0 (initial value embedding) is the usual
// case and the solver eliminates it. State and input sizes are compile-time constants (nx = 16 or 22,
// nu = 8 in the controller); the horizon N is chosen at construction (60 online, thousands offline).
// Model (this type) and solver workspace are separate objects, as in HPIPM and Pinocchio.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace cms::qp {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

template <int NX, int NU>
struct OcpQp {
  static_assert(NX > 0 && NU > 0, "OcpQp needs fixed, positive sizes");
  static constexpr int kNx = NX;
  static constexpr int kNu = NU;
  using StateVector = Eigen::Matrix<double, NX, 1>;
  using InputVector = Eigen::Matrix<double, NU, 1>;
  using StateMatrix = Eigen::Matrix<double, NX, NX>;
  using InputMatrix = Eigen::Matrix<double, NU, NU>;
  using CrossMatrix = Eigen::Matrix<double, NU, NX>;  // S_k: u-rows, x-columns.
  using InputGain = Eigen::Matrix<double, NX, NU>;    // B_k.

  OcpQp() = default;
  // All data zero, bounds infinite, A_k = I: a valid (trivial) problem to fill in.
  explicit OcpQp(int horizon) { Resize(horizon); }

  void Resize(int horizon) {
    if (horizon < 1) throw std::invalid_argument("OcpQp: horizon N must be >= 1");
    N = horizon;
    Q.assign(N + 1, StateMatrix::Zero());
    S.assign(N, CrossMatrix::Zero());
    R.assign(N, InputMatrix::Zero());
    q.assign(N + 1, StateVector::Zero());
    r.assign(N, InputVector::Zero());
    A.assign(N, StateMatrix::Identity());
    B.assign(N, InputGain::Zero());
    b.assign(N, StateVector::Zero());
    x_lower.assign(N + 1, StateVector::Constant(-kInfinity));
    x_upper.assign(N + 1, StateVector::Constant(kInfinity));
    u_lower.assign(N, InputVector::Constant(-kInfinity));
    u_upper.assign(N, InputVector::Constant(kInfinity));
  }

  // Fixes x_0 (initial value embedding): x_lower_0 = x_upper_0 = x0.
  void FixInitialState(const StateVector& x0) {
    x_lower[0] = x0;
    x_upper[0] = x0;
  }

  // Throws std::invalid_argument naming the first array whose length does not match N.
  void CheckSizes() const {
    auto check = [](std::size_t got, int want, const char* name) {
      if (got != static_cast<std::size_t>(want))
        throw std::invalid_argument(std::string("OcpQp: ") + name + " has " + std::to_string(got) +
                                    " stages, expected " + std::to_string(want));
    };
    check(Q.size(), N + 1, "Q");
    check(S.size(), N, "S");
    check(R.size(), N, "R");
    check(q.size(), N + 1, "q");
    check(r.size(), N, "r");
    check(A.size(), N, "A");
    check(B.size(), N, "B");
    check(b.size(), N, "b");
    check(x_lower.size(), N + 1, "x_lower");
    check(x_upper.size(), N + 1, "x_upper");
    check(u_lower.size(), N, "u_lower");
    check(u_upper.size(), N, "u_upper");
  }

  int N = 0;
  std::vector<StateMatrix> Q;     // N+1, symmetric.
  std::vector<CrossMatrix> S;     // N.
  std::vector<InputMatrix> R;     // N, symmetric.
  std::vector<StateVector> q;     // N+1.
  std::vector<InputVector> r;     // N.
  std::vector<StateMatrix> A;     // N.
  std::vector<InputGain> B;       // N.
  std::vector<StateVector> b;     // N.
  std::vector<StateVector> x_lower, x_upper;  // N+1, -inf / +inf where unbounded.
  std::vector<InputVector> u_lower, u_upper;  // N.
};

// Primal-dual solution. Sign conventions (the Lagrangian the solver uses):
//   L = f(x, u) + sum_k pi_k' (A_k x_k + B_k u_k + b_k - x_{k+1})
//       - lam_x_lower_k' (x_k - x_lower_k) - lam_x_upper_k' (x_upper_k - x_k) - (same for u),
// so pi_k is the gradient of the optimal cost-to-go at x_{k+1} and all bound multipliers are >= 0
// (zero for infinite bounds). When x_0 is fixed, its bound multipliers are zero (x_0 is eliminated).
template <int NX, int NU>
struct OcpQpSolution {
  using StateVector = Eigen::Matrix<double, NX, 1>;
  using InputVector = Eigen::Matrix<double, NU, 1>;

  OcpQpSolution() = default;
  explicit OcpQpSolution(int horizon) { Resize(horizon); }

  void Resize(int horizon) {
    if (horizon < 1) throw std::invalid_argument("OcpQpSolution: horizon N must be >= 1");
    N = horizon;
    x.assign(N + 1, StateVector::Zero());
    u.assign(N, InputVector::Zero());
    pi.assign(N, StateVector::Zero());
    lam_x_lower.assign(N + 1, StateVector::Zero());
    lam_x_upper.assign(N + 1, StateVector::Zero());
    lam_u_lower.assign(N, InputVector::Zero());
    lam_u_upper.assign(N, InputVector::Zero());
  }

  // Receding-horizon warm start: moves every trajectory one stage earlier and repeats the last stage,
  // so that the solution of the previous 12 ms step becomes the initial guess of the next one.
  // Never allocates.
  void ShiftOneStage() {
    auto shift = [](auto& v) {
      for (std::size_t k = 0; k + 1 < v.size(); ++k) v[k] = v[k + 1];
    };
    shift(x);
    shift(u);
    shift(pi);
    shift(lam_x_lower);
    shift(lam_x_upper);
    shift(lam_u_lower);
    shift(lam_u_upper);
  }

  int N = 0;
  std::vector<StateVector> x;   // N+1.
  std::vector<InputVector> u;   // N.
  std::vector<StateVector> pi;  // N, multipliers of the dynamics.
  std::vector<StateVector> lam_x_lower, lam_x_upper;  // N+1.
  std::vector<InputVector> lam_u_lower, lam_u_upper;  // N.
};

// Objective value of (x, u) for the QP above.
template <int NX, int NU>
double Objective(const OcpQp<NX, NU>& qp, const OcpQpSolution<NX, NU>& s) {
  double f = 0.0;
  for (int k = 0; k < qp.N; ++k) {
    f += 0.5 * s.x[k].dot(qp.Q[k] * s.x[k]) + s.u[k].dot(qp.S[k] * s.x[k]) +
         0.5 * s.u[k].dot(qp.R[k] * s.u[k]) + qp.q[k].dot(s.x[k]) + qp.r[k].dot(s.u[k]);
  }
  f += 0.5 * s.x[qp.N].dot(qp.Q[qp.N] * s.x[qp.N]) + qp.q[qp.N].dot(s.x[qp.N]);
  return f;
}

}  // namespace cms::qp
