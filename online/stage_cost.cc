#include "online/stage_cost.h"

#include "io/errors.h"

namespace cms {
namespace {

double Square(double value) { return value * value; }

}  // namespace

double StageCost(const CmsParameters& params, const VecY& y, const VecY& y_reference, const VecX& x,
                 const VecX& x_reference, const VecU& u) {
  // ||e||^2_{diag(w)^2} = sum (w_i e_i)^2  (eq. 12, SPEC 6). Plain loops: GCC 12 warns falsely
  // (-Wuninitialized in its AVX-512 intrinsics) on Eigen's vectorised reduction of these sizes.
  double output = 0.0, state = 0.0, input = 0.0;
  for (int i = 0; i < kNy; ++i) output += Square(params.w_y(i) * (y(i) - y_reference(i)));
  for (int i = 0; i < kNumAxes; ++i) {
    state += Square(params.w_q(i) * (x(i) - x_reference(i))) +
             Square(params.w_v(i) * (x(kNumAxes + i) - x_reference(kNumAxes + i)));
    input += Square(params.w_u(i) * u(i));
  }
  return output + state + input;
}

const char* ToString(OutputSource source) {
  return source == OutputSource::kModel ? "y_model" : "y_measured";
}

double MeanStageCost(const CmsParameters& params, const Trajectory& t, const VecX& x_reference,
                     OutputSource source, double t_begin, double t_end) {
  const Eigen::MatrixXd& outputs = source == OutputSource::kModel ? t.y_model : t.y_measured;
  if (outputs.rows() != t.time.size() || outputs.cols() != kNy) {
    throw InputError(std::string("trajectory has no /") + ToString(source) + " of " +
                     std::to_string(t.time.size()) + " x " + std::to_string(kNy));
  }
  double sum = 0.0;
  int count = 0;
  for (Eigen::Index i = 0; i < t.time.size(); ++i) {
    if (t.time(i) < t_begin || t.time(i) > t_end) continue;
    VecX x;
    x.head<kNumAxes>() = t.q.row(i).transpose();
    x.tail<kNumAxes>() = t.v.row(i).transpose();
    const VecU u = t.u.row(i).transpose();
    const VecY y = outputs.row(i).transpose();
    const VecY y_reference = t.y_reference.row(i).transpose();
    sum += StageCost(params, y, y_reference, x, x_reference, u);
    ++count;
  }
  if (count == 0) throw InputError("no trajectory row in the time window");
  return sum / count;
}

}  // namespace cms
