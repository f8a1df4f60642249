// Fixed sizes and Eigen aliases shared by the whole project (paper Sec. III-A: n_a = 8 axes,
// state x = [q; v] in R^16, input u in R^8, output y = [f_H; omega_H] in R^6, Sec. VI: w in R^6).
#pragma once

#include <Eigen/Core>

namespace cms {

constexpr int kNumAxes = 8;              // n_a
constexpr int kNx = 2 * kNumAxes;        // n_x = 16, x = [q; v]            (eq. 1)
constexpr int kNu = kNumAxes;            // n_u = 8, average accelerations  (eq. 3)
constexpr int kNy = 6;                   // n_y, y = [f_H; omega_H]         (eq. 10)
constexpr int kNw = 6;                   // vibration state, 2 per channel  (Sec. VI)
constexpr int kNxAug = kNx + kNw;        // augmented state x_aug = [x; w]  (eq. 15)
constexpr int kNumDhAxes = 7;            // axes 0..6 follow Table I; axis 7 is the cabin rail

template <typename T, int R, int C = 1>
using Mat = Eigen::Matrix<T, R, C>;
template <typename T>
using Vec3T = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3T = Eigen::Matrix<T, 3, 3>;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using VecAxes = Eigen::Matrix<double, kNumAxes, 1>;
using VecX = Eigen::Matrix<double, kNx, 1>;
using VecU = Eigen::Matrix<double, kNu, 1>;
using VecY = Eigen::Matrix<double, kNy, 1>;
using VecW = Eigen::Matrix<double, kNw, 1>;
using VecXAug = Eigen::Matrix<double, kNxAug, 1>;

}  // namespace cms
