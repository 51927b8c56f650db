// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file detail/expm.hpp
/// Matrix exponential of a small fixed-size matrix by scaling and squaring with a Taylor series.
/// Used for the zero-order-hold discretisation, where the argument is J ds with a small norm,
/// so few squarings are needed and the result is accurate to rounding (docs/formulation.md §8,
/// "exact"; the thesis discretises with forward Euler only, Eq. (12)).

#include <Eigen/Core>

#include <cmath>
#include <limits>

namespace pathmpc::detail {

template <typename Scalar, int N>
Eigen::Matrix<Scalar, N, N> expm(const Eigen::Matrix<Scalar, N, N>& m) {
  using Mat = Eigen::Matrix<Scalar, N, N>;
  // Scale so that ||m / 2^k||_1 <= 1/2: the series then converges fast and stays well conditioned.
  const Scalar norm = m.cwiseAbs().colwise().sum().maxCoeff();
  int squarings = 0;
  Scalar scale = Scalar(1);
  while (norm * scale > Scalar(0.5) && squarings < 64) {
    scale *= Scalar(0.5);
    ++squarings;
  }
  const Mat a = m * scale;
  Mat term = Mat::Identity();
  Mat result = Mat::Identity();
  // With ||a|| <= 1/2 the k-th term is below 2^-k / k!; 18 terms reach double rounding.
  for (int k = 1; k <= 18; ++k) {
    term = (term * a) / Scalar(k);
    result += term;
    if (term.cwiseAbs().maxCoeff() <= std::numeric_limits<Scalar>::epsilon() * Scalar(1e-2)) break;
  }
  for (int i = 0; i < squarings; ++i) result = (result * result).eval();
  return result;
}

}  // namespace pathmpc::detail
