// The standard problems of both sizes, compiled once for every target that links cms_qp (see the extern
// declarations at the end of standard_problems.h; docs/build.md).
#include "online/qp/standard_problems.h"

namespace cms::qp {
template OcpQp<16, 8> MakeStandardProblem<16>(const StandardProblemConfig&);
template OcpQp<22, 8> MakeStandardProblem<22>(const StandardProblemConfig&);
}  // namespace cms::qp
