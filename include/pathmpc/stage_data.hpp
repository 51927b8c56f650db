// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file stage_data.hpp
/// The per-stage data of one MPC problem that the condenser turns into the QP's bounds, the
/// body rows and the references (docs/formulation.md §10-12).

#include <pathmpc/common.hpp>

namespace pathmpc {

/// Per-stage data of one MPC problem; every vector has N entries, entry k refers to the state
/// xa_{k+1} (arc length s_0 + (k+1) ds) or to the input u_k. The corridor bounds points of the
/// body (OcpLayout's order: P per side, the right side first): point p has the linearised lateral
/// offset
///     e_p,k+1 = body_constant(p, k) + body_gain_e_y(p, k) e_y,k+1
///               + body_gain_e_psi(p, k) e_psi,k+1
/// and stays above body_bound(p, k) (right side, p < P) or below it (left side),
/// docs/formulation.md §12, "Body constraints". With the defaults of resize() every point is the
/// reference point itself, and with set_corridor() the rows are the thesis's bounds on e_y (its
/// Eq. (19)).
template <typename Scalar>
struct StageData {
  MatrixX<Scalar> body_bound;       ///< [m] 2P x N: lb (right side) or ub (left side), may be inf
  MatrixX<Scalar> body_constant;    ///< [m] 2P x N: offset of point p at e_y = e_psi = 0
  MatrixX<Scalar> body_gain_e_y;    ///< 2P x N: d e_p / d e_y
  MatrixX<Scalar> body_gain_e_psi;  ///< [m/rad] 2P x N: d e_p / d e_psi
  VectorX<Scalar>
      steer_reference;  ///< uref_k [rad] that Q4 measures u_k against (0 or atan(l kappa))
  /// eref_k [m] that Q1 (and the terminal weight) measures e_y,k+1 against: 0 (the path), or
  /// where an obstacle ahead will need the vehicle (the controller's preview, formulation §12)
  VectorX<Scalar> e_y_reference;
  /// [rad] what Q2 measures e_psi,k+1 against: the model's steady heading error on the path (0
  /// for the kinematic model; the rear axle's crab angle with the dynamic model, formulation §18;
  /// less atan(d_y) against an estimated lateral drift, §20)
  VectorX<Scalar> e_psi_reference;
  Scalar max_steer{Scalar(30) * pi<Scalar>() / Scalar(180)};  ///< u_max [rad], soft
  Scalar max_steer_increment{pi<Scalar>() / Scalar(60)};      ///< du_max [rad] per step, hard

  // Longitudinal data (the acceleration as a second input; docs/formulation.md §17), used only
  // by a condenser whose model has the acceleration; resize() sizes them all.
  /// E_ref,k [m^2/s^2]: the kinetic energy per unit mass v^2/2 that the speed weight measures
  /// E_k+1 against (the speed profile)
  VectorX<Scalar> energy_reference;
  /// E_max,k [m^2/s^2] >= 0: the soft upper bound of the speed row E_k+1 - energy_accel_gain(k)
  /// a_k (with the gain 0 everywhere but at a stop: E_k+1 itself)
  VectorX<Scalar> energy_max;
  /// Lower bound of the speed row, 0 (the speed stays >= 0) or -inf: beyond a planned stop the
  /// linear model's E may go below 0 (the vehicle stopped within the stage; formulation §17)
  VectorX<Scalar> energy_min;
  /// [m] (1 - theta) ds at the stage where a stop point lies at theta ds into it: the row is then
  /// the energy at the stop point, E_k+1 - (1 - theta) ds a_k; 0 elsewhere
  VectorX<Scalar> energy_accel_gain;
  /// The lateral-acceleration rows at stage k + 1 (formulation §17, "Lateral acceleration"):
  ///     lat_upper_constant(k) + lat_upper_gain_energy(k) E + lat_gain_wheel(k) delta <= a_max
  ///     lat_lower_constant(k) + lat_lower_gain_energy(k) E + lat_gain_wheel(k) delta >= -a_max
  /// with delta the wheel angle: the tangents of 2 E tan(delta) / l = +/-a_max
  VectorX<Scalar> lat_upper_constant;
  VectorX<Scalar> lat_upper_gain_energy;     ///< [1/m] the upper row's gain on E
  VectorX<Scalar> lat_lower_constant;        ///< [m/s^2] the lower row's constant
  VectorX<Scalar> lat_lower_gain_energy;     ///< [1/m] the lower row's gain on E
  VectorX<Scalar> lat_gain_wheel;            ///< [m/s^2/rad] both rows' gain on delta
  Scalar max_lat_accel{infinity<Scalar>()};  ///< a_lat,max [m/s^2], soft (inf: no limit)
  Scalar max_accel{Scalar(2)};               ///< a_max [m/s^2], hard
  Scalar max_decel{Scalar(4)};               ///< a_brake [m/s^2] (a >= -a_brake), hard
  Scalar max_accel_increment{Scalar(6)};     ///< [m/s^2] per stage, hard
  Scalar speed_scale{Scalar(1)};             ///< v_s [m/s] > 0: the speed weight applies to E / v_s

  StageData() = default;
  /// Data for n stages and points_per_side points per side, initialised as by resize().
  explicit StageData(Index n, Index points_per_side = 2) { resize(n, points_per_side); }
  /// Sizes everything to n stages and 2 points_per_side body points (allocates): no corridor
  /// bounds (-inf / +inf), every point at the reference point (constant 0, gains 1 and 0),
  /// steering and energy references 0, no speed bound, a lateral acceleration of 0; the scalar
  /// limits are kept.
  /// @pre n >= 0, points_per_side >= 1.
  void resize(Index n, Index points_per_side = 2) {
    points_per_side_ = points_per_side;
    const Index p = 2 * points_per_side;
    body_bound.resize(p, n);
    body_bound.topRows(points_per_side).setConstant(-infinity<Scalar>());
    body_bound.bottomRows(points_per_side).setConstant(infinity<Scalar>());
    body_constant.setZero(p, n);
    body_gain_e_y.setOnes(p, n);
    body_gain_e_psi.setZero(p, n);
    steer_reference.setZero(n);
    e_y_reference.setZero(n);
    e_psi_reference.setZero(n);
    energy_reference.setZero(n);
    energy_max.setConstant(n, infinity<Scalar>());
    energy_min.setZero(n);
    energy_accel_gain.setZero(n);
    lat_upper_constant.setZero(n);
    lat_upper_gain_energy.setZero(n);
    lat_lower_constant.setZero(n);
    lat_lower_gain_energy.setZero(n);
    lat_gain_wheel.setZero(n);
  }

  /// P, the body points per side.
  Index points_per_side() const { return points_per_side_; }
  /// Sets the bounds of stage k: `lower` for every right-side point, `upper` for every left one.
  void set_corridor(Index k, Scalar lower, Scalar upper) {
    body_bound.col(k).head(points_per_side_).setConstant(lower);
    body_bound.col(k).tail(points_per_side_).setConstant(upper);
  }
  /// The linearised offset [m] of body point p at stage k for the state (e_y, e_psi).
  Scalar body_offset(Index p, Index k, Scalar e_y, Scalar e_psi) const {
    return body_constant(p, k) + body_gain_e_y(p, k) * e_y + body_gain_e_psi(p, k) * e_psi;
  }
  /// How far [m] body point p at stage k is beyond its bound for the state (e_y, e_psi); <= 0
  /// when the bound is met.
  Scalar body_violation(Index p, Index k, Scalar e_y, Scalar e_psi) const {
    const Scalar e = body_offset(p, k, e_y, e_psi);
    return p >= points_per_side_ ? e - body_bound(p, k) : body_bound(p, k) - e;
  }

 private:
  Index points_per_side_{2};
};

}  // namespace pathmpc
