// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file step_result.hpp
/// The outcome of one controller step: how the command was obtained (ControllerStatus), what the
/// longitudinal plan does (MotionStatus) and everything step() reports (StepResult).

#include <pathmpc/common.hpp>
#include <pathmpc/disturbance.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/qp/result.hpp>
#include <pathmpc/single_track_model.hpp>

namespace pathmpc {
/// How step() obtained its command. Values > 0 are solutions of this step's QP.
enum class ControllerStatus : int {
  optimal = 1,     ///< the QP was solved; no soft constraint was relaxed
  relaxed = 2,     ///< solved (optimal), but a slack exceeds relaxed_threshold: a soft
                   ///< limit (corridor or steering) was relaxed
  suboptimal = 3,  ///< iteration/time limit or cycling, but the last iterate's primal residual is
                   ///< <= relaxed_threshold: it is used
  fallback_shifted = -1,   ///< QP failed: the previous plan, shifted by one step, is applied
  fallback_hold = -2,      ///< QP failed and no plan is left (none yet, or used up after N - 1
                           ///< shifts): steering moved toward stage 0's steering reference
                           ///< (atan(l kappa), or 0 without steer_reference_from_curvature)
                           ///< within the rate limit; also when a command was not finite
  invalid_input = -3,      ///< NaN/Inf pose or speed, speed below min_speed, or a start state
                           ///< (after delay compensation) that is not finite or has
                           ///< |e_psi| >= pi/2: steering held
  projection_failed = -4,  ///< the pose is too far from the path: steering held
  /// Longitudinal control only: no plan stops before an obstacle or a closed road ahead, nor
  /// passes it with the body clear, within the limits (the stop point is nearer than the
  /// braking distance at max_decel). The acceleration command is -max_decel until standstill;
  /// the steering is this step's plan, whose swerve keeps the predicted overlap least, where
  /// braking in lane would still hit fast, else the plan that brakes in lane. Positive, so
  /// usable(): the command must be applied (docs/conventions.md, "Emergency braking").
  emergency_braking = 4,
};

/// The enumerator's name, e.g. "fallback_shifted".
constexpr const char* to_string(ControllerStatus s) {
  switch (s) {
    case ControllerStatus::optimal:
      return "optimal";
    case ControllerStatus::relaxed:
      return "relaxed";
    case ControllerStatus::suboptimal:
      return "suboptimal";
    case ControllerStatus::fallback_shifted:
      return "fallback_shifted";
    case ControllerStatus::fallback_hold:
      return "fallback_hold";
    case ControllerStatus::invalid_input:
      return "invalid_input";
    case ControllerStatus::projection_failed:
      return "projection_failed";
    case ControllerStatus::emergency_braking:
      return "emergency_braking";
  }
  return "unknown";
}

/// What the longitudinal plan does (docs/formulation.md §17, "Safe stop").
enum class MotionStatus : int {
  constant_speed = 0,  ///< longitudinal control is off
  driving = 1,         ///< no stop in the horizon
  /// the corridor ahead is closed, or the plan would meet an obstacle it cannot pass: the plan
  /// brakes to a stop before it; also while ControllerStatus::emergency_braking brakes at
  /// max_decel, until standstill
  stopping = 2,
  stopped = 3,  ///< at standstill (<= standstill_speed) before a closed corridor
};

/// The enumerator's name, e.g. "stopping".
constexpr const char* to_string(MotionStatus s) {
  switch (s) {
    case MotionStatus::constant_speed:
      return "constant_speed";
    case MotionStatus::driving:
      return "driving";
    case MotionStatus::stopping:
      return "stopping";
    case MotionStatus::stopped:
      return "stopped";
  }
  return "unknown";
}

/// True when the command came from this step's optimisation.
constexpr bool usable(ControllerStatus s) { return static_cast<int>(s) > 0; }

/// Output of one step(); sized at construction and overwritten by every step. When no plan is
/// applied (fallback_hold, invalid_input, projection_failed) the prediction (predicted_s,
/// predicted_frenet, predicted_world, corridor_lower/upper, stage_violation) keeps the values of
/// the last step that applied one (zeros at first).
template <typename Scalar>
struct StepResult {
  Scalar steering{0};            ///< command u_0 [rad], within +/- max_steer
  Scalar steering_increment{0};  ///< u_0 - u_prev [rad], within +/- max_steer_increment
  /// a_0 [m/s^2], within [-max_decel, max_accel]: the acceleration command (longitudinal
  /// control; 0 without it). Without a usable plan (fallback_hold and the statuses < -2) it
  /// brakes at max_decel.
  Scalar acceleration{0};
  ControllerStatus status{ControllerStatus::fallback_hold};  ///< how the command was obtained
  MotionStatus motion{MotionStatus::constant_speed};         ///< what the longitudinal plan does
  /// Status of this step's QP solve; invalid_input when no QP was solved
  QpStatus qp_status{QpStatus::invalid_input};
  int qp_iterations{0};     ///< working-set changes of this step's solve; 0 when none was solved
  Scalar max_slack{0};      ///< largest slack of the solution [m or rad]
  Index relaxed_stages{0};  ///< stages whose stage_violation exceeds relaxed_threshold
  Index first_relaxed_stage{-1};  ///< index k of the first of them, -1 when there is none
  Index closed_stages{0};  ///< stages whose corridor is narrower than the body (ub - lb < width)
  /// Status of the projection of the measured pose; invalid_input also when the pose or the
  /// speed was rejected before projecting
  ProjectionStatus projection_status{ProjectionStatus::invalid_input};
  FrenetState<Scalar> frenet{};           ///< the measured pose in path coordinates
  FrenetState<Scalar> predicted_start{};  ///< after delay compensation: where the plan starts
  /// [m] the stages' spacing: v Ts, or with longitudinal control the fixed stage_length()
  Scalar ds{0};
  VectorX<Scalar> predicted_s;                                ///< N: s_0 + (k+1) ds
  Eigen::Matrix<Scalar, 3, Eigen::Dynamic> predicted_frenet;  ///< 3 x N: (e_y, e_psi, u_k)
  /// N [rad]: the predicted wheel angle at s_0 + (k+1) ds; the command u_k when the vehicle
  /// declares no actuator lag
  VectorX<Scalar> predicted_wheel_angle;
  /// N [m/s]: the planned speed at s_0 + (k+1) ds (the measured speed without longitudinal
  /// control; with emergency_braking the speed of braking at max_decel, through the
  /// acceleration's lag when VehicleParameters::accel_time_constant declares one)
  VectorX<Scalar> predicted_speed;
  /// N [m/s]: the speed profile that bounds it (cruise speed, the path's speed limits, the
  /// lateral-acceleration limit on the path, braking to a stop before a closed corridor); +inf
  /// without longitudinal control
  VectorX<Scalar> speed_limit;
  /// [rad] the wheel angle at the measurement: the one given to step(), else the controller's
  /// estimate from its commands (the command itself without a lag)
  Scalar wheel_angle{0};
  /// [m/s^2] the actual acceleration at the measurement, as the controller estimates it from
  /// its commands through VehicleParameters::accel_time_constant (AccelerationEstimator); the
  /// last command without a lag; 0 without longitudinal control
  Scalar actual_acceleration{0};
  /// The lateral motion at the measurement: the one given to step(), else the controller's
  /// estimate (the dynamic model: the previous step's prediction one sample on; the kinematic
  /// model: v_y = 0 and r = v tan(wheel_angle) / l); docs/formulation.md §18, "Measurements"
  LateralMotion<Scalar> lateral_motion{};
  /// The disturbances this step predicted with (docs/formulation.md §20): the estimate after
  /// this measurement's update, within DisturbanceSettings' bounds; zero with the estimator off
  Disturbance<Scalar> disturbance{};
  /// What the estimator did at this step: off, updated, frozen, rejected, or clamped (an
  /// estimate beyond its bound was clamped to it)
  DisturbanceStatus disturbance_status{DisturbanceStatus::off};
  /// N [m/s]: the predicted lateral velocity of the rear-axle centre at s_0 + (k+1) ds (0 with
  /// the kinematic model)
  VectorX<Scalar> predicted_lateral_velocity;
  /// N [rad/s]: the predicted yaw rate at s_0 + (k+1) ds (the kinematic model: v tan(delta) / l
  /// at the planned speed and wheel angle)
  VectorX<Scalar> predicted_yaw_rate;
  Eigen::Matrix<Scalar, 3, Eigen::Dynamic> predicted_world;  ///< 3 x N: (x, y, yaw)
  /// N: lb_k [m], the largest lower bound of the body's right side at stage k (the body then
  /// covers about predicted_s(k) - rear_overhang .. predicted_s(k) + length - rear_overhang)
  VectorX<Scalar> corridor_lower;
  VectorX<Scalar> corridor_upper;  ///< N: ub_k [m], the smallest upper bound of its left side
  /// 2P x N [m]: the bound of each body point (body_side_points() order: the right side's lower
  /// bounds, then the left side's upper bounds) at each stage
  MatrixX<Scalar> body_bound;
  VectorX<Scalar> stage_violation;      ///< N: violation of the hard limits [m or rad], >= 0
  double time_project_linearise_us{0};  ///< projection, delay compensation, linearisation
  double time_condense_us{0};           ///< corridor and condensing
  double time_solve_us{0};              ///< QP solve
  double time_total_us{0};              ///< the whole step()
};

}  // namespace pathmpc
