// The solver for the controller's plain model (n_x = 16), compiled once for every target
// that links cms_qp (see the extern declarations at the end of riccati_ipm_solver.h; docs/build.md).
#include "online/qp/riccati_ipm_solver.h"

namespace cms::qp {
template class RiccatiIpmSolver<16, 8>;
}  // namespace cms::qp
