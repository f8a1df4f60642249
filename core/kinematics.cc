// Instantiations of the kinematics templates for double and for the 24-dimensional jet that
// differentiates y with respect to (q, v, u).
#include "core/kinematics_impl.h"

#include "core/jet.h"

namespace cms {

using OutputJet = JetN<kNumOutputArgs>;

template void HeadPose<double>(const CmsParameters&, const double*, Mat3*, Vec3*);
template void ComputeHeadMotion<double>(const CmsParameters&, const double*, const double*,
                                        const double*, HeadMotion<double>*);
template void InertialOutput<double>(const CmsParameters&, const double*, const double*,
                                     const double*, double*);
template void HeadPose<OutputJet>(const CmsParameters&, const OutputJet*, Mat3T<OutputJet>*,
                                  Vec3T<OutputJet>*);
template void ComputeHeadMotion<OutputJet>(const CmsParameters&, const OutputJet*,
                                           const OutputJet*, const OutputJet*,
                                           HeadMotion<OutputJet>*);
template void InertialOutput<OutputJet>(const CmsParameters&, const OutputJet*, const OutputJet*,
                                        const OutputJet*, OutputJet*);

VecY InertialOutput(const CmsParameters& params, const VecX& x, const VecU& u) {
  VecY y;
  InertialOutput(params, x.data(), x.data() + kNumAxes, u.data(), y.data());
  return y;
}

VecY InertialOutputWithJacobian(const CmsParameters& params, const VecX& x, const VecU& u,
                                OutputJacobian* jacobian) {
  if (jacobian == nullptr) return InertialOutput(params, x, u);
  OutputJet args[kNumOutputArgs];
  SeedJets(x, 0, args);                 // q, v
  SeedJets(u, kNx, args + kNx);         // u
  OutputJet y[kNy];
  InertialOutput(params, args, args + kNumAxes, args + kNx, y);
  VecY value;
  for (int i = 0; i < kNy; ++i) {
    value[i] = y[i].a;
    jacobian->row(i) = y[i].v.transpose();
  }
  return value;
}

}  // namespace cms
