// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file discretise.hpp
/// Linearisation of the spatial bicycle about an operating point and its discretisation over one
/// sampling distance ds = v Ts (docs/formulation.md §7-8; thesis §III-C and Eq. (12)):
///
///     x_{k+1} = A_k x_k + B_k delta_k + c_k
///
/// and the augmented steering-increment form with xa = (e_y, e_psi, u_prev) (docs/formulation.md
/// §9; thesis Eq. (11), (13)):
///
///     xa_{k+1} = [A_k B_k; 0 1] xa_k + [B_k; 1] du_k + [c_k; 0].

#include <pathmpc/detail/expm.hpp>
#include <pathmpc/spatial_model.hpp>

#include <vector>

namespace pathmpc {

/// How a linearised model is discretised over one step ds.
enum class Discretisation {
  euler,  ///< forward Euler, as in the thesis: A = I + ds Jx, B = ds Ju, c = ds w
  exact,  ///< zero-order hold: matrix exponential of the affine Jacobian (exact for the linear
          ///< model)
};

/// Where the model is linearised at each stage of the horizon.
enum class Linearisation {
  fixed,   ///< x_bar = 0, delta_bar = atan(l kappa_k): the path's steady state
  moving,  ///< x_bar, delta_bar = the previous prediction shifted by one stage (LTV)
};

/// The enumerator's name: "euler" or "exact".
inline const char* to_string(Discretisation d) {
  return d == Discretisation::euler ? "euler" : "exact";
}
/// The enumerator's name: "fixed" or "moving".
inline const char* to_string(Linearisation l) {
  return l == Linearisation::fixed ? "fixed" : "moving";
}

/// Augmented matrices of one stage in the steering-increment form.
template <typename Scalar>
struct AugmentedStage {
  Eigen::Matrix<Scalar, 3, 3> A;  ///< [A_k B_k; 0 1]
  Eigen::Matrix<Scalar, 3, 1> B;  ///< [B_k; 1]
  Eigen::Matrix<Scalar, 3, 1> c;  ///< [c_k; 0]
};

/// The horizon's affine models (A_k, B_k, c_k), k = 0..N-1, in storage sized once by resize().
template <typename Scalar>
struct LinearModelSequence {
  std::vector<Matrix2<Scalar>> A;  ///< 2 x 2 state transition of stage k
  std::vector<Vector2<Scalar>> B;  ///< 2 x 1 steering input of stage k
  std::vector<Vector2<Scalar>> c;  ///< 2 x 1 affine term of stage k (0 at an equilibrium)

  LinearModelSequence() = default;
  /// Storage for n stages, initialised as by resize(n).
  explicit LinearModelSequence(Index n) { resize(n); }

  /// Sets the number of stages to n (allocates); every stage becomes A = I, B = 0, c = 0.
  /// @pre n >= 0.
  void resize(Index n) {
    A.assign(static_cast<std::size_t>(n), Matrix2<Scalar>::Identity());
    B.assign(static_cast<std::size_t>(n), Vector2<Scalar>::Zero());
    c.assign(static_cast<std::size_t>(n), Vector2<Scalar>::Zero());
  }
  /// Number of stages N.
  Index size() const { return static_cast<Index>(A.size()); }

  /// Stage k in the augmented steering-increment form (docs/formulation.md §9; thesis Eq. (13),
  /// with 0 in the steering row of the affine term as Eq. (11) requires).
  AugmentedStage<Scalar> augmented(Index k) const {
    const auto i = static_cast<std::size_t>(k);
    AugmentedStage<Scalar> s;
    s.A.setZero();
    s.A.template topLeftCorner<2, 2>() = A[i];
    s.A.template topRightCorner<2, 1>() = B[i];
    s.A(2, 2) = Scalar(1);
    s.B << B[i], Scalar(1);
    s.c << c[i], Scalar(0);
    return s;
  }
};

/// Linearises the spatial model about (x_bar, delta_bar) at curvature kappa and discretises it over
/// ds [m]. The affine term keeps the linear model exact at the operating point:
/// w = f(x_bar, delta_bar) - Jx x_bar - Ju delta_bar (docs/formulation.md §7). Euler gives
/// A = I + ds Jx, B = ds Ju, c = ds w (§8; thesis Eq. (12) on a straight path at the fixed point);
/// exact is the zero-order hold of §8 (one 4 x 4 matrix exponential).
template <typename Scalar>
void discretise_stage(const SpatialBicycle<Scalar>& model, const SpatialState<Scalar>& x_bar,
                      Scalar delta_bar, Scalar kappa, Scalar ds, Discretisation method,
                      Matrix2<Scalar>& A, Vector2<Scalar>& B, Vector2<Scalar>& c) {
  Matrix2<Scalar> jx;
  Vector2<Scalar> ju;
  const SpatialState<Scalar> f = model.derivative(x_bar, delta_bar, kappa, &jx, &ju);
  const Vector2<Scalar> w = f - jx * x_bar - ju * delta_bar;
  if (method == Discretisation::euler) {
    A = Matrix2<Scalar>::Identity() + ds * jx;
    B = ds * ju;
    c = ds * w;
    return;
  }
  // Zero-order hold: exp([Jx Ju w; 0 0 0; 0 0 0] ds) = [A B c; 0 1 0; 0 0 1].
  Eigen::Matrix<Scalar, 4, 4> m = Eigen::Matrix<Scalar, 4, 4>::Zero();
  m.template topLeftCorner<2, 2>() = jx * ds;
  m.template block<2, 1>(0, 2) = ju * ds;
  m.template block<2, 1>(0, 3) = w * ds;
  const Eigen::Matrix<Scalar, 4, 4> e = detail::expm<Scalar, 4>(m);
  A = e.template topLeftCorner<2, 2>();
  B = e.template block<2, 1>(0, 2);
  c = e.template block<2, 1>(0, 3);
}

/// Fixed-point linearisation over the horizon: stage k about x_bar = 0, delta_bar = atan(l
/// kappa_k). kappa has one curvature [1/m] per stage; out must have kappa.size() stages.
/// See docs/formulation.md §7; for kappa = 0 this is the thesis's operating point
/// e_y = e_psi = delta = 0 (thesis §III-C).
template <typename Scalar>
void linearise_fixed(const SpatialBicycle<Scalar>& model, const VectorX<Scalar>& kappa, Scalar ds,
                     Discretisation method, LinearModelSequence<Scalar>& out) {
  eigen_assert(out.size() == kappa.size());
  for (Index k = 0; k < kappa.size(); ++k) {
    const auto i = static_cast<std::size_t>(k);
    discretise_stage(model, SpatialState<Scalar>::Zero().eval(),
                     model.steady_state_steering(kappa(k)), kappa(k), ds, method, out.A[i],
                     out.B[i], out.c[i]);
  }
}

/// Linearisation along a trajectory (LTV): stage k about (x_bar.col(k), delta_bar(k)).
/// x_bar is 2 x N, delta_bar and kappa have N entries; out must have N stages.
/// See docs/formulation.md §7 (the thesis's linearisation around the last calculated state).
template <typename Scalar>
void linearise_moving(const SpatialBicycle<Scalar>& model, const VectorX<Scalar>& kappa,
                      const Eigen::Matrix<Scalar, 2, Eigen::Dynamic>& x_bar,
                      const VectorX<Scalar>& delta_bar, Scalar ds, Discretisation method,
                      LinearModelSequence<Scalar>& out) {
  eigen_assert(out.size() == kappa.size() && x_bar.cols() == kappa.size() &&
               delta_bar.size() == kappa.size());
  for (Index k = 0; k < kappa.size(); ++k) {
    const auto i = static_cast<std::size_t>(k);
    discretise_stage(model, SpatialState<Scalar>(x_bar.col(k)), delta_bar(k), kappa(k), ds, method,
                     out.A[i], out.B[i], out.c[i]);
  }
}

}  // namespace pathmpc
