// A forward-mode scalar carrying value, gradient and Hessian, for the exact Hessian option of the
// offline optimizer (second derivatives of the inertial output y(q, v, u), paper eq. 8-10).
//
// Why not ceres::Jet<ceres::Jet<double, N>, N>: the core templates mix `double` and `T` (e.g.
// `row.theta_sign * q[i]`, `T(2.0)`), which nested ceres jets do not support (their scalar
// operators deduce T = Jet<double, N> and their constructor from a scalar is explicit). This type
// supports exactly the operations the kinematics use: + - * / with itself and with double, sin,
// cos. It is slow (an N x N matrix per scalar) and meant only for the exact-Hessian option and
// tests.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace cms {
namespace offline_internal {

template <int N>
struct HessianJet {
  using Grad = Eigen::Matrix<double, N, 1>;
  using Hess = Eigen::Matrix<double, N, N>;

  HessianJet() : a(0.0), v(Grad::Zero()), h(Hess::Zero()) {}
  explicit HessianJet(double value) : a(value), v(Grad::Zero()), h(Hess::Zero()) {}
  // The independent variable k with value `value`.
  HessianJet(double value, int k) : a(value), v(Grad::Zero()), h(Hess::Zero()) { v[k] = 1.0; }

  HessianJet& operator+=(const HessianJet& o) {
    a += o.a;
    v += o.v;
    h += o.h;
    return *this;
  }
  HessianJet& operator-=(const HessianJet& o) {
    a -= o.a;
    v -= o.v;
    h -= o.h;
    return *this;
  }
  HessianJet& operator*=(const HessianJet& o) {
    *this = *this * o;
    return *this;
  }
  HessianJet& operator+=(double s) {
    a += s;
    return *this;
  }
  HessianJet& operator*=(double s) {
    a *= s;
    v *= s;
    h *= s;
    return *this;
  }

  double a;  // value
  Grad v;    // gradient
  Hess h;    // Hessian
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};

// phi(f) for a scalar function with first and second derivative d1, d2 at f.a.
template <int N>
inline HessianJet<N> Chain(const HessianJet<N>& f, double value, double d1, double d2) {
  HessianJet<N> r;
  r.a = value;
  r.v = d1 * f.v;
  r.h = d1 * f.h + d2 * f.v * f.v.transpose();
  return r;
}

template <int N>
inline HessianJet<N> operator-(const HessianJet<N>& f) {
  HessianJet<N> r;
  r.a = -f.a;
  r.v = -f.v;
  r.h = -f.h;
  return r;
}
template <int N>
inline const HessianJet<N>& operator+(const HessianJet<N>& f) {
  return f;
}
template <int N>
inline HessianJet<N> operator+(HessianJet<N> f, const HessianJet<N>& g) {
  return f += g;
}
template <int N>
inline HessianJet<N> operator-(HessianJet<N> f, const HessianJet<N>& g) {
  return f -= g;
}
template <int N>
inline HessianJet<N> operator*(const HessianJet<N>& f, const HessianJet<N>& g) {
  HessianJet<N> r;
  r.a = f.a * g.a;
  r.v = f.a * g.v + g.a * f.v;
  const typename HessianJet<N>::Hess cross = f.v * g.v.transpose();
  r.h = f.a * g.h + g.a * f.h + cross + cross.transpose();
  return r;
}
template <int N>
inline HessianJet<N> Inverse(const HessianJet<N>& g) {
  const double inv = 1.0 / g.a;
  return Chain(g, inv, -inv * inv, 2.0 * inv * inv * inv);
}
template <int N>
inline HessianJet<N> operator/(const HessianJet<N>& f, const HessianJet<N>& g) {
  return f * Inverse(g);
}

template <int N>
inline HessianJet<N> operator+(HessianJet<N> f, double s) {
  return f += s;
}
template <int N>
inline HessianJet<N> operator+(double s, HessianJet<N> f) {
  return f += s;
}
template <int N>
inline HessianJet<N> operator-(HessianJet<N> f, double s) {
  return f += -s;
}
template <int N>
inline HessianJet<N> operator-(double s, const HessianJet<N>& f) {
  return (-f) += s;
}
template <int N>
inline HessianJet<N> operator*(HessianJet<N> f, double s) {
  return f *= s;
}
template <int N>
inline HessianJet<N> operator*(double s, HessianJet<N> f) {
  return f *= s;
}
template <int N>
inline HessianJet<N> operator/(HessianJet<N> f, double s) {
  return f *= (1.0 / s);
}
template <int N>
inline HessianJet<N> operator/(double s, const HessianJet<N>& f) {
  return Inverse(f) *= s;
}

template <int N>
inline HessianJet<N> sin(const HessianJet<N>& f) {
  const double s = std::sin(f.a), c = std::cos(f.a);
  return Chain(f, s, c, -s);
}
template <int N>
inline HessianJet<N> cos(const HessianJet<N>& f) {
  const double s = std::sin(f.a), c = std::cos(f.a);
  return Chain(f, c, -s, -c);
}

}  // namespace offline_internal
}  // namespace cms

namespace Eigen {

template <int N>
struct NumTraits<cms::offline_internal::HessianJet<N>> {
  using Real = cms::offline_internal::HessianJet<N>;
  using NonInteger = Real;
  using Nested = Real;
  using Literal = Real;
  static Real dummy_precision() { return Real(1e-12); }
  static Real epsilon() { return Real(std::numeric_limits<double>::epsilon()); }
  static Real highest() { return Real(std::numeric_limits<double>::max()); }
  static Real lowest() { return Real(-std::numeric_limits<double>::max()); }
  static int digits10() { return NumTraits<double>::digits10(); }
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned,
    ReadCost = 1 + N + N * N,
    AddCost = 1 + N + N * N,
    MulCost = 3 + 3 * N + 4 * N * N,
    HasFloatingPoint = 1,
    RequireInitialization = 1
  };
};

template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<cms::offline_internal::HessianJet<N>, double, BinaryOp> {
  using ReturnType = cms::offline_internal::HessianJet<N>;
};
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<double, cms::offline_internal::HessianJet<N>, BinaryOp> {
  using ReturnType = cms::offline_internal::HessianJet<N>;
};

}  // namespace Eigen
