// Instantiations of the kinematics templates for double and for the 16-dimensional jet that
// differentiates y with respect to (q, v); y is affine in u, so dy/du comes from the recursion's
// input gain at no extra jet cost (the 24-dimensional jet took 40% longer).
#include "core/kinematics_impl.h"

#include "core/jet.h"

namespace cms {

using OutputJet = JetN<kNx>;

template void HeadPose<double>(const CmsParameters&, const double*, Mat3*, Vec3*);
template void ComputeHeadMotion<double>(const CmsParameters&, const double*, const double*,
                                        const double*, HeadMotion<double>*, bool);
template void InertialOutput<double>(const CmsParameters&, const double*, const double*,
                                     const double*, double*);
template void HeadPose<OutputJet>(const CmsParameters&, const OutputJet*, Mat3T<OutputJet>*,
                                  Vec3T<OutputJet>*);
template void ComputeHeadMotion<OutputJet>(const CmsParameters&, const OutputJet*,
                                           const OutputJet*, const OutputJet*,
                                           HeadMotion<OutputJet>*, bool);
template void InertialOutput<OutputJet>(const CmsParameters&, const OutputJet*, const OutputJet*,
                                        const OutputJet*, OutputJet*);

VecY InertialOutput(const CmsParameters& params, const VecX& x, const VecU& u) {
  VecY y;
  InertialOutput(params, x.data(), x.data() + kNumAxes, u.data(), y.data());
  return y;
}

// flatten: the whole jet recursion is inlined here. Without it GCC leaves the jets' 16-element copies as
// out-of-line calls and this takes over three times as long (docs/model.md, Speed).
__attribute__((flatten)) VecY InertialOutputWithJacobian(const CmsParameters& params, const VecX& x,
                                                         const VecU& u, OutputJacobian* jacobian) {
  if (jacobian == nullptr) return InertialOutput(params, x, u);
  OutputJet args[kNx + kNu];
  SeedJets(x, 0, args);  // q, v
  for (int i = 0; i < kNu; ++i) args[kNx + i] = OutputJet(u[i]);  // u: constants
  HeadMotion<OutputJet> m;
  ComputeHeadMotion(params, args, args + kNumAxes, args + kNx, &m, /*with_input_gain=*/true);
  Vec3T<OutputJet> g;
  g << OutputJet(params.gravity[0]), OutputJet(params.gravity[1]), OutputJet(params.gravity[2]);
  const Vec3T<OutputJet> f_world = g - m.accel_world;  // eq. (8)
  VecY value;
  for (int i = 0; i < 3; ++i) {
    const OutputJet f = m.R.col(i).dot(f_world);
    const OutputJet omega = m.R.col(i).dot(m.omega_world);
    value[i] = f.a;
    value[3 + i] = omega.a;
    jacobian->block<1, kNx>(i, 0) = f.v.transpose();
    jacobian->block<1, kNx>(3 + i, 0) = omega.v.transpose();
    for (int j = 0; j < kNu; ++j) {
      // d f_i / d u_j = -R_i . d r'' / d u_j; omega_H does not depend on u.
      double d = 0.0;
      for (int c = 0; c < 3; ++c) d -= m.R(c, i).a * m.accel_input_gain(c, j);
      (*jacobian)(i, kNx + j) = d;
      (*jacobian)(3 + i, kNx + j) = 0.0;
    }
  }
  return value;
}

}  // namespace cms
