// Second derivatives of the inertial output y(q, v, u) (paper eq. 8-10) for the exact-Hessian
// option of the offline optimizer: the Hessian of sum_i c_i y_i, by the forward second-order scalar
// of offline/second_order_jet.h on the core's kinematics template.
#pragma once

#include "core/kinematics.h"
#include "core/types.h"

namespace cms {

using OutputHessian = Eigen::Matrix<double, kNumOutputArgs, kNumOutputArgs>;  // 24 x 24, (q, v, u)

// sum_i weights_i d^2 y_i / d(q, v, u)^2 at (x, u). Exact; relies on y being affine in u (checked
// by the central-difference tests). About 0.2 ms.
OutputHessian WeightedOutputHessian(const CmsParameters& params, const VecX& x, const VecU& u,
                                    const VecY& weights);

}  // namespace cms
