// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file measurement.hpp
/// What the controller's step() measures (docs/conventions.md, "Measurements"): the rear-axle
/// pose and speed, and where the vehicle has the sensors, the wheel angle and the lateral motion
/// (the dynamic model's states, docs/formulation.md §18, "Measurements").

#include <pathmpc/common.hpp>
#include <pathmpc/single_track_model.hpp>

#include <optional>

namespace pathmpc {

/// One measurement for MpcController::step(). An absent optional is not measured: the controller
/// estimates it (the wheel angle from the commands, the lateral motion from its last prediction).
/// A given value that is not finite makes the step invalid_input.
template <typename Scalar>
struct Measurement {
  Pose2<Scalar> pose{};                 ///< the rear-axle centre's pose [m, m, rad]
  Scalar speed{0};                      ///< v [m/s], the rear axle's longitudinal speed (>= 0)
  std::optional<Scalar> wheel_angle{};  ///< [rad] the front wheels' angle (clamped to max_steer)
  /// [m/s] the rear-axle centre's lateral velocity in the body frame, positive to the left
  /// (from a measurement at the centre of gravity: motion_at_rear_axle())
  std::optional<Scalar> lateral_velocity{};
  std::optional<Scalar> yaw_rate{};  ///< r [rad/s], counter-clockwise
};

/// The rear-axle centre's lateral motion from the lateral velocity v_y,cg [m/s] measured at the
/// centre of gravity and the yaw rate r [rad/s] (a rigid body: v_y = v_y,cg - l_r r, with l_r =
/// cg_to_rear_axle [m]; the longitudinal velocity is the same at both points). From a body slip
/// angle beta at the centre of gravity and its speed v (CommonRoad's and F1TENTH's state),
/// v_y,cg = v sin(beta) and the rear axle's speed is v cos(beta).
template <typename Scalar>
LateralMotion<Scalar> motion_at_rear_axle(Scalar cg_lateral_velocity, Scalar yaw_rate,
                                          Scalar cg_to_rear_axle) {
  return LateralMotion<Scalar>{cg_lateral_velocity - cg_to_rear_axle * yaw_rate, yaw_rate};
}

}  // namespace pathmpc
