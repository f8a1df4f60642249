#include "offline/output_hessian.h"

#include "core/kinematics_impl.h"
#include "offline/second_order_jet.h"

namespace cms {

using offline_internal::HessianJet;
using OutputHessianJet = HessianJet<kNumOutputArgs>;

template void InertialOutput<OutputHessianJet>(const CmsParameters&, const OutputHessianJet*,
                                               const OutputHessianJet*, const OutputHessianJet*,
                                               OutputHessianJet*);

OutputHessian WeightedOutputHessian(const CmsParameters& params, const VecX& x, const VecU& u,
                                    const VecY& weights) {
  OutputHessianJet args[kNumOutputArgs];
  for (int i = 0; i < kNx; ++i) args[i] = OutputHessianJet(x[i], i);
  for (int i = 0; i < kNu; ++i) args[kNx + i] = OutputHessianJet(u[i], kNx + i);
  OutputHessianJet y[kNy];
  InertialOutput(params, args, args + kNumAxes, args + kNx, y);
  OutputHessian h = OutputHessian::Zero();
  for (int i = 0; i < kNy; ++i) {
    if (weights[i] != 0.0) h += weights[i] * y[i].h;
  }
  return h;
}

}  // namespace cms
