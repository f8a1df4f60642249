// The solver sizes of the tests' small hand-made and random problems, compiled once each in the
// library cms_qp_test_solvers (one generated translation unit a size; tests/qp/CMakeLists.txt lists
// the same sizes) instead of in every test file that uses them. The controller's sizes (16, 8) and
// (22, 8) come from cms_qp (docs/build.md).
#pragma once

#include "online/qp/riccati_ipm_solver.h"

namespace cms::qp {
extern template class RiccatiIpmSolver<1, 1>;
extern template class RiccatiIpmSolver<2, 1>;
extern template class RiccatiIpmSolver<3, 2>;
extern template class RiccatiIpmSolver<4, 2>;
extern template class RiccatiIpmSolver<5, 3>;
extern template class RiccatiIpmSolver<6, 3>;
}  // namespace cms::qp
