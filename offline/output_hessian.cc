#include "offline/output_hessian.h"

#include "core/jet.h"
#include "core/kinematics_impl.h"
#include "offline/second_order_jet.h"

namespace cms {

using offline_internal::HessianJet;
using StateHessianJet = HessianJet<kNx>;  // second order in (q, v)
using StateJet = JetN<kNx>;

template void InertialOutput<StateHessianJet>(const CmsParameters&, const StateHessianJet*,
                                              const StateHessianJet*, const StateHessianJet*,
                                              StateHessianJet*);

namespace {

// s = sum_i c_i y_i(q, v, u) as a first-order jet in (q, v).
StateJet WeightedOutputJet(const CmsParameters& params, const StateJet* qv, const VecU& u,
                           const VecY& weights) {
  StateJet u_const[kNu];
  for (int j = 0; j < kNu; ++j) u_const[j] = StateJet(u[j]);
  StateJet y[kNy];
  InertialOutput(params, qv, qv + kNumAxes, u_const, y);
  StateJet s(0.0);
  for (int i = 0; i < kNy; ++i) s += weights[i] * y[i];
  return s;
}

}  // namespace

OutputHessian WeightedOutputHessian(const CmsParameters& params, const VecX& x, const VecU& u,
                                    const VecY& weights) {
  // y is affine in u (eq. 3: u enters r'' linearly and omega_H not at all), so d^2 s / du^2 = 0 and
  // d^2 s / d(q, v) du_j is the (q, v)-gradient of s(q, v, u + e_j) - s(q, v, u). Only the (q, v)
  // block needs second-order jets (16 x 16 instead of 24 x 24: about half the time).
  StateHessianJet qv[kNx];
  for (int i = 0; i < kNx; ++i) qv[i] = StateHessianJet(x[i], i);
  StateHessianJet u_const[kNu];
  for (int j = 0; j < kNu; ++j) u_const[j] = StateHessianJet(u[j]);
  StateHessianJet y[kNy];
  InertialOutput(params, qv, qv + kNumAxes, u_const, y);
  OutputHessian h = OutputHessian::Zero();
  for (int i = 0; i < kNy; ++i) {
    if (weights[i] != 0.0) h.topLeftCorner<kNx, kNx>() += weights[i] * y[i].h;
  }
  StateJet qv1[kNx];
  SeedJets(x, 0, qv1);
  const StateJet s0 = WeightedOutputJet(params, qv1, u, weights);
  for (int j = 0; j < kNu; ++j) {
    VecU u_j = u;
    u_j[j] += 1.0;
    const Eigen::Matrix<double, kNx, 1> cross =
        (WeightedOutputJet(params, qv1, u_j, weights) - s0).v;
    h.block<kNx, 1>(0, kNx + j) = cross;
    h.block<1, kNx>(kNx + j, 0) = cross.transpose();
  }
  return h;
}

}  // namespace cms
