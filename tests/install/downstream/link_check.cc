// Links the installed offline and online libraries (and so their dependencies: Ipopt, HDF5, the QP
// solver) through the CMake package's usage requirements.
#include <cstdio>

#include "offline/offline_solver.h"
#include "online/closed_loop.h"

int main() {
  std::printf("offline_hessian %s\n", cms::ToString(cms::OfflineHessian::kHybrid).c_str());
  std::printf("online_model %s\n", cms::ToString(cms::ParseControllerModel("am")));
  return 0;
}
