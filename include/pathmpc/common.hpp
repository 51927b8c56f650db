// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file common.hpp
/// Scalar aliases, constants and small numeric helpers shared by every module.

#include <Eigen/Core>

#include <pathmpc/detail/instances_abi.hpp>

#include <cmath>
#include <limits>

namespace pathmpc {

/// Signed type of every index, size and dimension in the library (Eigen::Index).
using Index = Eigen::Index;

/// Dynamic-size column vector (n x 1).
template <typename Scalar>
using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
/// Dynamic-size matrix (rows x cols, column-major).
template <typename Scalar>
using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
/// Fixed-size 2 x 1 vector, e.g. a planar point (x, y) [m].
template <typename Scalar>
using Vector2 = Eigen::Matrix<Scalar, 2, 1>;
/// Fixed-size 2 x 2 matrix.
template <typename Scalar>
using Matrix2 = Eigen::Matrix<Scalar, 2, 2>;

/// pi in the requested precision.
template <typename Scalar>
constexpr Scalar pi() {
  return static_cast<Scalar>(3.14159265358979323846264338327950288L);
}

/// Positive infinity, used for absent bounds.
template <typename Scalar>
constexpr Scalar infinity() {
  return std::numeric_limits<Scalar>::infinity();
}

/// Wraps an angle [rad] to (-pi, pi].
template <typename Scalar>
Scalar wrap_angle(Scalar a) {
  // An angle already in range is returned as it is: the fmod round trip below would round it
  // (a + pi loses the low bits of a small a).
  if (a > -pi<Scalar>() && a <= pi<Scalar>()) return a;
  const Scalar two_pi = Scalar(2) * pi<Scalar>();
  a = std::fmod(a + pi<Scalar>(), two_pi);
  if (a <= Scalar(0)) a += two_pi;
  return a - pi<Scalar>();
}

/// A planar pose in the global frame: position [m] of the rear-axle centre and
/// heading [rad], counter-clockwise from the global x axis.
template <typename Scalar>
struct Pose2 {
  Scalar x{0};    ///< [m]
  Scalar y{0};    ///< [m]
  Scalar yaw{0};  ///< [rad]
};

}  // namespace pathmpc
