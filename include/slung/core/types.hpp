#pragma once
// Fixed-size linear-algebra types used throughout slung (NED frame, SI units).

#include <Eigen/Core>

namespace slung {

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Vec3 = Eigen::Matrix<double, 3, 1>;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat2 = Eigen::Matrix<double, 2, 2>;
using Mat3 = Eigen::Matrix<double, 3, 3>;
using Mat5 = Eigen::Matrix<double, 5, 5>;

}  // namespace slung
