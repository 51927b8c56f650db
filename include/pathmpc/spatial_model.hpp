// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file spatial_model.hpp
/// The kinematic bicycle in road-aligned (Frenet) coordinates: the time-domain form
/// (docs/formulation.md §5; thesis Eq. (5a)-(5c)) and the spatial form with arc length s as the
/// independent variable (docs/formulation.md §6; thesis Eq. (6)-(8b), generalised to a curvature
/// kappa(s) = 1/rho_s), with analytic Jacobians (docs/formulation.md §6).

#include <pathmpc/bicycle.hpp>

namespace pathmpc {

/// Spatial state x = (e_y [m], e_psi [rad]); the input is the front steering angle delta [rad].
template <typename Scalar>
using SpatialState = Vector2<Scalar>;

/// The kinematic bicycle in Frenet coordinates. All functions are allocation-free and assume
/// 1 - kappa e_y > 0 (inside the path's radius of curvature) and |e_psi| < pi/2.
template <typename Scalar>
class SpatialBicycle {
 public:
  /// The model of a vehicle with wheelbase l = `wheelbase` [m].
  /// @throws std::invalid_argument when wheelbase is not finite and > 0.
  explicit SpatialBicycle(Scalar wheelbase) : l_(wheelbase) {
    if (!(std::isfinite(wheelbase) && wheelbase > 0))
      throw std::invalid_argument("SpatialBicycle: wheelbase must be finite and > 0, got " +
                                  std::to_string(static_cast<double>(wheelbase)));
  }
  /// The model with p.wheelbase; the other fields of p are neither used nor validated.
  /// @throws std::invalid_argument when p.wheelbase is not finite and > 0.
  explicit SpatialBicycle(const VehicleParameters<Scalar>& p) : SpatialBicycle(p.wheelbase) {}

  /// Wheelbase l [m].
  Scalar wheelbase() const { return l_; }

  /// Steering that holds the vehicle on a path of curvature kappa: atan(l kappa)
  /// (docs/formulation.md §6).
  Scalar steady_state_steering(Scalar kappa) const { return std::atan(l_ * kappa); }

  /// Spatial dynamics dx/ds = f(x, delta; kappa):
  ///   e_y'   = (1 - kappa e_y) tan(e_psi)
  ///   e_psi' = (1 - kappa e_y) tan(delta) / (l cos(e_psi)) - kappa
  /// When jx / ju are non-null they receive df/dx (2 x 2) and df/ddelta (2 x 1).
  /// See docs/formulation.md §6 (f and its Jacobians); thesis Eq. (8a), (8b) with 1/rho_s = kappa.
  SpatialState<Scalar> derivative(const SpatialState<Scalar>& x, Scalar delta, Scalar kappa,
                                  Matrix2<Scalar>* jx = nullptr,
                                  Vector2<Scalar>* ju = nullptr) const {
    const Scalar ey = x(0), epsi = x(1);
    const Scalar a = Scalar(1) - kappa * ey;  // ratio of path speed to projected speed
    const Scalar cp = std::cos(epsi), tp = std::tan(epsi);
    const Scalar td = std::tan(delta);
    const Scalar r = td / (l_ * cp);  // tan(delta) / (l cos e_psi)
    SpatialState<Scalar> f(a * tp, a * r - kappa);
    if (jx != nullptr) {
      (*jx)(0, 0) = -kappa * tp;
      (*jx)(0, 1) = a / (cp * cp);
      (*jx)(1, 0) = -kappa * r;
      (*jx)(1, 1) = a * r * tp;  // d/de_psi of 1/cos = tan/cos
    }
    if (ju != nullptr) {
      (*ju)(0) = Scalar(0);
      (*ju)(1) = a * (Scalar(1) + td * td) / (l_ * cp);
    }
    return f;
  }

  /// Time along the path per unit arc length, dt/ds = (1 - kappa e_y) / (v cos e_psi)
  /// (docs/formulation.md §6; thesis Eq. (7) with (5c)).
  Scalar time_per_distance(const SpatialState<Scalar>& x, Scalar v, Scalar kappa) const {
    return (Scalar(1) - kappa * x(0)) / (v * std::cos(x(1)));
  }

  /// Time-domain Frenet dynamics for the state (s, e_y, e_psi) at speed v [m/s]:
  ///   ds/dt = v cos(e_psi) / (1 - kappa e_y),  de_y/dt = v sin(e_psi),
  ///   de_psi/dt = v tan(delta) / l - kappa ds/dt.
  /// See docs/formulation.md §5; thesis Eq. (5a)-(5c) with 1/rho_s = kappa.
  Eigen::Matrix<Scalar, 3, 1> time_derivative(const Eigen::Matrix<Scalar, 3, 1>& state,
                                              Scalar delta, Scalar v, Scalar kappa) const {
    const Scalar sdot = v * std::cos(state(2)) / (Scalar(1) - kappa * state(1));
    Eigen::Matrix<Scalar, 3, 1> d;
    d << sdot, v * std::sin(state(2)), v * std::tan(delta) / l_ - kappa * sdot;
    return d;
  }

  /// The Frenet state (s, e_y, e_psi) after `duration` [s] at speed v [m/s] with the steering
  /// delta held, by `substeps` classical RK4 steps of time_derivative(); `curvature(s)` gives the
  /// path's kappa at arc length s. The delay predictor of docs/formulation.md §15, step 3: the
  /// commands still queued in the actuator act in time, before the spatial horizon starts.
  /// Allocation-free. @pre substeps >= 1.
  template <typename CurvatureAt>
  Eigen::Matrix<Scalar, 3, 1> integrate_time(Eigen::Matrix<Scalar, 3, 1> state, Scalar delta,
                                             Scalar v, Scalar duration,
                                             const CurvatureAt& curvature, int substeps = 4) const {
    using V3 = Eigen::Matrix<Scalar, 3, 1>;
    auto f = [&](const V3& y) { return time_derivative(y, delta, v, curvature(y(0))); };
    const Scalar h = duration / Scalar(substeps);
    for (int i = 0; i < substeps; ++i) {
      const V3 k1 = f(state);
      const V3 k2 = f(state + h / 2 * k1);
      const V3 k3 = f(state + h / 2 * k2);
      const V3 k4 = f(state + h * k3);
      state += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return state;
  }

 private:
  Scalar l_;
};

}  // namespace pathmpc
