// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file spatial_model.hpp
/// The kinematic bicycle in road-aligned (Frenet) coordinates: the time-domain form
/// (docs/formulation.md §5; thesis Eq. (5a)-(5c)) and the spatial form with arc length s as the
/// independent variable (docs/formulation.md §6; thesis Eq. (6)-(8b), generalised to a curvature
/// kappa(s) = 1/rho_s), with analytic Jacobians (docs/formulation.md §6), and the steering
/// actuator's first-order lag as a third state when the vehicle declares one (§9, "Steering
/// actuator").

#include <pathmpc/bicycle.hpp>

namespace pathmpc {

/// Spatial state x = (e_y [m], e_psi [rad]); the input is the front steering angle delta [rad].
template <typename Scalar>
using SpatialState = Vector2<Scalar>;

/// The most states and inputs a spatial model has: (e_y, e_psi, wheel angle, E = v^2/2) and the
/// steering command and the acceleration (the energy state and the acceleration are appended by
/// append_energy_state(), discretise.hpp). The model-sized vectors and matrices below keep their
/// storage inline up to these sizes, so sizing them at run time allocates nothing.
inline constexpr int kMaxModelStates = 4;
inline constexpr int kMaxModelInputs = 2;  ///< see kMaxModelStates

/// A state of the model that SpatialBicycle::num_states() sizes (2 or 3 entries).
template <typename Scalar>
using ModelVector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxModelStates, 1>;
/// An input of the model (SpatialBicycle::num_inputs() entries).
template <typename Scalar>
using InputVector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxModelInputs, 1>;
/// A state-by-state matrix of the model (A, df/dx).
template <typename Scalar>
using ModelMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                  kMaxModelStates, kMaxModelStates>;
/// A state-by-input matrix of the model (B, df/du).
template <typename Scalar>
using ModelInputMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                       kMaxModelStates, kMaxModelInputs>;

/// The kinematic bicycle in Frenet coordinates. All functions are allocation-free and assume
/// 1 - kappa e_y > 0 (inside the path's radius of curvature) and |e_psi| < pi/2.
///
/// Without an actuator lag (tau = 0) the state is (e_y, e_psi) and the input the wheel angle,
/// which follows the command at once (thesis Eq. (8a)-(8b)). With tau > 0 the wheel angle delta
/// is a third state driven by the command u through d delta/dt = (u - delta) / tau, which in the
/// spatial domain is d delta/ds = (u - delta) dt/ds (docs/formulation.md §9, "Steering
/// actuator"); model() gives that form.
template <typename Scalar>
class SpatialBicycle {
 public:
  /// The model of a vehicle with wheelbase l = `wheelbase` [m] and steering time constant
  /// tau = `steer_time_constant` [s] (0: no lag).
  /// @throws std::invalid_argument when wheelbase is not finite and > 0, or tau not finite and
  ///   >= 0.
  explicit SpatialBicycle(Scalar wheelbase, Scalar steer_time_constant = Scalar(0))
      : l_(wheelbase), tau_(steer_time_constant) {
    if (!(std::isfinite(wheelbase) && wheelbase > 0))
      throw std::invalid_argument("SpatialBicycle: wheelbase must be finite and > 0, got " +
                                  std::to_string(static_cast<double>(wheelbase)));
    if (!(std::isfinite(steer_time_constant) && steer_time_constant >= 0))
      throw std::invalid_argument(
          "SpatialBicycle: steer_time_constant must be finite and >= 0, got " +
          std::to_string(static_cast<double>(steer_time_constant)));
  }
  /// The model with p.wheelbase and p.steer_time_constant; the other fields of p are neither
  /// used nor validated.
  /// @throws std::invalid_argument as the constructor above.
  explicit SpatialBicycle(const VehicleParameters<Scalar>& p)
      : SpatialBicycle(p.wheelbase, p.steer_time_constant) {}

  /// Wheelbase l [m].
  Scalar wheelbase() const { return l_; }
  /// tau [s] of the steering actuator's lag; 0 when the wheels follow the command at once.
  Scalar steer_time_constant() const { return tau_; }
  /// True when the wheel angle is a state (tau > 0).
  bool models_actuator() const { return tau_ > Scalar(0); }
  /// nx: 2 (e_y, e_psi), or 3 with the wheel angle delta as the last state.
  Index num_states() const { return models_actuator() ? 3 : 2; }
  /// nu: 1, the steering command u [rad].
  static constexpr Index num_inputs() { return 1; }

  /// Writes the model's state at offset e_y [m] and heading error e_psi [rad] with the wheels at
  /// `wheel` [rad] (a state only with the lag) into the first num_states() entries of x: where
  /// the plan starts. Entry by entry: GCC 12 with AVX-512 warns (-Warray-bounds, a false
  /// positive) on a vectorised copy from a small fixed-capacity vector.
  template <typename Vector>
  void write_state(Scalar e_y, Scalar e_psi, Scalar wheel, Vector&& x) const {
    x(0) = e_y;
    x(1) = e_psi;
    if (models_actuator()) x(2) = wheel;
  }

  /// The Frenet state (s, e_y, e_psi) after one queued `command` [rad] acted for `duration` [s]
  /// at speed v [m/s] (the delay predictor of docs/formulation.md §15, "Predict through the
  /// delay"): held at the wheels without the lag; with it through the actuator (rate limit
  /// max_rate [rad/s]), `wheel` [rad] receiving the angle at the end. Allocation-free.
  template <typename CurvatureAt>
  Eigen::Matrix<Scalar, 3, 1> act_for(const Eigen::Matrix<Scalar, 3, 1>& state, Scalar& wheel,
                                      Scalar command, Scalar max_rate, Scalar v, Scalar duration,
                                      const CurvatureAt& curvature) const {
    if (models_actuator())
      return integrate_time(state, wheel, command, max_rate, v, duration, curvature);
    return integrate_time(state, command, v, duration, curvature);
  }

  /// The path's steady state at curvature kappa, x = (0, 0[, atan(l kappa)]), and its input
  /// u = atan(l kappa): the fixed linearisation point (docs/formulation.md §7).
  void steady_state(Scalar kappa, ModelVector<Scalar>& x, InputVector<Scalar>& u) const {
    const Scalar delta = steady_state_steering(kappa);
    x.setZero(num_states());
    if (models_actuator()) x(2) = delta;
    u.setConstant(num_inputs(), delta);
  }

  /// The spatial dynamics dx/ds = f(x, u; kappa, v) of the model's state (num_states()
  /// entries) at speed v [m/s]; when jx / ju are non-null they receive df/dx (nx x nx) and df/du
  /// (nx x 1). Without the lag this is derivative() below with delta = u (v unused); with it
  ///   delta' = g (u - delta),  g = (1 - kappa e_y) / (tau v cos e_psi)
  /// and e_psi' takes delta from the state (docs/formulation.md §9, "Steering actuator").
  ModelVector<Scalar> model(const ModelVector<Scalar>& x, const InputVector<Scalar>& u,
                            Scalar kappa, Scalar v, ModelMatrix<Scalar>* jx = nullptr,
                            ModelInputMatrix<Scalar>* ju = nullptr) const {
    const Index nx = num_states();
    eigen_assert(x.size() == nx && u.size() == num_inputs());
    if (jx != nullptr) jx->setZero(nx, nx);
    if (ju != nullptr) ju->setZero(nx, num_inputs());
    Matrix2<Scalar> j2;
    Vector2<Scalar> u2;
    const Scalar delta = models_actuator() ? x(2) : u(0);
    const SpatialState<Scalar> f2 = derivative(x.template head<2>(), delta, kappa,
                                               jx ? &j2 : nullptr, (jx || ju) ? &u2 : nullptr);
    ModelVector<Scalar> f(nx);
    f.template head<2>() = f2;
    if (jx != nullptr) jx->template topLeftCorner<2, 2>() = j2;
    if (!models_actuator()) {
      if (ju != nullptr) ju->template topRows<2>() = u2;
      return f;
    }
    if (jx != nullptr) jx->template block<2, 1>(0, 2) = u2;
    const Scalar a = Scalar(1) - kappa * x(0), cp = std::cos(x(1));
    const Scalar g = a / (tau_ * v * cp), e = u(0) - x(2);
    f(2) = g * e;
    if (jx != nullptr) {
      (*jx)(2, 0) = -kappa / (tau_ * v * cp) * e;
      (*jx)(2, 1) = g * std::tan(x(1)) * e;
      (*jx)(2, 2) = -g;
    }
    if (ju != nullptr) (*ju)(2, 0) = g;
    return f;
  }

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
  /// path's kappa at arc length s. The delay predictor of docs/formulation.md §15, "Predict through
  /// the delay": the commands still queued in the actuator act in time, before the spatial horizon
  /// starts. Allocation-free. @pre substeps >= 1.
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

  /// As integrate_time(), with the wheel angle following the command through the actuator: on
  /// each of the `substeps` substeps the wheel moves by steer_actuator_step() (tau and the rate
  /// limit max_rate [rad/s]) and the bicycle is integrated by one RK4 step at the substep's mean
  /// wheel angle, as the simulated plant does. `wheel` [rad] is the angle at the start and
  /// receives the angle at the end. The delay predictor with the lag modelled
  /// (docs/formulation.md §15, "Predict through the delay"). Allocation-free. @pre substeps >= 1.
  template <typename CurvatureAt>
  Eigen::Matrix<Scalar, 3, 1> integrate_time(Eigen::Matrix<Scalar, 3, 1> state, Scalar& wheel,
                                             Scalar command, Scalar max_rate, Scalar v,
                                             Scalar duration, const CurvatureAt& curvature,
                                             int substeps = 4) const {
    const Scalar h = duration / Scalar(substeps);
    for (int i = 0; i < substeps; ++i) {
      const Scalar next = steer_actuator_step(wheel, command, tau_, max_rate, h);
      state = integrate_time(state, Scalar(0.5) * (wheel + next), v, h, curvature, 1);
      wheel = next;
    }
    return state;
  }

 private:
  Scalar l_;
  Scalar tau_{0};
};

}  // namespace pathmpc
