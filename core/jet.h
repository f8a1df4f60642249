// ceres::Jet, the forward-mode automatic differentiation scalar used for every Jacobian.
#pragma once

#include <ceres/jet.h>

#include "core/types.h"

namespace cms {

template <int N>
using JetN = ceres::Jet<double, N>;

// Seeds jets with values x and unit derivatives at offset..offset+n-1.
template <int N, typename Derived>
void SeedJets(const Eigen::MatrixBase<Derived>& x, int offset, JetN<N>* jets) {
  for (int i = 0; i < x.size(); ++i) {
    jets[i] = JetN<N>(x[i], offset + i);
  }
}

}  // namespace cms
