// Deterministic "standard" OCP QPs shaped like the online controller's Gauss-Newton QP (paper eq. 11-14,
// docs/model.md): axis dynamics of eq. (6) with ts = 12 ms, m = 4; for nx = 22 six vibration
// states whose linearised dynamics add dense rows to A and B; Hessian C'WC + W_x (+ W_u + 2 beta I) from
// an output Jacobian C = [C_x C_u] of the 6 inertial outputs; a reference-tracking gradient from a
// demanding reference (doublets, a sustained lateral force, a yaw-rate triangle); Table II limits on
// every state and input with the constraint tightening of eq. (14); x_0 fixed. The benchmark
// (experiments/qp/cms_qp_bench.cc) and the tests use them; the Jacobian values are seeded random
// numbers of realistic size, not the CMS kinematics.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <random>

#include "online/qp/ocp_qp.h"

namespace cms::qp {

struct StandardProblemConfig {
  int horizon = 60;
  double sample_time = 0.012;  // ts.
  int steps_per_stage = 4;     // m; stage length T = m ts.
  // Levenberg-Marquardt term beta ||u - u_prev||^2. The controller's beta is 1 (docs/online.md); with the
  // 1/N-scaled tracking cost that swamps it in a single QP, so the standard problems use 0.1 and twice
  // the paper's amplitudes: about 100 active bounds at the solution, a harder case for the solver.
  double lm_beta = 0.1;
  double tightening_alpha = 0.10;
  int tightening_stages = 8;
  unsigned seed = 20170601;
  // Scales the reference; 1 = the paper's test-signal amplitudes.
  double reference_scale = 2.0;
  // Start time of the horizon (s): the problem of the next RTI step has time_offset += T.
  double time_offset = 0.0;
};

namespace standard_problem_internal {

// 2x2 matrix exponential by scaling and squaring of a Taylor series (the vibration filters).
inline Eigen::Matrix2d Expm(const Eigen::Matrix2d& a) {
  int squarings = 0;
  double norm = a.lpNorm<Eigen::Infinity>();
  while (norm > 0.5) {
    norm *= 0.5;
    ++squarings;
  }
  const Eigen::Matrix2d s = a / std::pow(2.0, squarings);
  Eigen::Matrix2d term = Eigen::Matrix2d::Identity(), result = Eigen::Matrix2d::Identity();
  for (int i = 1; i < 20; ++i) {
    term = term * s / i;
    result += term;
  }
  for (int i = 0; i < squarings; ++i) result = result * result;
  return result;
}

}  // namespace standard_problem_internal

// NX = 16 (plain model) or 22 (with the vibration model), NU = 8.
template <int NX>
OcpQp<NX, 8> MakeStandardProblem(const StandardProblemConfig& config = StandardProblemConfig()) {
  static_assert(NX == 16 || NX == 22, "standard problems exist for nx = 16 and nx = 22");
  constexpr int NU = 8, NA = 8, NY = 6, NW = NX - 16;
  using Vec8 = Eigen::Matrix<double, 8, 1>;
  const int N = config.horizon;
  const double ts = config.sample_time, m = config.steps_per_stage, T = m * ts;
  std::mt19937 rng(config.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto randn = [&](int rows, int cols) {
    Eigen::MatrixXd r(rows, cols);
    for (int j = 0; j < cols; ++j)
      for (int i = 0; i < rows; ++i) r(i, j) = normal(rng);
    return r;
  };

  // Table II limits and Table III weights (axis 0 and 7 in m, the others in rad).
  Vec8 q_min, q_max, v_max, u_max, w_u, w_q, w_v, w_qN, w_vN, q_neutral;
  q_min << 0.2, -20, -2.05, -0.68, -3.016, -0.77, -3.016, 1.5;
  q_max << 9.1, 20, -0.98, 1.45, 3.016, 0.77, 3.016, 1.6;
  v_max << 1.47, 1.18, 0.975, 1.18, 1.3, 1.3, 2.053, 0.01;
  u_max << 1.078, 1.676, 1.197, 2.189, 0.564, 1.625, 1.317, 0.1;
  w_u.setConstant(0.2);
  w_q << 0.12, 0, 0.2, 0.2, 0.2, 0.2, 0.2, 100;
  w_v << 0, 0, 0, 0, 0, 0, 0, 5000;
  w_qN.setConstant(0.03);
  w_qN(7) = 100;
  w_vN.setConstant(10);
  w_vN(7) = 5000;
  q_neutral << 5, 1.571, -1.096, 0.747, 0, 0.349, 0, 1.55;
  const double v_max_terminal = 0.001;
  Eigen::Matrix<double, NY, 1> w_y;
  w_y << 1, 1, 1, 10, 10, 10;

  // Output Jacobian at the linearisation point: specific force from accelerations (C_u) and from
  // the tilt against gravity (positions), angular velocity from velocities; small cross terms.
  Eigen::Matrix<double, NY, NX> C_x = Eigen::Matrix<double, NY, NX>::Zero();
  Eigen::Matrix<double, NY, NU> C_u = Eigen::Matrix<double, NY, NU>::Zero();
  C_u.template topRows<3>() = randn(3, NU);
  C_u.col(7) *= 0.1;  // The cabin axis barely moves.
  C_x.template block<3, NA>(0, 0) = 9.81 * 0.3 * randn(3, NA);
  C_x.template block<3, NA>(0, 0).col(0).setZero();  // The rail does not tilt.
  C_x.template block<3, NA>(0, NA) = 0.1 * randn(3, NA);
  C_x.template block<3, NA>(3, NA) = randn(3, NA);
  C_x.template block<3, NA>(3, NA).col(0).setZero();  // Translation does not rotate.

  // Axis dynamics, eq. (6), with the B_m misprint fixed (docs/model.md, "Axis dynamics").
  OcpQp<NX, NU> qp(N);
  Eigen::Matrix<double, NX, NX> A = Eigen::Matrix<double, NX, NX>::Zero();
  Eigen::Matrix<double, NX, NU> B = Eigen::Matrix<double, NX, NU>::Zero();
  A.template block<NA, NA>(0, 0).setIdentity();
  A.template block<NA, NA>(0, NA) = T * Eigen::Matrix<double, NA, NA>::Identity();
  A.template block<NA, NA>(NA, NA).setIdentity();
  B.template topRows<NA>() = 0.5 * (m + 1) * m * ts * ts * Eigen::Matrix<double, NA, NA>::Identity();
  B.template middleRows<NA>(NA) = m * ts * Eigen::Matrix<double, NA, NA>::Identity();
  if constexpr (NW > 0) {
    // Vibration model (docs/model.md): per channel (b2 s^2 + b1 s + b0) / (s^2 + a1 s + a0) acting
    // on f_H - f0, in controllable form w' = F w + G f, y_f = H w + b2 f; discretised over one stage.
    // Linearising f = C_f x + D_f u gives the dense rows [G C_f, F_d] of A and G D_f of B.
    const double a1[3] = {4.1, 1.8, 3.6}, a0[3] = {480, 420, 430};
    const double b2[3] = {0.98, 0.51, 0.92}, b1[3] = {19, 16, 14}, b0[3] = {480, 420, 440};
    Eigen::Matrix<double, NW, NW> F_d = Eigen::Matrix<double, NW, NW>::Zero();
    Eigen::Matrix<double, NW, 3> G_d = Eigen::Matrix<double, NW, 3>::Zero();
    Eigen::Matrix<double, 3, NW> H = Eigen::Matrix<double, 3, NW>::Zero();
    for (int c = 0; c < 3; ++c) {
      Eigen::Matrix2d F;
      F << 0, 1, -a0[c], -a1[c];
      const Eigen::Matrix2d Fd = standard_problem_internal::Expm(F * T);
      // Zero-order hold input matrix: F^{-1} (Fd - I) [0; 1].
      const Eigen::Vector2d Gd = F.inverse() * (Fd - Eigen::Matrix2d::Identity()) * Eigen::Vector2d(0, 1);
      F_d.template block<2, 2>(2 * c, 2 * c) = Fd;
      G_d.template block<2, 1>(2 * c, c) = Gd;
      H(c, 2 * c) = b0[c] - b2[c] * a0[c];
      H(c, 2 * c + 1) = b1[c] - b2[c] * a1[c];
    }
    const Eigen::Matrix<double, 3, NX> C_f = C_x.template topRows<3>();
    A.template bottomRows<NW>() = G_d * C_f;
    A.template block<NW, NW>(16, 16) = F_d;
    B.template bottomRows<NW>() = G_d * C_u.template topRows<3>();
    // The measured specific force is f0 + H w + b2 (f - f0): the output depends on w, and the direct
    // term scales the force rows of the Jacobian.
    for (int c = 0; c < 3; ++c) {
      C_x.row(c).template head<16>() *= b2[c];
      C_u.row(c) *= b2[c];
    }
    C_x.template block<3, NW>(0, 16) = H;
  }

  // Weights; the stage cost is divided by N (eq. 11), and 1/2 z'Hz = ||.||^2 needs the factor 2.
  Eigen::Matrix<double, NY, NY> W_y = w_y.cwiseAbs2().asDiagonal();
  Eigen::Matrix<double, NX, 1> W_x = Eigen::Matrix<double, NX, 1>::Zero();
  Eigen::Matrix<double, NX, 1> W_xN = Eigen::Matrix<double, NX, 1>::Zero();
  W_x << w_q.cwiseAbs2(), w_v.cwiseAbs2(), Eigen::Matrix<double, NW, 1>::Zero();
  W_xN << w_qN.cwiseAbs2(), w_vN.cwiseAbs2(), Eigen::Matrix<double, NW, 1>::Zero();
  if constexpr (NW > 0) W_x.template tail<NW>().setConstant(1e-4);  // Keeps Q_k positive definite.
  Eigen::Matrix<double, NX, 1> x_neutral = Eigen::Matrix<double, NX, 1>::Zero();
  x_neutral.template head<NA>() = q_neutral;

  // Initial state: near neutral, moving (about 30 % of the velocity limit), deterministic.
  Eigen::Matrix<double, NX, 1> x0 = x_neutral;
  for (int i = 0; i < NA; ++i) {
    x0(i) += 0.1 * (q_max(i) - q_min(i)) * std::sin(1.0 + i);
    x0(NA + i) = 0.3 * v_max(i) * std::cos(2.0 + 3.0 * i);
  }
  x0(7) = 1.55;
  x0(NA + 7) = 0.0;

  // Previous input of the RTI scheme (linearisation point) for the Levenberg-Marquardt term.
  const Vec8 u_prev = 0.2 * u_max.cwiseProduct(Eigen::Matrix<double, 8, 1>::LinSpaced(-1, 1));

  for (int k = 0; k <= N; ++k) {
    // Reference at stage time t = k T: a surge doublet (4 m/s^2, 2 s), a sustained lateral force
    // (2 m/s^2), a heave doublet (2 m/s^2, 1 s) and a yaw-rate triangle (1 rad/s peak).
    const double t = k * T + config.time_offset, s = config.reference_scale;
    Eigen::Matrix<double, NY, 1> y_ref = Eigen::Matrix<double, NY, 1>::Zero();
    y_ref(0) = s * (t < 1.0 ? 4.0 : (t < 2.0 ? -4.0 : 0.0));
    y_ref(1) = s * 2.0;
    y_ref(2) = s * (t < 0.5 ? 2.0 : (t < 1.0 ? -2.0 : 0.0));
    y_ref(5) = s * std::max(0.0, 1.0 - std::abs(t - 1.2) / 0.6);
    y_ref(3) = s * 0.3 * std::sin(2.0 * t);
    // Outputs are linear in (x - x_neutral, u) around the upright cabin at rest: y = y0 + C dx + C_u u
    // with y0 the rest value (0, 0, -9.81, 0, 0, 0) and y_ref given relative to it.
    if (k < N) {
      qp.Q[k] = (2.0 / N) * (C_x.transpose() * W_y * C_x);
      qp.Q[k].diagonal() += (2.0 / N) * W_x;
      qp.S[k] = (2.0 / N) * (C_u.transpose() * W_y * C_x);
      qp.R[k] = (2.0 / N) * (C_u.transpose() * W_y * C_u);
      qp.R[k].diagonal() += (2.0 / N) * w_u.cwiseAbs2() + Vec8::Constant(2.0 * config.lm_beta);
      // Gradient of ||C (z - z_neutral) - y_ref||^2_W / N + ||x - x_neutral||^2_Wx / N + beta ||u - u_prev||^2.
      const Eigen::Matrix<double, NY, 1> y_off = -C_x * x_neutral - y_ref;
      qp.q[k] = (2.0 / N) * (C_x.transpose() * W_y * y_off - W_x.cwiseProduct(x_neutral));
      qp.r[k] = (2.0 / N) * (C_u.transpose() * W_y * y_off) - 2.0 * config.lm_beta * u_prev;
      qp.A[k] = A;
      qp.B[k] = B;
      qp.b[k].setZero();
      qp.u_lower[k] = -u_max;
      qp.u_upper[k] = u_max;
    } else {
      qp.Q[k] = Eigen::Matrix<double, NX, NX>::Zero();
      qp.Q[k].diagonal() = 2.0 * W_xN;
      if constexpr (NW > 0) qp.Q[k].diagonal().template tail<NW>().setConstant(1e-4);
      qp.q[k] = -2.0 * W_xN.cwiseProduct(x_neutral);
    }
    // Limits with constraint tightening, eq. (14); terminal velocities nearly zero.
    const double shrink =
        config.tightening_alpha * std::min(k, config.tightening_stages) / (2.0 * config.tightening_stages);
    Eigen::Matrix<double, NX, 1> lo, hi;
    lo.template head<NA>() = q_min + shrink * (q_max - q_min);
    hi.template head<NA>() = q_max - shrink * (q_max - q_min);
    const Vec8 v_lim = k == N ? Vec8::Constant(v_max_terminal) : Vec8(v_max * (1.0 - 2.0 * shrink));
    lo.template segment<NA>(NA) = -v_lim;
    hi.template segment<NA>(NA) = v_lim;
    if constexpr (NW > 0) {
      lo.template tail<NW>().setConstant(-50.0);
      hi.template tail<NW>().setConstant(50.0);
    }
    qp.x_lower[k] = lo;
    qp.x_upper[k] = hi;
  }
  qp.FixInitialState(x0);
  return qp;
}

// Both sizes are compiled once, in online/qp/standard_problems.cc (cms_qp): each instantiation costs
// about 20 s of compile time (docs/build.md).
extern template OcpQp<16, 8> MakeStandardProblem<16>(const StandardProblemConfig&);
extern template OcpQp<22, 8> MakeStandardProblem<22>(const StandardProblemConfig&);

}  // namespace cms::qp
