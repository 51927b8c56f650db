// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file bicycle.hpp
/// The kinematic bicycle in the global frame (docs/formulation.md §2; thesis Eq. (4a)-(4c)), with
/// an RK4 step.

#include <pathmpc/common.hpp>
#include <pathmpc/detail/validate.hpp>
#include <pathmpc/limits.hpp>
#include <pathmpc/settings_table.hpp>

#include <stdexcept>
#include <string>

namespace pathmpc {

/// Geometry and actuator limits of the vehicle. Defaults: the thesis's 1:10 R/C car. Each field's
/// unit, accepted range and meaning: settings_table().
template <typename Scalar>
struct VehicleParameters {
  Scalar wheelbase{Scalar(0.32)};  ///< l [m], rear axle to front axle
  /// [m] the body rectangle's width; the corridor bounds points along both of its sides
  /// (docs/formulation.md §12, "Body constraints")
  Scalar width{Scalar(0.20)};
  /// [m] overall length: the body rectangle's length (its body points, the stop point's front, the
  /// metrics' clearance and road margin)
  Scalar length{Scalar(0.45)};
  Scalar rear_overhang{Scalar(0.065)};  ///< [m] rear bumper behind the rear axle
  Scalar max_steer{Scalar(30) * pi<Scalar>() / Scalar(180)};       ///< [rad] steering limit
  Scalar max_steer_rate{Scalar(60) * pi<Scalar>() / Scalar(180)};  ///< [rad/s] actuator rate
  /// tau [s] of the steering actuator's first-order lag, d delta/dt = (u - delta) / tau;
  /// 0: the wheels follow the command at once (the thesis's model). With tau > 0 the controller
  /// predicts the wheel angle as a state (docs/formulation.md §9, "Steering actuator").
  Scalar steer_time_constant{Scalar(0)};
  // Longitudinal limits (used with longitudinal control, docs/formulation.md §17).
  Scalar max_accel{Scalar(2)};  ///< a_max [m/s^2]
  Scalar max_decel{Scalar(4)};  ///< a_brake [m/s^2]: the acceleration is >= -a_brake
  /// tau_a [s] of the acceleration actuator's first-order lag, d alpha/dt = (a - alpha) / tau_a
  /// from the commanded acceleration a to the actual one alpha; 0: the acceleration follows the
  /// command at once. With tau_a > 0 and longitudinal control the controller predicts alpha as a
  /// state (docs/formulation.md §17, "Acceleration actuator"); the simulated plant lags by it.
  Scalar accel_time_constant{Scalar(0)};
  /// a_lat,max [m/s^2]: |v^2 tan(delta) / l| stays below it (soft); +inf: no limit
  Scalar max_lat_accel{infinity<Scalar>()};
  // The single-track model's mass, inertia and tyres (ModelKind::dynamic, docs/formulation.md
  // §18; the simulator's single-track plant). Defaults: F1TENTH's 1:10 car (its gym's mass,
  // inertia, friction and normalised cornering stiffnesses, its lr / l ratio on this wheelbase).
  Scalar mass{Scalar(3.74)};                ///< m [kg]
  Scalar yaw_inertia{Scalar(0.04712)};      ///< I_z [kg m^2] about the centre of gravity
  Scalar cg_to_rear_axle{Scalar(0.16615)};  ///< l_r [m], rear axle to the centre of gravity
  Scalar cg_height{Scalar(0.074)};          ///< h [m] of the centre of gravity (load transfer)
  /// C_f [N/rad]: front axle's lateral force per slip angle at the static load (tuning.md,
  /// "Tyres": mu C_S F_z from a normalised stiffness C_S)
  Scalar cornering_stiffness_front{Scalar(94.27)};
  Scalar cornering_stiffness_rear{Scalar(100.95)};  ///< C_r [N/rad], as C_f
  Scalar friction{Scalar(1.0489)};  ///< mu: the tyres' friction coefficient (grip mu F_z)

  /// The table of these fields: name, unit, rule, meaning (settings_table.hpp).
  static auto settings_table() {
    using V = VehicleParameters;
    return make_settings_table(
        "VehicleParameters",
        setting("wheelbase", &V::wheelbase, Unit::metre, Rule::positive(),
                "l, rear axle to front axle (the controller's model)"),
        setting("width", &V::width, Unit::metre, Rule::positive(),
                "the body rectangle's width: the corridor bounds points along both of its sides"),
        setting("length", &V::length, Unit::metre, Rule::positive(),
                "the body rectangle's overall length: its body points, the front at a stop point, "
                "the metrics' clearance and road margin"),
        setting("rear_overhang", &V::rear_overhang, Unit::metre, Rule::non_negative(),
                "the rear bumper behind the rear axle; < length"),
        setting("max_steer", &V::max_steer, Unit::radian,
                Rule().above(0).below(pi<double>() / 2, "pi/2"), "the steering limit"),
        setting("max_steer_rate", &V::max_steer_rate, Unit::radian_per_second, Rule::positive(),
                "the steering actuator's rate limit"),
        setting("steer_time_constant", &V::steer_time_constant, Unit::second,
                Rule::non_negative().note("0: none"),
                "tau, the steering actuator's first-order lag (the wheel angle becomes a state)"),
        setting("max_accel", &V::max_accel, Unit::metre_per_second2, Rule::positive(),
                "a_max, the acceleration limit (longitudinal control)"),
        setting("max_decel", &V::max_decel, Unit::metre_per_second2, Rule::positive(),
                "a_brake, the braking limit: the acceleration is >= -max_decel"),
        setting("accel_time_constant", &V::accel_time_constant, Unit::second,
                Rule::non_negative()
                    .at_most(limits::max_accel_time_constant)
                    .from("limits::max_accel_time_constant")
                    .note("0: none"),
                "tau_a, the acceleration actuator's first-order lag (longitudinal control: the "
                "actual acceleration becomes a state)"),
        setting("max_lat_accel", &V::max_lat_accel, Unit::metre_per_second2,
                Rule().above(0).note("inf: none"),
                "a_lat,max, the soft limit on |v² tan(delta) / l| (longitudinal control)"),
        setting("mass", &V::mass, Unit::kilogram, Rule::positive(),
                "m, the mass (dynamic model, single-track plant)"),
        setting("yaw_inertia", &V::yaw_inertia, Unit::kilogram_metre2, Rule::positive(),
                "I_z, the yaw moment of inertia about the centre of gravity"),
        setting("cg_to_rear_axle", &V::cg_to_rear_axle, Unit::metre, Rule::positive(),
                "l_r, the rear axle to the centre of gravity; < wheelbase"),
        setting("cg_height", &V::cg_height, Unit::metre, Rule::non_negative(),
                "h, the centre of gravity's height (the plant's load transfer)"),
        setting("cornering_stiffness_front", &V::cornering_stiffness_front, Unit::newton_per_radian,
                Rule::positive(),
                "C_f, the front axle's lateral force per slip angle at the static load"),
        setting("cornering_stiffness_rear", &V::cornering_stiffness_rear, Unit::newton_per_radian,
                Rule::positive(),
                "C_r, the rear axle's lateral force per slip angle at the static load"),
        setting("friction", &V::friction, Unit::none, Rule::positive(),
                "mu, the tyres' friction coefficient: an axle's grip is mu times its load"));
  }

  /// Throws std::invalid_argument (SettingError) naming the first field that is out of range.
  void validate() const {
    validate_fields(*this, settings_table());
    detail::require(rear_overhang < length, "VehicleParameters", "rear_overhang",
                    double(rear_overhang),
                    ("< length (" + detail::format_number(double(length)) + ")").c_str());
    detail::require(cg_to_rear_axle < wheelbase, "VehicleParameters", "cg_to_rear_axle",
                    double(cg_to_rear_axle),
                    ("< wheelbase (" + detail::format_number(double(wheelbase)) + ")").c_str());
  }

  /// l_f [m]: the centre of gravity to the front axle, wheelbase - cg_to_rear_axle.
  Scalar cg_to_front_axle() const { return wheelbase - cg_to_rear_axle; }
};

/// The steering actuator over h [s] with the command held: the wheel angle `wheel` [rad] moves
/// towards `command` through the first-order lag of time constant tau [s] (exactly, by its
/// exponential), by at most max_rate h; with tau = 0 it jumps to the command within that rate
/// limit. Returns the new wheel angle. The simulated plant and the controller's own actuator
/// estimate both use it (docs/formulation.md §9, "Steering actuator"; §15, "Predict through the
/// delay").
template <typename Scalar>
Scalar steer_actuator_step(Scalar wheel, Scalar command, Scalar tau, Scalar max_rate, Scalar h) {
  const Scalar limit = max_rate * h;
  const Scalar target =
      tau > Scalar(0) ? command + (wheel - command) * std::exp(-h / tau) : command;
  return wheel + std::min(limit, std::max(-limit, target - wheel));
}

/// The acceleration actuator over h [s] with the command held: the actual acceleration `accel`
/// [m/s^2] moves towards `command` through the first-order lag of time constant tau_a [s]
/// (exactly, by its exponential); with tau_a = 0 it is the command at once. Returns the new
/// acceleration. The simulated plant and the controller's own estimate both use it
/// (docs/formulation.md §17, "Acceleration actuator").
template <typename Scalar>
Scalar accel_actuator_step(Scalar accel, Scalar command, Scalar tau_a, Scalar h) {
  return tau_a > Scalar(0) ? command + (accel - command) * std::exp(-h / tau_a) : command;
}

/// The speed change [m/s] over h [s] while the actual acceleration goes from `accel` towards
/// `command` through accel_actuator_step()'s lag: the integral of alpha(t) = command + (accel -
/// command) e^{-t / tau_a}, command h + (accel - command) tau_a (1 - e^{-h / tau_a}).
template <typename Scalar>
Scalar accel_actuator_speed_change(Scalar accel, Scalar command, Scalar tau_a, Scalar h) {
  if (!(tau_a > Scalar(0))) return command * h;
  return command * h - (accel - command) * tau_a * std::expm1(-h / tau_a);
}

/// State of the global-frame model: (X [m], Y [m], psi [rad]) of the rear-axle centre.
template <typename Scalar>
using BicycleState = Eigen::Matrix<Scalar, 3, 1>;

/// Kinematic bicycle referenced at the rear axle (zero slip at both wheels):
///   dX/dt = v cos psi,  dY/dt = v sin psi,  dpsi/dt = v tan(delta) / l
/// (docs/formulation.md §2; thesis Eq. (4a)-(4c)).
template <typename Scalar>
class KinematicBicycle {
 public:
  /// @throws std::invalid_argument when the parameters are out of range.
  explicit KinematicBicycle(const VehicleParameters<Scalar>& params = {}) : params_(params) {
    params_.validate();
  }

  /// The vehicle parameters (validated at construction).
  const VehicleParameters<Scalar>& parameters() const { return params_; }

  /// Time derivative of the state for steering delta [rad] and speed v [m/s].
  BicycleState<Scalar> derivative(const BicycleState<Scalar>& x, Scalar delta, Scalar v) const {
    BicycleState<Scalar> dx;
    dx << v * std::cos(x(2)), v * std::sin(x(2)), v * std::tan(delta) / params_.wheelbase;
    return dx;
  }

  /// One classical Runge–Kutta step of length dt [s] with delta and v held constant.
  BicycleState<Scalar> rk4_step(const BicycleState<Scalar>& x, Scalar delta, Scalar v,
                                Scalar dt) const {
    const BicycleState<Scalar> k1 = derivative(x, delta, v);
    const BicycleState<Scalar> k2 = derivative(x + Scalar(0.5) * dt * k1, delta, v);
    const BicycleState<Scalar> k3 = derivative(x + Scalar(0.5) * dt * k2, delta, v);
    const BicycleState<Scalar> k4 = derivative(x + dt * k3, delta, v);
    return x + dt / Scalar(6) * (k1 + Scalar(2) * k2 + Scalar(2) * k3 + k4);
  }

  /// The same step on a Pose2 (heading wrapped to (-pi, pi]).
  Pose2<Scalar> rk4_step(const Pose2<Scalar>& p, Scalar delta, Scalar v, Scalar dt) const {
    const BicycleState<Scalar> x = rk4_step(BicycleState<Scalar>(p.x, p.y, p.yaw), delta, v, dt);
    return Pose2<Scalar>{x(0), x(1), wrap_angle(x(2))};
  }

 private:
  VehicleParameters<Scalar> params_;
};

}  // namespace pathmpc
