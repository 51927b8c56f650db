// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file controller.hpp
/// The receding-horizon path-tracking and obstacle-avoidance controller (docs/formulation.md §1
/// and §15; thesis §V: the problem of Eq. (10a)-(10e) solved at every sample, its first increment
/// applied as u_0 = u_prev + du_0, Eq. (11)).
///
/// Call step() at every sample (e.g. 20 Hz) with the measured rear-axle pose and speed (and, if
/// measured, the wheel angle). It runs the stages of docs/formulation.md §15, in this order, each
/// a function of its own: project, estimate the wheel angle, predict through the delay,
/// linearise, corridor and body rows, speed profile and lateral-acceleration rows, condense, warm
/// start, solve, classify, apply. It returns a steering command that is always finite and within
/// the steering and rate limits, with a status that says how it was obtained. step() never throws
/// and never allocates after construction.
///
/// The controller owns the stages' order and state between steps; the parts own their rooms:
/// WheelAngleEstimator (wheel_estimator.hpp), AccelerationEstimator (accel_estimator.hpp),
/// DisturbanceEstimator (disturbance_estimator.hpp),
/// SpatialBicycle (the model, spatial_model.hpp),
/// CorridorPlanner (the sides, obstacles.hpp), BodyCorridor (the body rows, body_corridor.hpp),
/// LongitudinalPlanner (stops and the speed profile, longitudinal_planner.hpp), Plan (plan.hpp),
/// Condenser (condense.hpp) and ActiveSetSolver (qp/active_set.hpp).

#include <pathmpc/accel_estimator.hpp>
#include <pathmpc/body_corridor.hpp>
#include <pathmpc/condense.hpp>
#include <pathmpc/controller_settings.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/disturbance_estimator.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/lateral_motion_estimator.hpp>
#include <pathmpc/longitudinal_planner.hpp>
#include <pathmpc/measurement.hpp>
#include <pathmpc/obstacles.hpp>
#include <pathmpc/path.hpp>
#include <pathmpc/plan.hpp>
#include <pathmpc/qp/active_set.hpp>
#include <pathmpc/step_result.hpp>
#include <pathmpc/wheel_estimator.hpp>

#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace pathmpc {

/// Receding-horizon MPC for path tracking and obstacle avoidance. Not copyable (it holds
/// references into its own path).
template <typename Scalar>
class MpcController {
 public:
  /// Copies the path and sizes everything for settings.horizon.
  /// @throws std::invalid_argument for bad parameters or settings (their validate()) or an empty
  ///   path.
  MpcController(const VehicleParameters<Scalar>& vehicle, const ReferencePath<Scalar>& path,
                const ControllerSettings<Scalar>& settings = {});

  MpcController(const MpcController&) = delete;
  MpcController& operator=(const MpcController&) = delete;

  /// The settings (validated at construction).
  const ControllerSettings<Scalar>& settings() const { return settings_; }
  /// The vehicle parameters of the controller's model (validated at construction).
  const VehicleParameters<Scalar>& vehicle() const { return vehicle_; }
  /// The controller's own copy of the reference path.
  const ReferencePath<Scalar>& path() const { return path_; }
  /// The result of the last step() (the object step() returns).
  const StepResult<Scalar>& result() const { return result_; }
  /// The corridor planner: the obstacles, their intervals and the side choices.
  const CorridorPlanner<Scalar>& corridor() const { return planner_; }
  /// The obstacles' intervals in path coordinates, one per obstacle of the last set_obstacles()
  /// in the same order (what compute_metrics() takes).
  const std::vector<ObstacleInterval<Scalar>>& obstacle_intervals() const {
    return planner_.intervals();
  }
  /// The QP of the last step (for inspection, dumping and benchmarks).
  const QpProblem<Scalar>& last_qp() const { return qp_; }

  /// The disturbance estimate (docs/formulation.md §20): zero while settings().disturbance is
  /// off. reset() and set_path() keep it (it belongs to the vehicle, not the path).
  Disturbance<Scalar> disturbance() const {
    return settings_.disturbance.enabled ? disturbance_.estimate() : Disturbance<Scalar>{};
  }
  /// Sets the disturbance estimate, e.g. one saved from an earlier drive (its uncertainty stays
  /// the filter's). Between steps.
  /// @throws std::invalid_argument when the estimator is off, or a value is not finite or beyond
  ///   its bound (DisturbanceSettings::max_steer_offset, max_lateral_drift).
  void set_disturbance(const Disturbance<Scalar>& d);
  /// The disturbance estimate becomes zero with its initial uncertainty.
  void reset_disturbance() {
    disturbance_.reset();
    model_.set_disturbance(Disturbance<Scalar>{});
  }

  /// Forgets the warm start, the plan, the side choices and the projection's warm start; the
  /// previous steering (rate-limit reference) becomes `steering` [rad], clamped to +/- max_steer,
  /// the delay-compensation queue is filled with it, and the wheels are taken to be at it; the
  /// acceleration command, the queued ones and the actual acceleration become 0.
  /// @throws std::invalid_argument when `steering` is not finite (a failed measurement must not
  ///   become the rate-limit reference: clamped, NaN or Inf would command a full lock).
  void reset(Scalar steering = Scalar(0)) {
    if (!std::isfinite(steering))
      throw std::invalid_argument("MpcController::reset: the steering must be finite, got " +
                                  detail::format_number(double(steering)));
    last_command_ = std::max(-vehicle_.max_steer, std::min(vehicle_.max_steer, steering));
    delay_buffer_.setConstant(last_command_);
    wheel_.reset(last_command_);
    last_accel_ = Scalar(0);
    accel_delay_buffer_.setZero();
    accel_.reset();
    motion_.reset();
    disturbance_.forget_prediction();  // the vehicle may have been moved
    calm_time_ = Scalar(0);
    forget_plan();
  }

  /// Replaces the obstacles (between steps; allocation-free up to settings().max_obstacles).
  /// @throws std::invalid_argument for a bad obstacle.
  void set_obstacles(const std::vector<Obstacle<Scalar>>& obstacles) {
    planner_.set_obstacles(obstacles);
    forget_stops();  // a stop point of the old obstacles is found anew
  }

  /// Pins the side on which obstacle i (index into the last set_obstacles()) is passed, e.g. from
  /// a behaviour planner; PassSide::undecided gives the choice back to the controller.
  /// @throws std::out_of_range when i is not an index into the obstacles.
  void set_obstacle_side(Index i, PassSide side) {
    planner_.set_side(i, side);
    forget_stops();
  }

  /// Replaces the path (between steps; allocates: the path's copy, the projector's per-piece
  /// data and a copy of the obstacle list). Resets the warm starts, the plan and the side choices
  /// and re-maps the obstacles onto the new path; the vehicle's own state (the last command, the
  /// commands in the delay queue, the wheel angle's estimate) carries on.
  /// @throws std::invalid_argument when the path is empty.
  void set_path(const ReferencePath<Scalar>& path) {
    if (path.length() <= Scalar(0))
      throw std::invalid_argument("MpcController::set_path: the path is empty");
    path_ = path;
    projector_.set_path(path_);
    planner_.set_path(path_);          // its own projector must see the new path's pieces too
    disturbance_.forget_prediction();  // predicted on the old path
    forget_plan();
  }

  /// One control step for the measured rear-axle pose [m, m, rad] and speed v [m/s].
  /// Never throws, never allocates; the command is finite and within the limits on every path.
  /// With an actuator lag the wheel angle is estimated from the commands sent (the actuator
  /// model of docs/formulation.md §9 over one sample time per step).
  /// See docs/formulation.md §15 (the stages in order, and the status table of "Classify").
  const StepResult<Scalar>& step(const Pose2<Scalar>& pose, Scalar speed) {
    Measurement<Scalar> m;
    m.pose = pose;
    m.speed = speed;
    return step(m);
  }

  /// As step() above, with the measured wheel angle [rad] (clamped to +/- max_steer), which
  /// replaces the controller's estimate of the actuator state. Without an actuator lag the model
  /// has no such state and the angle is only reported; a non-finite angle is invalid_input.
  const StepResult<Scalar>& step(const Pose2<Scalar>& pose, Scalar speed,
                                 Scalar measured_wheel_angle) {
    Measurement<Scalar> m;
    m.pose = pose;
    m.speed = speed;
    m.wheel_angle = measured_wheel_angle;
    return step(m);
  }

  /// As step() above with everything the vehicle measures: with the dynamic model the lateral
  /// velocity and the yaw rate at the rear-axle centre are its states at the start (the ones not
  /// given are estimated: LateralMotionEstimator); the kinematic model only reports them.
  const StepResult<Scalar>& step(const Measurement<Scalar>& measurement);

 private:
  using Clock = std::chrono::steady_clock;
  using FrenetVector = Eigen::Matrix<Scalar, 3, 1>;  // (s, e_y, e_psi)

  template <typename T>
  static const T& validated(const T& t) {
    t.validate();
    return t;
  }

  // The corridor bounds points along the body's sides (docs/formulation.md §12, "Body
  // constraints"): obstacles grow by the safety margin only, the road edges move in by the road
  // margin, and the side selection needs room for the vehicle's width.
  CorridorInflation<Scalar> corridor_inflation() const {
    return {settings_.safety_margin, settings_.road_margin, vehicle_.width};
  }

  void size_result() {
    const Index n = settings_.horizon;
    result_.predicted_s.setZero(n);
    result_.predicted_frenet.setZero(3, n);
    result_.predicted_wheel_angle.setZero(n);
    result_.predicted_lateral_velocity.setZero(n);
    result_.predicted_yaw_rate.setZero(n);
    result_.predicted_speed.setZero(n);
    result_.speed_limit.setConstant(n, infinity<Scalar>());
    result_.predicted_world.setZero(3, n);
    result_.corridor_lower.setZero(n);
    result_.corridor_upper.setZero(n);
    result_.body_bound.setZero(2 * settings_.body_points_per_side, n);
    result_.stage_violation.setZero(n);
  }

  // What reset() and set_path() forget: the warm starts, the plan and the side choices.
  void forget_plan() {
    plan_.forget();
    solver_.clear_working_set();
    projector_.reset();
    planner_.reset_sides();
    condenser_.invalidate();
    forget_stops();
  }

  // The stop points latched in arc length (docs/formulation.md §17, "Safe stop").
  void forget_stops() {
    if (speed_planner_) speed_planner_->forget_stops();
  }

  static double micros(Clock::duration d) {
    return std::chrono::duration<double, std::micro>(d).count();
  }

  // Linearise about the previous plan (moving, once there is one), else about the path.
  bool about_plan() const {
    return settings_.linearisation == Linearisation::moving && plan_.exists();
  }

  // The stages of step(), in the order of docs/formulation.md §15.
  void begin_step();
  bool estimate_state(const Measurement<Scalar>& m);
  void estimate_disturbance(Scalar speed);
  bool estimating() const { return settings_.disturbance.enabled; }
  // The road wheels' angle for the actuator's angle w: w plus the estimated steering offset
  // (docs/formulation.md §20); w itself with the estimator off, bit for bit.
  Scalar road_wheel(Scalar w) const {
    return estimating() ? w + disturbance_.estimate().steer_offset : w;
  }
  void predict_disturbance(Scalar acting);
  StageMotion<Scalar> stage_motion(Index k) const;
  bool usable_input(const Pose2<Scalar>& pose, Scalar speed) const;
  bool project(const Pose2<Scalar>& pose);
  bool predict_start(const FrenetState<Scalar>& measured, Scalar speed);
  void linearise(Scalar ds);
  void corridor_and_body_rows(Scalar ds);
  void speed_rows(Scalar ds);
  std::uint32_t condense();
  void warm_start();
  const QpResult<Scalar>& solve(Scalar ds, std::uint32_t mask, Clock::time_point t2);
  ControllerStatus classify(const QpResult<Scalar>& qr);
  void predict_plan();
  const StepResult<Scalar>& apply(ControllerStatus status, Clock::time_point t0);
  void fill_prediction();
  void predict_motion();
  // Without a plan the steering holds and, with longitudinal control, the vehicle brakes.
  const StepResult<Scalar>& hold(ControllerStatus status, Clock::time_point t0) {
    return command(Scalar(0), -vehicle_.max_decel, status, t0);
  }
  const StepResult<Scalar>& command(Scalar du, Scalar accel, ControllerStatus status,
                                    Clock::time_point t0);

  // Configuration and the parts (constructed in this order).
  VehicleParameters<Scalar> vehicle_;
  ControllerSettings<Scalar> settings_;
  ReferencePath<Scalar> path_;
  SpatialBicycle<Scalar> model_;
  WheelAngleEstimator<Scalar> wheel_;
  LateralMotionEstimator<Scalar> motion_;
  AccelerationEstimator<Scalar> accel_;  // the actual acceleration (a lagging actuator, §17)
  DisturbanceEstimator<Scalar> disturbance_;
  FrenetProjector<Scalar> projector_;
  CorridorPlanner<Scalar> planner_;
  BodyCorridor<Scalar> body_;
  bool longitudinal_{false};
  bool accel_lag_{false};  // longitudinal control with the acceleration's lag as a state (§17)
  Condenser<Scalar> condenser_;
  ActiveSetSolver<Scalar> solver_;
  Plan<Scalar> plan_;  // the last applied plan
  Index wheel_row_;    // the wheel angle's row in the augmented state (the command without a lag)
  std::optional<LongitudinalPlanner<Scalar>> speed_planner_;  // longitudinal control only

  // This step's problem, overwritten by every step.
  LinearModelSequence<Scalar> sequence_;       // the lateral stage models
  LinearModelSequence<Scalar> full_sequence_;  // with E and the acceleration (longitudinal)
  VectorX<Scalar> kappa_;                      // the stages' curvature
  MatrixX<Scalar> x_bar_, u_bar_;              // moving linearisation point: nx x N, nu x N
  StageData<Scalar> stage_;                    // the stages' rows, bounds and references
  QpProblem<Scalar> qp_;
  Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1> shifted_ws_;  // the warm start's working set
  StepResult<Scalar> result_;

  // The vehicle's state as the controller knows it, carried between steps.
  // The speed where the plan starts: the measured one of this step, with longitudinal control
  // moved through the accelerations still queued (docs/formulation.md §15, stage 3).
  Scalar speed_{0};
  Scalar start_accel_{0};  // the actual acceleration there (the last command without the lag)
  Scalar start_wheel_{0};  // the wheel angle where the plan starts (after the delay)
  LateralMotion<Scalar> start_motion_{};  // the dynamic model's v_y and r there
  Scalar last_command_{0};                // u_prev: the rate limit's reference
  Scalar last_accel_{0};                  // the last acceleration command
  Scalar calm_time_{0};  // [s] since the steering last changed faster than steady_steer_rate
  VectorX<Scalar> delay_buffer_;        // the commands still in the actuator's queue, oldest first
  VectorX<Scalar> accel_delay_buffer_;  // the acceleration commands queued with them
};

// Defined outside the class (not implicitly inline): PATHMPC_EXTERN_TEMPLATES builds compile it
// once, in pathmpc::instances.
template <typename Scalar>
MpcController<Scalar>::MpcController(const VehicleParameters<Scalar>& vehicle,
                                     const ReferencePath<Scalar>& path,
                                     const ControllerSettings<Scalar>& settings)
    : vehicle_(validated(vehicle)),
      settings_(validated(settings)),
      path_(path),
      // The one place the model is chosen: the kinematic spatial bicycle or the dynamic
      // single-track model, with the steering actuator's lag as a state when the vehicle declares
      // one (docs/formulation.md §5, §9, §18).
      model_(vehicle_, settings_.model, settings_.dynamic_blend_speed),
      wheel_(vehicle_, settings_.sample_time, model_.models_actuator()),
      accel_(vehicle_, settings_.sample_time, settings_.longitudinal.standstill_speed),
      disturbance_(settings_.disturbance, settings_.sample_time),
      projector_(path_, settings.projection),
      planner_(path_, settings.corridor, corridor_inflation(), settings.max_obstacles),
      body_(vehicle_, settings.body_points_per_side, settings.discretisation),
      longitudinal_(settings.longitudinal.enabled),
      // The acceleration's lag is a state only under longitudinal control (without it the speed
      // is measured and held; docs/formulation.md §17, "Acceleration actuator").
      accel_lag_(longitudinal_ && vehicle_.accel_time_constant > 0),
      condenser_(settings.horizon, settings.body_points_per_side,
                 model_.num_states() + (longitudinal_ ? 1 : 0) + (accel_lag_ ? 1 : 0),
                 SpatialBicycle<Scalar>::num_inputs() + (longitudinal_ ? 1 : 0), accel_lag_),
      solver_(condenser_.num_variables(), condenser_.num_constraints(), settings.qp),
      plan_(condenser_.num_variables(), condenser_.augmented_size(), settings.horizon,
            longitudinal_),
      wheel_row_(model_.models_actuator() ? 2 : condenser_.steering_index()) {
  if (path.length() <= Scalar(0)) throw std::invalid_argument("MpcController: the path is empty");
  const Index n = settings_.horizon;
  sequence_.resize(n, model_.num_states(), SpatialBicycle<Scalar>::num_inputs());
  stage_.resize(n, settings_.body_points_per_side);
  if (longitudinal_) {
    speed_planner_.emplace(vehicle_, settings_);
    speed_planner_->set_limits(stage_);
    full_sequence_.resize(n, model_.num_states() + 1 + (accel_lag_ ? 1 : 0), 2);
  }
  planner_.set_stop_at_blockages(longitudinal_);
  stage_.max_steer = vehicle_.max_steer;
  stage_.max_steer_increment =
      model_.models_actuator()
          ? std::min(settings_.max_steer_increment, vehicle_.max_steer_rate * settings_.sample_time)
          : settings_.max_steer_increment;
  const OcpLayout& layout = condenser_.layout();
  qp_.resize(layout.num_variables(), layout.num_constraints());
  kappa_.setZero(n);
  x_bar_.setZero(model_.num_states(), n);
  u_bar_.setZero(SpatialBicycle<Scalar>::num_inputs(), n);
  shifted_ws_.setZero(layout.working_set_size());
  delay_buffer_.setZero(settings_.delay_steps);
  accel_delay_buffer_.setZero(settings_.delay_steps);
  size_result();
  reset();
}

// ---- step() and its stages ------------------------------------------------------------------

template <typename Scalar>
const StepResult<Scalar>& MpcController<Scalar>::step(const Measurement<Scalar>& m) {
  const auto t0 = Clock::now();
  begin_step();
  StepResult<Scalar>& r = result_;
  const Pose2<Scalar>& pose = m.pose;
  const Scalar speed = m.speed;
  const bool inputs_ok = estimate_state(m) && usable_input(pose, speed);
  if (!inputs_ok) {
    r.projection_status = ProjectionStatus::invalid_input;
    return hold(ControllerStatus::invalid_input, t0);
  }
  if (!project(pose)) return hold(ControllerStatus::projection_failed, t0);
  speed_ = speed;
  if (estimating()) estimate_disturbance(speed);
  const Scalar ds = longitudinal_ ? settings_.stage_length() : speed * settings_.sample_time;
  r.ds = ds;
  if (!predict_start(r.frenet, speed)) return hold(ControllerStatus::invalid_input, t0);
  linearise(ds);
  const auto t1 = Clock::now();
  corridor_and_body_rows(ds);
  speed_rows(ds);
  const std::uint32_t mask = condense();
  warm_start();
  const auto t2 = Clock::now();
  r.time_project_linearise_us = micros(t1 - t0);
  r.time_condense_us = micros(t2 - t1);
  const QpResult<Scalar>& qr = solve(ds, mask, t2);
  return apply(classify(qr), t0);
}

// Clears what every step overwrites, so that a step that stops early reports no stale counts.
template <typename Scalar>
void MpcController<Scalar>::begin_step() {
  StepResult<Scalar>& r = result_;
  r.qp_iterations = 0;
  r.max_slack = Scalar(0);
  r.relaxed_stages = 0;
  r.first_relaxed_stage = -1;
  r.closed_stages = 0;
  r.time_project_linearise_us = r.time_condense_us = r.time_solve_us = 0;
  r.qp_status = QpStatus::invalid_input;
  r.motion = longitudinal_ ? MotionStatus::driving : MotionStatus::constant_speed;
  r.disturbance_status = estimating() ? DisturbanceStatus::frozen : DisturbanceStatus::off;
  if (speed_planner_) speed_planner_->begin_step();
}

// The wheel angle and the lateral motion at this measurement, measured or estimated, into the
// result; they are estimated first, so that a step that stops early still moves the estimates on.
// False when a given part is not finite.
template <typename Scalar>
bool MpcController<Scalar>::estimate_state(const Measurement<Scalar>& m) {
  StepResult<Scalar>& r = result_;
  const bool wheel_ok =
      wheel_.update(m.wheel_angle ? *m.wheel_angle : Scalar(0), m.wheel_angle.has_value());
  accel_.update(m.speed);
  r.actual_acceleration = !longitudinal_ ? Scalar(0) : accel_lag_ ? accel_.accel() : last_accel_;
  r.wheel_angle = wheel_.angle();  // the estimate when the measurement is unusable
  const Scalar v = std::isfinite(m.speed) ? m.speed : Scalar(0);
  const LateralMotion<Scalar> kinematic{
      Scalar(0), v * std::tan(road_wheel(r.wheel_angle)) / vehicle_.wheelbase};
  const bool motion_ok = motion_.update(m.lateral_velocity, m.yaw_rate, kinematic);
  r.lateral_motion = motion_.motion();
  return wheel_ok && motion_ok;
}

// The measurement is usable: finite, and without longitudinal control a speed of at least
// min_speed (the stages are v Ts long and need v > 0; with longitudinal control they have a fixed
// length and any speed >= 0 works: docs/formulation.md §17, "Standstill").
template <typename Scalar>
bool MpcController<Scalar>::usable_input(const Pose2<Scalar>& pose, Scalar speed) const {
  const Scalar lowest = longitudinal_ ? Scalar(0) : settings_.min_speed;
  return std::isfinite(pose.x) && std::isfinite(pose.y) && std::isfinite(pose.yaw) &&
         std::isfinite(speed) && speed >= lowest;
}

// Projects the measured pose onto the path (docs/formulation.md §4) into result_.frenet and
// result_.projection_status; false when the projection is not usable.
template <typename Scalar>
bool MpcController<Scalar>::project(const Pose2<Scalar>& pose) {
  const ProjectionResult<Scalar> pr = projector_.project(pose);
  result_.projection_status = pr.status;
  result_.frenet = pr.state;
  return usable(pr.status);
}

// Where the plan starts: the commands still in the actuator's queue act first, each for one
// sample time (time-domain Frenet dynamics, RK4 with 4 substeps per sample; with the actuator lag
// the wheel angle moves through it on each substep). With longitudinal control the queued
// acceleration commands act with them: the speed integrates the actual acceleration (through its
// lag, when declared) and the pose moves at the mean speed of each sample; the plan starts at that
// speed (speed_) and acceleration (start_accel_). False when that start is unusable (not finite,
// or |e_psi| >= pi/2 where the spatial model is singular).
// docs/formulation.md §15, "Predict through the delay" (the dynamics of §5, §9 and §17).
template <typename Scalar>
bool MpcController<Scalar>::predict_start(const FrenetState<Scalar>& measured, Scalar speed) {
  FrenetVector q(measured.s, measured.e_y, measured.e_psi);
  const auto curvature = [this](Scalar s) { return path_.curvature(s); };
  Scalar wheel = road_wheel(wheel_.angle());
  LateralMotion<Scalar> motion = motion_.motion();
  const Scalar tau_a = accel_.time_constant(), ts = settings_.sample_time;
  Scalar v = speed, alpha = accel_lag_ ? accel_.accel() : last_accel_;
  for (Index j = 0; j < delay_buffer_.size(); ++j) {
    Scalar v_mean = v, accel = last_accel_;
    if (longitudinal_) {
      const Scalar command = accel_delay_buffer_(j);
      const Scalar next = accel_actuator_step(alpha, command, tau_a, ts);
      const Scalar v_next =
          std::max(v + accel_actuator_speed_change(alpha, command, tau_a, ts), Scalar(0));
      accel = accel_lag_ ? Scalar(0.5) * (alpha + next) : command;
      v_mean = Scalar(0.5) * (v + v_next);
      v = v_next;
      alpha = v > Scalar(0) ? next : std::max(next, Scalar(0));  // at rest: no deceleration
    }
    const Scalar vm = model_.dynamic() ? std::max(v_mean, settings_.min_speed) : v_mean;
    q = model_.act_for(q, wheel, motion, delay_buffer_(j), vehicle_.max_steer_rate, vm, ts,
                       curvature, accel);
    if (j == 0 && model_.dynamic()) motion_.predict(motion);  // at the next measurement
  }
  if (!q.allFinite() || std::abs(q(2)) >= pi<Scalar>() / 2) return false;
  result_.predicted_start = FrenetState<Scalar>{q(0), q(1), q(2)};
  start_wheel_ = wheel;
  start_motion_ = motion;
  if (longitudinal_) speed_ = v;
  start_accel_ = accel_lag_ ? alpha : last_accel_;
  return true;
}

// The stage models over the horizon (docs/formulation.md §7-9): curvature per stage, at the
// stage's start (Euler) or middle (exact); about the previous plan moved to the new nodes
// (moving) or about the path (fixed); and the steering reference of each stage (§10).
template <typename Scalar>
void MpcController<Scalar>::linearise(Scalar ds) {
  const Index n = settings_.horizon;
  const FrenetState<Scalar>& start = result_.predicted_start;
  const Scalar kappa_offset =
      settings_.discretisation == Discretisation::exact ? ds / 2 : Scalar(0);
  for (Index k = 0; k < n; ++k)
    kappa_(k) = path_.curvature(start.s + Scalar(k) * ds + kappa_offset);
  // The speed the actuator lag's time per stage is taken at: v Ts = ds without longitudinal
  // control; with it the measured speed, floored (§17: the lag's time per stage, ds / v, is the
  // one term of the lateral model that depends on the speed).
  const Scalar speed =
      longitudinal_ ? std::max(speed_, settings_.min_speed) : ds / settings_.sample_time;
  // The acceleration's lag takes its length at the previous plan's speeds with either
  // linearisation (speed_rows()).
  if (accel_lag_ && !about_plan() && plan_.exists()) plan_.move_to(path_, start.s, ds);
  if (about_plan()) {
    // The old plan at the new nodes (plan_(r, k): at s0 + (k + 1) ds): the state at s0 + k ds
    // and, as stage k's input, the command held over the stage after it.
    if (longitudinal_) plan_.move_to(path_, start.s, ds);
    const Index nx = model_.num_states(), steer = condenser_.steering_index();
    model_.write_state(start.e_y, start.e_psi, start_wheel_, start_motion_, x_bar_.col(0));
    for (Index k = 1; k < n; ++k)
      for (Index r = 0; r < nx; ++r) x_bar_(r, k) = plan_(r, k - 1);
    for (Index k = 0; k < n; ++k) u_bar_(0, k) = plan_(steer, k);
    if (model_.dynamic())
      linearise_moving(
          model_, kappa_, x_bar_, u_bar_, ds, [this](Index k) { return stage_motion(k); },
          settings_.discretisation, sequence_);
    else
      linearise_moving(model_, kappa_, x_bar_, u_bar_, ds, speed, settings_.discretisation,
                       sequence_);
  } else if (model_.dynamic()) {
    linearise_fixed(
        model_, kappa_, ds, [this](Index k) { return stage_motion(k); }, settings_.discretisation,
        sequence_);
  } else {
    linearise_fixed(model_, kappa_, ds, speed, settings_.discretisation, sequence_);
  }
  if (estimating())
    add_disturbance(disturbance_.estimate(), ds, settings_.discretisation, sequence_);
  // With the acceleration's lag the longitudinal states are appended with the speed rows
  // (speed_rows()), whose E >= 0 floor takes the stages' longitudinal model.
  if (longitudinal_ && !accel_lag_) append_energy_state(sequence_, ds, full_sequence_);
  for (Index k = 0; k < n; ++k) {
    if (model_.dynamic() || estimating()) {
      // The model's steady state at the stage: the dynamic model's understeering steering and
      // the rear axle's crab angle (§18), against the estimated disturbances (§20, Eq. (20.4)),
      // are the references of Q4 and Q2.
      LateralMotion<Scalar> motion;
      Scalar e_psi;
      const Scalar v = stage_motion(k).speed;
      const Scalar delta = estimating()
                               ? model_.disturbed_steady_state(kappa_(k), v, motion, &e_psi)
                               : model_.steady_state(kappa_(k), v, motion, &e_psi);
      const Scalar straight = estimating() ? -disturbance_.estimate().steer_offset : Scalar(0);
      stage_.steer_reference(k) = settings_.steer_reference_from_curvature ? delta : straight;
      stage_.e_psi_reference(k) = e_psi;
      continue;
    }
    // An atan per stage unless the curvature repeats (a straight or circular stretch).
    const bool repeats = k > 0 && kappa_(k) == kappa_(k - 1);
    stage_.steer_reference(k) = !settings_.steer_reference_from_curvature ? Scalar(0)
                                : repeats ? stage_.steer_reference(k - 1)
                                          : model_.steady_state_steering(kappa_(k));
  }
}

// The speed and acceleration the dynamic model's stage k is linearised at (docs/formulation.md
// §18): with longitudinal control the previous plan's (moving, once there is one: the speed at
// the stage's start, the acceleration over it), else the measured speed and the last command; the
// speed at least min_speed, where the spatial model is regular.
// With the acceleration's lag the load transfer takes the actual acceleration: the start's, or
// the plan's at the stage's start.
template <typename Scalar>
StageMotion<Scalar> MpcController<Scalar>::stage_motion(Index k) const {
  StageMotion<Scalar> m{speed_, start_accel_};
  const Index steer = condenser_.steering_index();
  if (longitudinal_ && about_plan()) {
    const Index energy = condenser_.energy_index();
    if (k > 0) m.speed = std::sqrt(Scalar(2) * std::max(plan_(energy, k - 1), Scalar(0)));
    m.accel = !accel_lag_ ? plan_(steer + 1, k)
              : k > 0     ? plan_(condenser_.accel_state_index(), k - 1)
                          : start_accel_;
  }
  m.speed = std::max(m.speed, settings_.min_speed);
  return m;
}

// The corridor (docs/formulation.md §12): the stop point known so far (longitudinal control,
// §17 "Safe stop"), the sides of the obstacles ahead, then every stage's body rows, their bounds
// and e_y reference (BodyCorridor).
template <typename Scalar>
void MpcController<Scalar>::corridor_and_body_rows(Scalar ds) {
  const FrenetState<Scalar>& start = result_.predicted_start;
  Scalar stop_ahead = infinity<Scalar>(), front_reach = 0;
  if (speed_planner_) {
    speed_planner_->locate_stop(path_, planner_, body_.points(), start, ds);
    stop_ahead = speed_planner_->stop_ahead();
    front_reach = speed_planner_->front_reach();
  }
  planner_.decide_sides(start.s, ds * Scalar(settings_.horizon), start.e_y);
  body_.build(planner_, start, ds, kappa_, about_plan(), plan_, stop_ahead, front_reach,
              settings_.corridor.preview_distance, stage_);
  result_.closed_stages = body_.closed_stages();
}

// Longitudinal control (docs/formulation.md §17): the stop distance, the speed profile and the
// energy rows, then the lateral-acceleration rows.
template <typename Scalar>
void MpcController<Scalar>::speed_rows(Scalar ds) {
  if (!speed_planner_) return;
  const Scalar s0 = result_.predicted_start.s;
  speed_planner_->set_start_accel(start_accel_);
  speed_planner_->plan_speed(path_, kappa_, s0, ds, body_.first_closed(), speed_, stage_);
  const Index energy = condenser_.energy_index();
  speed_planner_->lateral_accel_rows(model_, kappa_, ds, speed_, about_plan(), plan_, energy,
                                     wheel_row_, stage_);
  if (accel_lag_) {
    // The lag's length tau_a v at each stage's speed (docs/formulation.md §17, "Acceleration
    // actuator"): the previous plan's at the stage's start, with either linearisation (the
    // start's before there is one), floored at min_speed as the speed of the steering lag's time
    // per stage. Not the start's speed throughout: braking to a stop the lag covers ever less
    // distance, and a plan that took it at the start's speed stopped early (measured: 11 mm
    // before a wall at 1.3 m/s with a 0.47 s lag, against 2 mm at the plan's speeds).
    const Scalar tau_a = vehicle_.accel_time_constant, e0 = Scalar(0.5) * speed_ * speed_;
    append_energy_state(
        sequence_, ds,
        [this, tau_a, energy](Index k) {
          const Scalar v = plan_.exists() && k > 0
                               ? std::sqrt(Scalar(2) * std::max(plan_(energy, k - 1), Scalar(0)))
                               : speed_;
          return tau_a * std::max(v, settings_.min_speed);
        },
        full_sequence_);
    speed_planner_->floor_energy_under_lag(full_sequence_, energy, e0, start_accel_, last_accel_,
                                           stage_);
  }
}

// The condensed QP (docs/formulation.md §10, §13) from the start xa0 = (e_y, e_psi, [wheel
// angle,] [E,] u_prev[, a_prev]); u_prev is within +/- max_steer. Returns the QpUpdate mask of
// what changed since the last QP.
template <typename Scalar>
std::uint32_t MpcController<Scalar>::condense() {
  const FrenetState<Scalar>& start = result_.predicted_start;
  typename Condenser<Scalar>::AugmentedVector xa0(condenser_.augmented_size());
  model_.write_state(start.e_y, start.e_psi, start_wheel_, start_motion_, xa0);
  const Index steer = condenser_.steering_index();
  xa0(steer) = last_command_;
  if (longitudinal_) {
    xa0(condenser_.energy_index()) = Scalar(0.5) * speed_ * speed_;
    xa0(steer + 1) = last_accel_;
    if (accel_lag_) xa0(condenser_.accel_state_index()) = start_accel_;
  }
  return condenser_.condense(longitudinal_ ? full_sequence_ : sequence_, xa0, stage_,
                             settings_.weights, qp_);
}

// Warm start: the working set of the last solve moved one stage earlier in every group
// (docs/formulation.md §14, "Warm start"), once there is a plan.
template <typename Scalar>
void MpcController<Scalar>::warm_start() {
  if (!plan_.exists()) return;
  condenser_.layout().shift_working_set(solver_.working_set(), shifted_ws_);
  solver_.set_working_set(shifted_ws_);
}

// The QP solve (docs/formulation.md §14). With longitudinal control, a plan that meets an
// obstacle it cannot pass is solved once more with a stop before it (§17, "Safe stop"): the
// corridor, speed rows and QP built again, warm-started from this solve's working set.
template <typename Scalar>
const QpResult<Scalar>& MpcController<Scalar>::solve(Scalar ds, std::uint32_t mask,
                                                     Clock::time_point t2) {
  StepResult<Scalar>& r = result_;
  const QpResult<Scalar>* qr = &solver_.solve(qp_, mask);
  const auto t3 = Clock::now();
  r.time_solve_us = micros(t3 - t2);
  r.qp_iterations = qr->iterations;
  if (speed_planner_ && qr->x.allFinite() && !speed_planner_->overlap_stop_latched()) {
    // The first solve's prediction (apply() predicts again from the final solution).
    condenser_.predict(qr->x, plan_.states());
    if (speed_planner_->latch_stop_before_overlap(plan_.states(), stage_, planner_,
                                                  result_.predicted_start.s, ds, speed_)) {
      corridor_and_body_rows(ds);
      speed_rows(ds);
      const std::uint32_t again = condense();
      const auto t4 = Clock::now();
      qr = &solver_.solve(qp_, again);
      const auto t5 = Clock::now();
      r.time_condense_us += micros(t4 - t3);
      r.time_solve_us += micros(t5 - t4);
      r.qp_iterations += qr->iterations;
    }
  }
  r.qp_status = qr->status;
  return *qr;
}

// The status table of docs/formulation.md §15, "Classify": this QP's solution when it is usable
// (optimal, relaxed when a slack exceeds relaxed_threshold, suboptimal), else the fallback
// ladder (the previous plan shifted, then hold); any applied plan becomes emergency_braking when
// no stop is possible. Selects and predicts the plan that apply() applies.
template <typename Scalar>
ControllerStatus MpcController<Scalar>::classify(const QpResult<Scalar>& qr) {
  const bool finite = qr.x.allFinite();
  ControllerStatus status;
  if (qr.status == QpStatus::optimal && finite) {
    status = ControllerStatus::optimal;
  } else if ((qr.status == QpStatus::iteration_limit || qr.status == QpStatus::time_limit ||
              qr.status == QpStatus::cycling) &&
             finite && qr.primal_residual <= settings_.relaxed_threshold) {
    // A stopped solve's last iterate (cycling is the same kind of iterate): used when it is
    // feasible to within relaxed_threshold.
    status = ControllerStatus::suboptimal;
  } else if (plan_.exists() && plan_.age() + 1 < settings_.horizon) {
    // Fallback: the previous plan, shifted; re-predicted with this step's model. The solver keeps
    // the working set it reached, so the next step continues from there.
    plan_.shift_by_one_stage(condenser_.layout());
    predict_plan();
    status = ControllerStatus::fallback_shifted;
  } else {
    return ControllerStatus::fallback_hold;
  }
  if (status != ControllerStatus::fallback_shifted) {
    plan_.accept(qr.x);
    predict_plan();
    if (status == ControllerStatus::optimal && result_.max_slack > settings_.relaxed_threshold)
      status = ControllerStatus::relaxed;
  }
  if (speed_planner_ && speed_planner_->emergency(speed_))
    status = ControllerStatus::emergency_braking;
  return status;
}

// The plan's augmented states, its largest slack and each stage's violation of the hard limits.
template <typename Scalar>
void MpcController<Scalar>::predict_plan() {
  StepResult<Scalar>& r = result_;
  const OcpLayout& layout = condenser_.layout();
  condenser_.predict(plan_.solution(), plan_.states());
  r.max_slack = plan_.solution().tail(layout.num_slacks()).maxCoeff();
  for (Index k = 0; k < settings_.horizon; ++k) {
    const Scalar v = condenser_.stage_violation(plan_.states(), stage_, k);
    r.stage_violation(k) = v;
    if (v > settings_.relaxed_threshold) {
      ++r.relaxed_stages;
      if (r.first_relaxed_stage < 0) r.first_relaxed_stage = k;
    }
  }
}

// Applies the plan's first increments (clamped to the hard limits in command()) and fills the
// prediction; fallback_hold centres the steering on the path's steady state within the rate
// limit, so that a solver that keeps failing does not leave the wheels locked at a large angle.
template <typename Scalar>
const StepResult<Scalar>& MpcController<Scalar>::apply(ControllerStatus status,
                                                       Clock::time_point t0) {
  if (status == ControllerStatus::fallback_hold)
    return command(stage_.steer_reference(0) - last_command_, -vehicle_.max_decel, status, t0);
  StepResult<Scalar>& r = result_;
  const OcpLayout& layout = condenser_.layout();
  const VectorX<Scalar>& z = plan_.solution();
  plan_.applied(r.predicted_start.s);
  fill_prediction();
  if (model_.dynamic() && delay_buffer_.size() == 0) predict_motion();
  if (!speed_planner_) return command(z(layout.increment(0)), Scalar(0), status, t0);
  const LongitudinalPlanner<Scalar>& lp = *speed_planner_;
  if (status != ControllerStatus::emergency_braking) {
    r.motion = lp.motion(speed_);
    // Stopped, the vehicle holds its brake.
    const Scalar accel =
        lp.standing(speed_) ? -vehicle_.max_decel : last_accel_ + z(layout.increment(0, 1));
    return command(z(layout.increment(0)), accel, status, t0);
  }
  // The plan's steering (the swerve, or the stop plan's in lane: latch_stop_before_overlap())
  // with the acceleration at -max_decel; the prediction's speed is that braking's, through the
  // acceleration's lag from the actual acceleration at the start (LongitudinalPlanner::
  // braking_speed()).
  r.motion = lp.at_standstill(speed_) ? MotionStatus::stopped : MotionStatus::stopping;
  for (Index k = 0; k < settings_.horizon; ++k)
    r.predicted_speed(k) = lp.braking_speed(speed_, start_accel_, Scalar(k + 1) * r.ds);
  return command(z(layout.increment(0)), -vehicle_.max_decel, status, t0);
}

// The plan in path and world coordinates, and its corridor, for the caller.
template <typename Scalar>
void MpcController<Scalar>::fill_prediction() {
  StepResult<Scalar>& r = result_;
  const Scalar s0 = r.predicted_start.s;
  const Index steer = condenser_.steering_index(), energy = condenser_.energy_index();
  const MatrixX<Scalar>& states = plan_.states();
  for (Index k = 0; k < settings_.horizon; ++k) {
    const Scalar s = s0 + Scalar(k + 1) * r.ds;
    r.predicted_s(k) = s;
    r.predicted_frenet.col(k) << states(0, k), states(1, k), states(steer, k);
    // With the lag the state is the road wheels' angle; the actuator's is reported (§20).
    const Scalar wheel = states(wheel_row_, k);
    const bool lagged = model_.models_actuator() && estimating();
    r.predicted_wheel_angle(k) = lagged ? wheel - disturbance_.estimate().steer_offset : wheel;
    const Scalar v =
        speed_planner_ ? std::sqrt(Scalar(2) * std::max(states(energy, k), Scalar(0))) : speed_;
    const LateralMotion<Scalar> motion =
        model_.motion_of(states.col(k), lagged ? wheel : road_wheel(wheel), v);
    r.predicted_lateral_velocity(k) = motion.lateral_velocity;
    r.predicted_yaw_rate(k) = motion.yaw_rate;
    const Pose2<Scalar> p =
        frenet_to_pose(path_, FrenetState<Scalar>{s, states(0, k), states(1, k)});
    r.predicted_world.col(k) << p.x, p.y, p.yaw;
    if (speed_planner_) {
      const Scalar e = states(energy, k);
      r.predicted_speed(k) = std::sqrt(Scalar(2) * std::max(e, Scalar(0)));
      r.speed_limit(k) = speed_planner_->speed_limit(k);
    } else {
      r.predicted_speed(k) = speed_;
    }
  }
  r.body_bound = stage_.body_bound;
  const Index p = settings_.body_points_per_side;
  r.corridor_lower = stage_.body_bound.topRows(p).colwise().maxCoeff().transpose();
  r.corridor_upper = stage_.body_bound.bottomRows(p).colwise().minCoeff().transpose();
}

// Without a delay, the lateral motion the plan predicts one sample on, v Ts along it (linear
// between its nodes), is the estimate at the next measurement (LateralMotionEstimator).
template <typename Scalar>
void MpcController<Scalar>::predict_motion() {
  const StepResult<Scalar>& r = result_;
  const Scalar along = std::max(speed_, Scalar(0)) * settings_.sample_time / r.ds;  // in stages
  const Index k = std::min(static_cast<Index>(along), settings_.horizon - 1);
  const Scalar f = std::min(along - Scalar(k), Scalar(1));
  const Scalar vy0 = k == 0 ? start_motion_.lateral_velocity : r.predicted_lateral_velocity(k - 1);
  const Scalar r0 = k == 0 ? start_motion_.yaw_rate : r.predicted_yaw_rate(k - 1);
  motion_.predict(LateralMotion<Scalar>{vy0 + f * (r.predicted_lateral_velocity(k) - vy0),
                                        r0 + f * (r.predicted_yaw_rate(k) - r0)});
}

// Saturates u_prev + du to the rate and steering limits and moves the delay queue; never lets a
// NaN through (docs/formulation.md §15, "Apply").
template <typename Scalar>
const StepResult<Scalar>& MpcController<Scalar>::command(Scalar du, Scalar accel,
                                                         ControllerStatus status,
                                                         Clock::time_point t0) {
  StepResult<Scalar>& r = result_;
  if (!std::isfinite(du) || !std::isfinite(accel)) {
    du = Scalar(0);
    accel = -vehicle_.max_decel;
    status = ControllerStatus::fallback_hold;
  }
  if (longitudinal_) {
    r.acceleration = std::max(-vehicle_.max_decel, std::min(vehicle_.max_accel, accel));
    last_accel_ = r.acceleration;
  }
  const Scalar dmax = stage_.max_steer_increment;  // with a lag: min(du_max, max_steer_rate Ts)
  du = std::max(-dmax, std::min(dmax, du));
  const Scalar u = std::max(-vehicle_.max_steer, std::min(vehicle_.max_steer, last_command_ + du));
  r.steering_increment = u - last_command_;
  r.steering = u;
  r.status = status;
  last_command_ = u;
  Scalar acting = u;  // what the actuator acts on until the next step
  if (delay_buffer_.size() > 0) {
    acting = delay_buffer_(0);
    for (Index j = 0; j + 1 < delay_buffer_.size(); ++j) delay_buffer_(j) = delay_buffer_(j + 1);
    delay_buffer_(delay_buffer_.size() - 1) = u;
  }
  wheel_.acting(acting);
  if (longitudinal_) {
    // The acceleration command goes through the same delay (docs/formulation.md §15).
    Scalar acting_accel = r.acceleration;
    if (accel_delay_buffer_.size() > 0) {
      acting_accel = accel_delay_buffer_(0);
      for (Index j = 0; j + 1 < accel_delay_buffer_.size(); ++j)
        accel_delay_buffer_(j) = accel_delay_buffer_(j + 1);
      accel_delay_buffer_(accel_delay_buffer_.size() - 1) = r.acceleration;
    }
    accel_.acting(acting_accel);
  }
  if (estimating()) {
    // Frozen while manoeuvring and for the calm time after (§20): the steering changes fast, or
    // an obstacle shapes the plan (the preview's reference is off the path in the horizon).
    const bool steady = std::abs(r.steering_increment) <=
                            settings_.disturbance.steady_steer_rate * settings_.sample_time &&
                        stage_.e_y_reference.cwiseAbs().maxCoeff() == Scalar(0);
    const Scalar calm_after = Scalar(ControllerConstants::disturbance_calm_time);
    calm_time_ = steady ? std::min(calm_time_ + settings_.sample_time, calm_after) : Scalar(0);
    const bool calm = calm_time_ >= calm_after;
    if (calm && usable(status) && speed_ >= settings_.disturbance.min_speed)
      predict_disturbance(acting);
    else
      disturbance_.forget_prediction();  // frozen at the next measurement
  }
  r.time_total_us = micros(Clock::now() - t0);
  return r;
}

// The disturbances at this measurement (docs/formulation.md §20): the filter's update from the
// measured pose, into the result and the model's time-domain dynamics.
template <typename Scalar>
void MpcController<Scalar>::estimate_disturbance(Scalar speed) {
  StepResult<Scalar>& r = result_;
  r.disturbance_status = disturbance_.update(r.frenet.e_y, r.frenet.e_psi, speed);
  r.disturbance = disturbance_.estimate();
  model_.set_disturbance(r.disturbance);
}

// The filter's prediction for the next measurement (docs/formulation.md §20, Eq. (20.5)): the
// pose one sample time on with `acting` at the actuator, by the delay predictor's dynamics, from
// the filter's pose and disturbances (its Jacobian perturbs them).
template <typename Scalar>
void MpcController<Scalar>::predict_disturbance(Scalar acting) {
  using Filter = DisturbanceEstimator<Scalar>;
  const Scalar s = result_.frenet.s;
  const Scalar v = model_.dynamic() ? std::max(speed_, settings_.min_speed) : speed_;
  const auto curvature = [this](Scalar at) { return path_.curvature(at); };
  const Disturbance<Scalar> estimate = disturbance_.estimate();
  const Scalar wheel0 = wheel_.angle();
  const LateralMotion<Scalar> motion0 = motion_.motion();
  disturbance_.predict([&](const typename Filter::Vector4& z) {
    model_.set_disturbance(Disturbance<Scalar>{z(2), z(3)});
    Scalar wheel = wheel0 + z(2);
    LateralMotion<Scalar> motion = motion0;
    const FrenetVector q =
        model_.act_for(FrenetVector(s, z(0), z(1)), wheel, motion, acting, vehicle_.max_steer_rate,
                       v, settings_.sample_time, curvature, last_accel_);
    return typename Filter::Vector2(q(1), q(2));
  });
  model_.set_disturbance(estimate);
}

template <typename Scalar>
void MpcController<Scalar>::set_disturbance(const Disturbance<Scalar>& d) {
  const DisturbanceSettings<Scalar>& ds = settings_.disturbance;
  if (!ds.enabled)
    throw std::invalid_argument(
        "MpcController::set_disturbance: the estimator is off (settings.disturbance.enabled)");
  const auto check = [](Scalar value, Scalar bound, const char* name) {
    if (!(std::abs(value) <= bound))
      throw std::invalid_argument(std::string("MpcController::set_disturbance: ") + name +
                                  " must be finite and within +/- " +
                                  detail::format_number(double(bound)) + ", got " +
                                  detail::format_number(double(value)));
  };
  check(d.steer_offset, ds.max_steer_offset, "steer_offset");
  check(d.lateral_drift, ds.max_lateral_drift, "lateral_drift");
  disturbance_.set(d);
  model_.set_disturbance(d);
}

}  // namespace pathmpc

#ifdef PATHMPC_EXTERN_TEMPLATES
// Compiled once, in the file that expands PATHMPC_INSTANTIATE (instantiate.hpp).
extern template class pathmpc::MpcController<double>;
extern template class pathmpc::MpcController<float>;
#endif
