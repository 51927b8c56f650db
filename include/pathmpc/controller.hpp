// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file controller.hpp
/// The receding-horizon path-tracking and obstacle-avoidance controller (docs/formulation.md §1
/// and §15; thesis §V: the problem of Eq. (10a)-(10e) solved at every sample, its first increment
/// applied as u_0 = u_prev + du_0, Eq. (11)).
///
/// Call step() at every sample (e.g. 20 Hz) with the measured rear-axle pose and speed (and, if
/// measured, the wheel angle); it projects the pose onto the path, estimates the steering
/// actuator's state when its lag is modelled, compensates an input delay, linearises and
/// discretises the spatial bicycle over the horizon, maps obstacles to corridor bounds on points
/// of the body, condenses, warm-starts the active-set QP from the previous working set shifted by
/// one stage, and returns a steering command that is always finite and within the steering and
/// rate limits, with a status that says how it was obtained. step() never throws and never
/// allocates after construction.

#include <pathmpc/condense.hpp>
#include <pathmpc/controller_settings.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/footprint.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/obstacles.hpp>
#include <pathmpc/path.hpp>
#include <pathmpc/qp/active_set.hpp>
#include <pathmpc/step_result.hpp>

#include <chrono>
#include <cstdint>
#include <limits>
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
                const ControllerSettings<Scalar>& settings = {})
      : vehicle_(validated(vehicle)),
        settings_(validated(settings)),
        path_(path),
        model_(vehicle.wheelbase, vehicle.steer_time_constant),
        body_points_(body_side_points(vehicle_, settings_.body_points_per_side)),
        projector_(path_, settings.projection),
        planner_(path_, settings.corridor, corridor_inflation(), settings.max_obstacles),
        longitudinal_(settings.longitudinal.enabled),
        condenser_(settings.horizon, settings.body_points_per_side,
                   model_.num_states() + (longitudinal_ ? 1 : 0),
                   SpatialBicycle<Scalar>::num_inputs() + (longitudinal_ ? 1 : 0)),
        solver_(condenser_.num_variables(), condenser_.num_constraints(), settings.qp) {
    if (path.length() <= Scalar(0)) throw std::invalid_argument("MpcController: the path is empty");
    const Index n = settings_.horizon;
    sequence_.resize(n, model_.num_states(), SpatialBicycle<Scalar>::num_inputs());
    if (longitudinal_) reserve_longitudinal();
    planner_.set_stop_at_blockages(longitudinal_);
    stage_.resize(n, settings_.body_points_per_side);
    side_s_lo_.setZero(settings_.body_points_per_side);
    side_s_hi_.setZero(settings_.body_points_per_side);
    body_cache_lo_.setZero(settings_.body_points_per_side);
    body_cache_hi_.setZero(settings_.body_points_per_side);
    body_lin_.resize(std::size_t(2 * settings_.body_points_per_side));
    stage_.max_steer = vehicle_.max_steer;
    stage_.max_steer_increment = model_.models_actuator()
                                     ? std::min(settings_.max_steer_increment,
                                                vehicle_.max_steer_rate * settings_.sample_time)
                                     : settings_.max_steer_increment;
    const OcpLayout& layout = condenser_.layout();
    qp_.resize(layout.num_variables(), layout.num_constraints());
    kappa_.setZero(n);
    x_bar_.setZero(model_.num_states(), n);
    u_bar_.setZero(SpatialBicycle<Scalar>::num_inputs(), n);
    plan_z_.setZero(layout.num_variables());
    plan_states_.setZero(condenser_.augmented_size(), n);
    shifted_ws_.setZero(layout.working_set_size());
    delay_buffer_.setZero(settings_.delay_steps);
    result_.predicted_s.setZero(n);
    result_.predicted_frenet.setZero(3, n);
    result_.predicted_wheel_angle.setZero(n);
    result_.predicted_speed.setZero(n);
    result_.speed_limit.setConstant(n, infinity<Scalar>());
    result_.predicted_world.setZero(3, n);
    result_.corridor_lower.setZero(n);
    result_.corridor_upper.setZero(n);
    result_.body_bound.setZero(2 * settings_.body_points_per_side, n);
    result_.stage_violation.setZero(n);
    reset();
  }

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

  /// Forgets the warm start, the plan, the side choices and the projection's warm start; the
  /// previous steering (rate-limit reference) becomes `steering` [rad], clamped to +/- max_steer,
  /// the delay-compensation queue is filled with it, and the wheels are taken to be at it.
  /// @throws std::invalid_argument when `steering` is not finite (a failed measurement must not
  ///   become the rate-limit reference: clamped, NaN or Inf would command a full lock).
  void reset(Scalar steering = Scalar(0)) {
    if (!std::isfinite(steering))
      throw std::invalid_argument("MpcController::reset: the steering must be finite, got " +
                                  std::to_string(double(steering)));
    last_command_ = std::max(-vehicle_.max_steer, std::min(vehicle_.max_steer, steering));
    delay_buffer_.setConstant(last_command_);
    wheel_ = last_command_;
    acting_command_ = last_command_;
    wheel_moved_ = false;
    last_accel_ = Scalar(0);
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
    planner_.set_path(path_);  // its own projector must see the new path's pieces too
    forget_plan();
  }

  /// One control step for the measured rear-axle pose [m, m, rad] and speed v [m/s].
  /// Never throws, never allocates; the command is finite and within the limits on every path.
  /// With an actuator lag the wheel angle is estimated from the commands sent (the actuator
  /// model of docs/formulation.md §9 over one sample time per step).
  /// See docs/formulation.md §15 (the stages in order, and the status table of its step 6).
  const StepResult<Scalar>& step(const Pose2<Scalar>& pose, Scalar speed) {
    return step(pose, speed, std::numeric_limits<Scalar>::quiet_NaN(), false);
  }

  /// As step() above, with the measured wheel angle [rad] (clamped to +/- max_steer), which
  /// replaces the controller's estimate of the actuator state. Without an actuator lag the model
  /// has no such state and the angle is only reported; a non-finite angle is invalid_input.
  const StepResult<Scalar>& step(const Pose2<Scalar>& pose, Scalar speed,
                                 Scalar measured_wheel_angle) {
    return step(pose, speed, measured_wheel_angle, true);
  }

 private:
  using Clock = std::chrono::steady_clock;
  using FrenetVector = Eigen::Matrix<Scalar, 3, 1>;  // (s, e_y, e_psi)

  // [m] the body's front stops this far before an obstacle's inflated start (the safety
  // margin): the stop row is exact within a stage (docs/formulation.md §17, "Safe stop"), so the
  // tolerance only covers the plant's rounding of the last centimetres, whatever the stage
  // length; a stop that would pass it at max_decel is impossible (emergency_braking).
  static constexpr double kStopTolerance = 0.005;
  // [m] a predicted body row violated by more than the safety margin plus this overlaps the real
  // obstacle: the plan drives into it (latch_stop_before_overlap()).
  static constexpr double kOverlapTolerance = 0.001;
  // A stop may use this share of the safety margin: braking at max_decel is judged against the
  // obstacle's start inflated by the rest of it (stop_possible()).
  static constexpr double kStopIntoMargin = 0.5;

  template <typename T>
  static const T& validated(const T& t) {
    t.validate();
    return t;
  }

  // The corridor bounds points along the body's sides (docs/formulation.md §12, "Body
  // constraints"): obstacles grow by the safety margin only, the road edges stay where they are,
  // and the side selection needs room for the vehicle's width.
  CorridorInflation<Scalar> corridor_inflation() const {
    return {settings_.safety_margin, Scalar(0), vehicle_.width};
  }

  // Longitudinal storage (docs/formulation.md §17): the extended stage models and the speed
  // profile over the horizon plus the distance a stop from the cruise speed needs.
  void reserve_longitudinal() {
    const Index n = settings_.horizon;
    const Scalar ds = settings_.stage_length();
    const Scalar vc = settings_.longitudinal.cruise_speed;
    // E >= 0 is a hard row: from any previous command a_prev >= -max_decel the next one must be
    // able to reach a >= 0, or a vehicle braking at standstill would make the QP infeasible.
    const Scalar inc = settings_.longitudinal.max_accel_increment;
    if (inc > 0 && inc < vehicle_.max_decel)
      throw std::invalid_argument(
          "ControllerSettings.longitudinal.max_accel_increment: must be 0 or >= "
          "VehicleParameters.max_decel (" +
          std::to_string(double(vehicle_.max_decel)) + "), got " + std::to_string(double(inc)));
    const Scalar braking = vc * vc / (Scalar(2) * vehicle_.max_decel);
    const Scalar extra = std::ceil(braking / ds) + Scalar(2);
    if (!(extra < Scalar(1e6)))
      throw std::invalid_argument(
          "MpcController: the stop from cruise_speed needs more than 1e6 stages of "
          "stage_length");
    full_sequence_.resize(n, model_.num_states() + 1, 2);
    plan_shifted_.setZero(condenser_.augmented_size(), n);
    profile_.setZero(n + 1 + static_cast<Index>(extra));
    stage_.max_accel = vehicle_.max_accel;
    stage_.max_decel = vehicle_.max_decel;
    stage_.max_lat_accel = vehicle_.max_lat_accel;
    stage_.max_accel_increment = settings_.longitudinal.max_accel_increment > 0
                                     ? settings_.longitudinal.max_accel_increment
                                     : vehicle_.max_accel + vehicle_.max_decel;
    stage_.speed_scale = vc;
  }

  // What reset() and set_path() forget: the warm starts, the plan and the side choices.
  void forget_plan() {
    have_plan_ = false;
    plan_age_ = 0;
    solver_.clear_working_set();
    projector_.reset();
    planner_.reset_sides();
    condenser_.invalidate();
    forget_stops();
  }

  // The stop points latched in arc length (docs/formulation.md §17, "Safe stop"): what
  // set_obstacles(), set_obstacle_side(), reset() and set_path() forget.
  void forget_stops() {
    closure_s_ = infinity<Scalar>();
    overlap_stop_s_ = infinity<Scalar>();
  }

  static double micros(Clock::duration d) {
    return std::chrono::duration<double, std::micro>(d).count();
  }

  // The stages of step(), in order (docs/formulation.md §15, steps 1-7).
  const StepResult<Scalar>& step(const Pose2<Scalar>& pose, Scalar speed, Scalar wheel,
                                 bool wheel_measured);
  void begin_step();
  bool estimate_wheel(Scalar measured, bool wheel_measured);
  bool predict_start(const FrenetState<Scalar>& measured, Scalar speed);
  void linearise(Scalar ds);
  Scalar front_reach() const;
  Scalar known_stop_distance(Scalar ds) const;
  Scalar latched_distance(Scalar s, Scalar s0) const;
  void constrain_body(Scalar ds);
  void linearise_body_points(Index k, const FrenetState<Scalar>& x, Scalar reach_stages);
  Index bound_body_points(Index k, Scalar ds, bool obstacles, Scalar front_cap);
  void speed_profile(Scalar ds);
  Scalar limit_change(Scalar s, Scalar ds) const;
  void shift_plan(Scalar s0, Scalar ds);
  // Row r of the previous plan at the new node s_0 + (k + 1) ds: its column k + 1 (one stage per
  // step, ds = v Ts), or with longitudinal control (fixed ds) interpolated by shift_plan().
  Scalar planned(Index r, Index k) const {
    const Index n = settings_.horizon;
    return longitudinal_ ? plan_shifted_(r, k) : plan_states_(r, std::min(k + 1, n - 1));
  }
  Scalar stop_distance(Scalar ds);
  bool latch_stop_before_overlap(const QpResult<Scalar>& qr, Scalar ds);
  bool emergency() const;
  bool stop_possible(Scalar d) const;
  void linearise_lateral_accel(Scalar ds);
  Scalar preview_offset(Index k, Scalar ds, Scalar front_cap) const;
  std::uint32_t build_qp(Scalar ds, bool warm_shift);
  const StepResult<Scalar>& use_solution(const QpResult<Scalar>& qr, Clock::time_point t0);
  void shift_working_set();
  const StepResult<Scalar>& apply(const VectorX<Scalar>& z, ControllerStatus status,
                                  Clock::time_point t0, bool fresh);
  void fill_prediction();
  // Without a plan the steering holds and, with longitudinal control, the vehicle brakes.
  const StepResult<Scalar>& hold(ControllerStatus status, Clock::time_point t0) {
    return command(Scalar(0), -vehicle_.max_decel, status, t0);
  }
  const StepResult<Scalar>& command(Scalar du, Scalar accel, ControllerStatus status,
                                    Clock::time_point t0);

  VehicleParameters<Scalar> vehicle_;
  ControllerSettings<Scalar> settings_;
  ReferencePath<Scalar> path_;
  SpatialBicycle<Scalar> model_;
  std::vector<BodyPoint<Scalar>> body_points_;  // body_side_points(): OcpLayout's order
  FrenetProjector<Scalar> projector_;
  CorridorPlanner<Scalar> planner_;
  bool longitudinal_{false};
  Condenser<Scalar> condenser_;
  ActiveSetSolver<Scalar> solver_;
  LinearModelSequence<Scalar> sequence_;       // the lateral stage models
  LinearModelSequence<Scalar> full_sequence_;  // with E and the acceleration (longitudinal)
  VectorX<Scalar> profile_;       // E_max at the nodes s_0 + j ds, j = 0 .. (longitudinal)
  Scalar speed_{0};               // the measured speed of this step
  Scalar last_accel_{0};          // the last acceleration command
  Index first_closed_{-1};        // the first stage whose corridor is narrower than the body
  MatrixX<Scalar> plan_shifted_;  // the plan at the new nodes (longitudinal; shift_plan())
  Scalar plan_s0_{0};             // where the last applied plan started
  Scalar closure_s_{infinity<Scalar>()};  // where the stages' closure stops the vehicle [m]
  // Where the rear axle stops before an obstacle that this step's first plan would have met
  // (latch_stop_before_overlap()), in arc length [m]; +inf: none.
  Scalar overlap_stop_s_{infinity<Scalar>()};
  Scalar stop_ahead_{infinity<Scalar>()};  // [m] the stop point known before the corridor
  Scalar front_reach_{0};                  // [m] front_reach() of this step
  Scalar d_stop_{infinity<Scalar>()};      // [m] from s_0 to this step's stop point
  bool plan_overlap_{false};               // this step's plan meets an obstacle that no stop avoids
  bool stop_planned_{false};               // the stop point lies within the horizon
  bool stop_near_{false};                  // ... and at most a stage ahead
  StageData<Scalar> stage_;
  QpProblem<Scalar> qp_;
  VectorX<Scalar> kappa_, plan_z_, delay_buffer_;
  VectorX<Scalar> side_s_lo_, side_s_hi_;               // per point of a side, one stage
  std::vector<LinearisedBodyOffset<Scalar>> body_lin_;  // the last rows computed, s relative
  VectorX<Scalar> body_cache_lo_, body_cache_hi_;       // their reach per position, relative to s
  Scalar body_kappa_{0};                                // the curvature of this stage's body rows
  Scalar body_cache_kappa_{
      std::numeric_limits<Scalar>::quiet_NaN()};  // body_lin_ is about the path at this curvature
  MatrixX<Scalar> x_bar_, u_bar_;                 // moving linearisation point: nx x N, nu x N
  MatrixX<Scalar> plan_states_;  // the plan's augmented states xa_1..xa_N, (nx + nu) x N
  Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1> shifted_ws_;
  StepResult<Scalar> result_;
  Scalar last_command_{0};
  // The actuator (docs/formulation.md §9): the wheel angle at the last measurement, the command
  // that acted on it since, and whether it has moved since that measurement.
  Scalar wheel_{0};
  Scalar acting_command_{0};
  bool wheel_moved_{false};
  Scalar start_wheel_{0};  // the wheel angle where the plan starts (after the delay)
  bool have_plan_{false};
  Index plan_age_{0};
};

// ---- step() and its stages ------------------------------------------------------------------

template <typename Scalar>
const StepResult<Scalar>& MpcController<Scalar>::step(const Pose2<Scalar>& pose, Scalar speed,
                                                      Scalar wheel, bool wheel_measured) {
  const auto t0 = Clock::now();
  begin_step();
  StepResult<Scalar>& r = result_;
  // 1. Measurement (and the actuator's state at it).
  const bool wheel_ok = estimate_wheel(wheel, wheel_measured);
  // Without longitudinal control the stages are v Ts long and need v > 0; with it they have a
  // fixed length and any speed >= 0 works (docs/formulation.md §17, "Standstill").
  const Scalar lowest = longitudinal_ ? Scalar(0) : settings_.min_speed;
  if (!(std::isfinite(pose.x) && std::isfinite(pose.y) && std::isfinite(pose.yaw) &&
        std::isfinite(speed)) ||
      !(speed >= lowest) || !wheel_ok) {
    r.projection_status = ProjectionStatus::invalid_input;
    return hold(ControllerStatus::invalid_input, t0);
  }
  // 2. Projection onto the path.
  const ProjectionResult<Scalar> pr = projector_.project(pose);
  r.projection_status = pr.status;
  r.frenet = pr.state;
  if (!usable(pr.status)) return hold(ControllerStatus::projection_failed, t0);
  // 3. Delay compensation.
  speed_ = speed;
  const Scalar ds = longitudinal_ ? settings_.stage_length() : speed * settings_.sample_time;
  r.ds = ds;
  if (!predict_start(pr.state, speed)) return hold(ControllerStatus::invalid_input, t0);
  // 4. Linearisation and discretisation.
  linearise(ds);
  const auto t1 = Clock::now();
  // 5. Corridor, condensing and the warm start.
  const std::uint32_t mask = build_qp(ds, true);
  const auto t2 = Clock::now();
  // 6. Solve.
  const QpResult<Scalar>* qr = &solver_.solve(qp_, mask);
  auto t3 = Clock::now();
  r.time_project_linearise_us = micros(t1 - t0);
  r.time_condense_us = micros(t2 - t1);
  r.time_solve_us = micros(t3 - t2);
  r.qp_iterations = qr->iterations;
  // 6a. A plan that meets an obstacle it cannot pass: once more with a stop before it
  // (docs/formulation.md §17, "Safe stop"), warm-started from this solve's working set.
  if (longitudinal_ && latch_stop_before_overlap(*qr, ds)) {
    const std::uint32_t again = build_qp(ds, false);
    const auto t4 = Clock::now();
    qr = &solver_.solve(qp_, again);
    const auto t5 = Clock::now();
    r.time_condense_us += micros(t4 - t3);
    r.time_solve_us += micros(t5 - t4);
    r.qp_iterations += qr->iterations;
    t3 = t5;
  }
  r.qp_status = qr->status;
  // 6-7. Classification, fallbacks and the command.
  return use_solution(*qr, t0);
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
  plan_overlap_ = false;
}

// The wheel angle at this measurement (docs/formulation.md §9, "Steering actuator"): the measured
// one when given, else the last estimate moved through the actuator model by the command that
// acted since (one sample time, on the plant's ten substeps). False for a non-finite measurement.
template <typename Scalar>
bool MpcController<Scalar>::estimate_wheel(Scalar measured, bool wheel_measured) {
  if (wheel_moved_ && model_.models_actuator()) {
    const Scalar h = settings_.sample_time / Scalar(10);
    for (int i = 0; i < 10; ++i)
      wheel_ = steer_actuator_step(wheel_, acting_command_, vehicle_.steer_time_constant,
                                   vehicle_.max_steer_rate, h);
  } else if (wheel_moved_) {
    wheel_ = acting_command_;
  }
  wheel_moved_ = false;
  const bool usable_measurement = !wheel_measured || std::isfinite(measured);
  if (wheel_measured && usable_measurement)
    wheel_ = std::max(-vehicle_.max_steer, std::min(vehicle_.max_steer, measured));
  result_.wheel_angle = wheel_;  // the estimate when the measurement is unusable
  return usable_measurement;
}

// Where the plan starts: the commands still in the actuator's queue act first, each for one
// sample time (time-domain Frenet dynamics, RK4 with 4 substeps per sample; with the actuator lag
// the wheel angle moves through it on each substep). False when that start is unusable (not
// finite, or |e_psi| >= pi/2 where the spatial model is singular).
// docs/formulation.md §15, step 3 (the dynamics of §5 and §9).
template <typename Scalar>
bool MpcController<Scalar>::predict_start(const FrenetState<Scalar>& measured, Scalar speed) {
  FrenetVector q(measured.s, measured.e_y, measured.e_psi);
  const auto curvature = [this](Scalar s) { return path_.curvature(s); };
  Scalar wheel = wheel_;
  for (Index j = 0; j < delay_buffer_.size(); ++j) {
    if (model_.models_actuator())
      q = model_.integrate_time(q, wheel, delay_buffer_(j), vehicle_.max_steer_rate, speed,
                                settings_.sample_time, curvature);
    else
      q = model_.integrate_time(q, delay_buffer_(j), speed, settings_.sample_time, curvature);
  }
  if (!q.allFinite() || std::abs(q(2)) >= pi<Scalar>() / 2) return false;
  result_.predicted_start = FrenetState<Scalar>{q(0), q(1), q(2)};
  start_wheel_ = wheel;
  return true;
}

// The stage models over the horizon (docs/formulation.md §7-9): curvature per stage, at the
// stage's start (Euler) or middle (exact); about the previous plan shifted by one stage (moving)
// or about the path (fixed).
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
  if (settings_.linearisation == Linearisation::moving && have_plan_) {
    // The old plan at the new nodes (planned(r, k): at s0 + (k + 1) ds): the state at s0 + k ds
    // and, as stage k's input, the command held over the stage after it.
    if (longitudinal_) shift_plan(start.s, ds);
    const Index nx = model_.num_states(), steer = condenser_.steering_index();
    x_bar_(0, 0) = start.e_y;
    x_bar_(1, 0) = start.e_psi;
    if (model_.models_actuator()) x_bar_(2, 0) = start_wheel_;
    for (Index k = 1; k < n; ++k)
      for (Index r = 0; r < nx; ++r) x_bar_(r, k) = planned(r, k - 1);
    for (Index k = 0; k < n; ++k) u_bar_(0, k) = planned(steer, k);
    linearise_moving(model_, kappa_, x_bar_, u_bar_, ds, speed, settings_.discretisation,
                     sequence_);
  } else {
    linearise_fixed(model_, kappa_, ds, speed, settings_.discretisation, sequence_);
  }
  if (longitudinal_) append_energy_state(sequence_, ds, full_sequence_);
}

// The body-point rows and their corridor (docs/formulation.md §12, "Body constraints"): every
// point's path-frame offset linearised about the stage's linearisation point (the previous plan
// when moving, else the path), then the corridor over the arc lengths next to each point.
template <typename Scalar>
void MpcController<Scalar>::constrain_body(Scalar ds) {
  const Index n = settings_.horizon;
  const FrenetState<Scalar>& start = result_.predicted_start;
  planner_.decide_sides(start.s, ds * Scalar(n), start.e_y);
  const bool about_plan = settings_.linearisation == Linearisation::moving && have_plan_;
  // The body's reach in stages: from the rear axle to the middle of the points' reaches
  // (body_point_curvature() averaged over the points at heading 0).
  const Scalar reach_stages =
      Scalar(0.25) * (body_points_.front().ahead + body_points_.back().ahead) / ds;
  // The body's front never passes the stop point's (stop_ahead_ + front ahead of s_0), so the
  // stages before it do not sweep beyond it either.
  const Scalar front_cap = start.s + stop_ahead_ + front_reach_;
  Index closed = 0;
  first_closed_ = -1;
  for (Index k = 0; k < n; ++k) {
    linearise_body_points(
        k,
        FrenetState<Scalar>{start.s + Scalar(k + 1) * ds, about_plan ? planned(0, k) : Scalar(0),
                            about_plan ? planned(1, k) : Scalar(0)},
        reach_stages);
    // From the stage that holds the stop point on, the vehicle stands still before it: the
    // stages' body rows take the road alone (the obstacle beyond the stop bounds no plan).
    const bool beyond_stop = stop_ahead_ - Scalar(k) * ds < ds;
    if (bound_body_points(k, ds, !beyond_stop, front_cap) > 0) {
      if (closed == 0) first_closed_ = k;
      ++closed;
    }
    stage_.e_y_reference(k) = preview_offset(k, ds, front_cap);
  }
  result_.closed_stages = closed;
}

// Stage k's e_y reference (docs/formulation.md §12, "Preview"): the offset nearest the path at
// which the body passes the obstacles beside it and those up to preview_distance beyond its front
// (ramped in over that distance), 0 where none is in the way. The horizon, v Ts N long, can be
// shorter than what a swing around the next obstacle needs; without the preview the plan steers
// back to the path between two obstacles and meets the second too late. Where two obstacles pull
// apart, the middle of the stage's own corridor.
template <typename Scalar>
Scalar MpcController<Scalar>::preview_offset(Index k, Scalar ds, Scalar front_cap) const {
  const Index per_side = settings_.body_points_per_side;
  const Scalar lower = stage_.body_bound.col(k).head(per_side).maxCoeff();
  const Scalar upper = stage_.body_bound.col(k).tail(per_side).minCoeff();
  const Scalar middle =
      std::isfinite(lower) && std::isfinite(upper) ? Scalar(0.5) * (lower + upper) : Scalar(0);
  // Nothing beyond the stop point's front (front_cap) is previewed: a plan that stops before an
  // obstacle does not swerve towards its side (that yaws the body's front corner towards it).
  const Scalar to = std::min(side_s_hi_(per_side - 1) + ds, front_cap);
  const Scalar preview = std::min(settings_.corridor.preview_distance, front_cap - to);
  return planner_.preview_offset(std::min(side_s_lo_(0) - ds, to), to, preview, middle);
}

// Stage k's rows: each point's linearised offset about x, and the arc lengths each position along
// the side covers. One curvature for the whole body: the stage grid's (kappa_) nearest to the
// middle of the points' reaches (body_point_curvature() averaged over the points at heading 0),
// which costs no path evaluation. About the path (x = (s, 0, 0): the fixed linearisation) the rows
// depend on that curvature alone, so an unchanged curvature (a straight or circular stretch)
// reuses the last ones: these rows are otherwise the largest cost of the corridor.
template <typename Scalar>
void MpcController<Scalar>::linearise_body_points(Index k, const FrenetState<Scalar>& x,
                                                  Scalar reach_stages) {
  const Index n = settings_.horizon, per_side = settings_.body_points_per_side;
  const Scalar grid = settings_.discretisation == Discretisation::exact ? Scalar(0.5) : Scalar(0);
  const Scalar j = std::round(Scalar(k + 1) + reach_stages - grid);
  body_kappa_ = kappa_(std::max<Index>(0, std::min<Index>(n - 1, static_cast<Index>(j))));
  const bool about_path = x.e_y == Scalar(0) && x.e_psi == Scalar(0);
  if (about_path && body_kappa_ == body_cache_kappa_) {
    // The cached rows, and each position's reach from the cached relative arc lengths
    // (x.s + min_p rel_p = min_p (x.s + rel_p): rounding is monotonic).
    for (Index p = 0; p < 2 * per_side; ++p) {
      const LinearisedBodyOffset<Scalar>& lin = body_lin_[std::size_t(p)];
      stage_.body_gain_e_y(p, k) = lin.d_e_y;
      stage_.body_gain_e_psi(p, k) = lin.d_e_psi;
      stage_.body_constant(p, k) = lin.value - lin.d_e_y * x.e_y - lin.d_e_psi * x.e_psi;
    }
    side_s_lo_ = body_cache_lo_.array() + x.s;
    side_s_hi_ = body_cache_hi_.array() + x.s;
    return;
  }
  const Scalar c = std::cos(x.e_psi), sn = std::sin(x.e_psi);
  side_s_lo_.setConstant(infinity<Scalar>());
  side_s_hi_.setConstant(-infinity<Scalar>());
  body_cache_lo_.setConstant(infinity<Scalar>());
  body_cache_hi_.setConstant(-infinity<Scalar>());
  for (Index p = 0; p < 2 * per_side; ++p) {
    LinearisedBodyOffset<Scalar>& lin = body_lin_[std::size_t(p)];
    lin = detail::linearise_body_offset(
        detail::tangent_frame_point(x, body_points_[std::size_t(p)], c, sn), x.s, body_kappa_);
    stage_.body_gain_e_y(p, k) = lin.d_e_y;
    stage_.body_gain_e_psi(p, k) = lin.d_e_psi;
    stage_.body_constant(p, k) = lin.value - lin.d_e_y * x.e_y - lin.d_e_psi * x.e_psi;
    const Index i = p % per_side;
    side_s_lo_(i) = std::min(side_s_lo_(i), lin.s);
    side_s_hi_(i) = std::max(side_s_hi_(i), lin.s);
    lin.s -= x.s;  // the cache holds s relative to x.s
    body_cache_lo_(i) = std::min(body_cache_lo_(i), lin.s);
    body_cache_hi_(i) = std::max(body_cache_hi_(i), lin.s);
  }
  body_cache_kappa_ = about_path ? body_kappa_ : std::numeric_limits<Scalar>::quiet_NaN();
}

// Stage k's bounds: position i along the sides takes the corridor over the arc lengths from its
// rear neighbour to its front neighbour, widened by ds (what the body sweeps over the two stage
// intervals next to the stage), so that an obstacle beside the side between two points bounds
// both; tightened by the bulge of the straight piece of side between neighbours on a curve.
// Without `obstacles`, the road's edges alone; no span reaches beyond front_cap (the body's front
// at the stop point). Returns the number of positions where the corridor is narrower than the
// body.
template <typename Scalar>
Index MpcController<Scalar>::bound_body_points(Index k, Scalar ds, bool obstacles,
                                               Scalar front_cap) {
  const Index per_side = settings_.body_points_per_side;
  const Scalar spacing = vehicle_.length / Scalar(per_side - 1);
  Index closed = 0;
  for (Index i = 0; i < per_side; ++i) {
    const Index rear = std::max<Index>(i - 1, 0), front = std::min<Index>(i + 1, per_side - 1);
    const Scalar to = std::min(side_s_hi_(front) + ds, front_cap);
    const Scalar from = std::min(side_s_lo_(rear) - ds, to);
    const CorridorBounds<Scalar> b =
        obstacles ? planner_.bounds_over(from, to) : planner_.road_over(from, to);
    const Scalar lower = b.lower + side_bulge(spacing, -body_kappa_, -b.lower);
    const Scalar upper = b.upper - side_bulge(spacing, body_kappa_, b.upper);
    stage_.body_bound(i, k) = lower;
    stage_.body_bound(per_side + i, k) = upper;
    if (upper - lower < vehicle_.width) ++closed;
  }
  return closed;
}

// The previous plan at this step's nodes (docs/formulation.md §17, "Stage spacing"): with a
// fixed ds the vehicle moves v Ts, not one stage, per step, so node k + 1 now lies sigma + k
// columns into the old plan (sigma = the distance moved, in stages); linear between columns,
// the last column held beyond the plan's end.
template <typename Scalar>
void MpcController<Scalar>::shift_plan(Scalar s0, Scalar ds) {
  const Index n = settings_.horizon;
  Scalar moved = s0 - plan_s0_;
  if (path_.closed()) moved = path_.wrap_s(moved + path_.length() / 2) - path_.length() / 2;
  const Scalar sigma = std::isfinite(moved) ? std::max(moved / ds, Scalar(0)) : Scalar(1);
  for (Index k = 0; k < n; ++k) {
    const Scalar c = std::min(sigma + Scalar(k), Scalar(n - 1));
    const Index lo = static_cast<Index>(std::floor(c)), hi = std::min(lo + 1, n - 1);
    const Scalar f = c - Scalar(lo);
    for (Index r = 0; r < plan_states_.rows(); ++r)
      plan_shifted_(r, k) = (Scalar(1) - f) * plan_states_(r, lo) + f * plan_states_(r, hi);
  }
}

// The speed profile E_max at the nodes s_0 + j ds (docs/formulation.md §17, "Speed profile" and
// "Safe stop"): the cruise speed (or the path's speed limit there, when lower) and the
// lateral-acceleration limit on the path's curvature,
// then a backward pass with max_decel, so that each bound can be met by braking from the one
// before; it bounds E_k+1 and is the speed weight's reference. A stop point (stop_distance())
// fixed in space ends it: the stage that contains it bounds the energy at the point itself,
// E_k+1 - (1 - theta) ds a_k <= 0, the nodes beyond it are 0 with no lower bound, and the nodes
// before it also keep within max_decel (d_stop - j ds) of 0.
template <typename Scalar>
void MpcController<Scalar>::speed_profile(Scalar ds) {
  const Index n = settings_.horizon, nodes = profile_.size();
  const Scalar s0 = result_.predicted_start.s;
  const Scalar vc = settings_.longitudinal.cruise_speed, a_lat = vehicle_.max_lat_accel;
  const Scalar d_stop = stop_distance(ds);
  d_stop_ = d_stop;
  for (Index j = 0; j < nodes; ++j) {
    const Scalar s = s0 + Scalar(j) * ds;
    const Scalar v_max = std::min(vc, path_.speed_limit(s));
    Scalar cap = Scalar(0.5) * v_max * v_max;
    if (std::isfinite(a_lat)) {
      const Scalar kappa = std::abs(j < n ? kappa_(j) : path_.curvature(s));
      if (kappa > Scalar(0)) cap = std::min(cap, a_lat / (Scalar(2) * kappa));
    }
    const Scalar to_stop = d_stop - Scalar(j) * ds;
    profile_(j) = to_stop < 0 ? Scalar(0) : std::min(cap, vehicle_.max_decel * to_stop);
  }
  // A path limit that changes within stage j, d into it: the node before keeps within braking
  // (over d) of the node after (what lowers it where the limit drops).
  for (Index j = 0; j + 1 < nodes; ++j) {
    const Scalar d = limit_change(s0 + Scalar(j) * ds, ds);
    if (d >= 0) profile_(j) = std::min(profile_(j), profile_(j + 1) + vehicle_.max_decel * d);
  }
  for (Index j = nodes - 2; j >= 0; --j)
    profile_(j) = std::min(profile_(j), profile_(j + 1) + vehicle_.max_decel * ds);
  stop_planned_ = d_stop <= Scalar(n) * ds;
  stop_near_ = d_stop <= ds;
  // From the stage that holds the stop point on, the linear model's E goes on below 0 at the
  // stopping deceleration (the vehicle stands; E < 0 is the model's, not the plant's), and so
  // does the reference: a reference of 0 there would pull the plan towards braking less, and
  // win over the stop row's slack as the stop point nears the stage's start (measured: 9 mm
  // past the stop with 4.5 m stages).
  Scalar beyond_reference = 0, stopping_slope = 0;
  bool first_beyond = true;
  for (Index k = 0; k < n; ++k) {
    const Scalar ahead = d_stop - Scalar(k) * ds;  // from stage k's start to the stop point
    const bool beyond = ahead < ds;                // the stop lies in or before stage k
    stage_.energy_max(k) = profile_(k + 1);
    stage_.energy_reference(k) = profile_(k + 1);
    if (beyond) {
      if (first_beyond) {  // the first stage at or past the stop point
        first_beyond = false;
        const Scalar e_start = k == 0 ? Scalar(0.5) * speed_ * speed_ : profile_(k);
        stopping_slope =
            ahead > 0 ? std::max(-vehicle_.max_decel, -e_start / ahead) : -vehicle_.max_decel;
        beyond_reference = e_start;
      }
      beyond_reference += ds * stopping_slope;
      stage_.energy_reference(k) = beyond_reference;
    }
    stage_.energy_min(k) = beyond ? -infinity<Scalar>() : Scalar(0);
    stage_.energy_accel_gain(k) = beyond && ahead >= 0 ? ds - ahead : Scalar(0);
    // Else a path limit that changes at d into the stage bounds the energy there, E_k + d a_k,
    // by the lower of the two limits, as the stop point does: bounding the nodes alone, the
    // vehicle would approach a lower limit geometrically inside the limited stretch (the nodes
    // move with it) and pass a higher one's start too fast.
    const Scalar d = beyond ? Scalar(-1) : limit_change(s0 + Scalar(k) * ds, ds);
    if (d >= 0) {
      const Scalar before = std::min(vc, path_.speed_limit(s0 + Scalar(k) * ds));
      stage_.energy_accel_gain(k) = ds - d;
      stage_.energy_max(k) = std::min(profile_(k + 1), Scalar(0.5) * before * before);
    }
  }
}

// Where within the stage [s, s + ds) the path's speed limit changes (the waypoint whose limit
// starts there), as the distance from s; -1 when it does not.
template <typename Scalar>
Scalar MpcController<Scalar>::limit_change(Scalar s, Scalar ds) const {
  if (!path_.has_speed_limits() || path_.speed_limit(s + ds) == path_.speed_limit(s))
    return Scalar(-1);
  Scalar d = path_.waypoint_s(path_.segment_index(s + ds)) - path_.wrap_s(s);
  if (path_.closed() && d < 0) d += path_.length();
  return d >= 0 && d < ds ? d : Scalar(-1);
}

// How far [m] along the path the body's front corners reach ahead of the rear axle at the start
// of the plan (docs/formulation.md §12, "Body constraints": each corner's foot on the osculating
// circle): on a curve the inner corner reaches further than length - rear_overhang (2 cm on a
// 2 m radius for the 1:10 car), and a stop point from the centre line alone would let it touch.
template <typename Scalar>
Scalar MpcController<Scalar>::front_reach() const {
  const FrenetState<Scalar>& x = result_.predicted_start;
  const std::size_t per_side = body_points_.size() / 2;
  Scalar reach = vehicle_.length - vehicle_.rear_overhang;
  for (const std::size_t i : {per_side - 1, 2 * per_side - 1})
    reach = std::max(reach, body_point_offset(path_, x, body_points_[i]).s - x.s);
  return reach;
}

// Distance [m] from s_0 to where the rear axle must stand still, as far as it is known before
// the corridor: the body's front kStopTolerance before the nearest obstacle (group) that closes
// the road (CorridorPlanner::distance_to_blockage(), exact in space), or before the obstacle
// that an earlier plan of this step or of a step since the obstacles were set would have met
// (overlap_stop_s_). +inf when nothing stops the vehicle. docs/formulation.md §17, "Safe stop".
template <typename Scalar>
Scalar MpcController<Scalar>::known_stop_distance(Scalar ds) const {
  const Scalar s0 = result_.predicted_start.s;
  const Scalar front = front_reach_;
  const Scalar reach = Scalar(profile_.size() - 1) * ds + front;
  Scalar d = planner_.distance_to_blockage(s0, reach) - front - Scalar(kStopTolerance);
  if (std::isfinite(overlap_stop_s_)) d = std::min(d, latched_distance(overlap_stop_s_, s0));
  return d;
}

// Arc length [m] from s0 to a stop point latched at arc length s: on a closed path it is ahead
// by less than 3/4 lap or behind by less than 1/4.
template <typename Scalar>
Scalar MpcController<Scalar>::latched_distance(Scalar s, Scalar s0) const {
  const Scalar d = s - s0;
  if (!path_.closed()) return d;
  const Scalar quarter = path_.length() / 4;
  return path_.wrap_s(d + quarter) - quarter;
}

// The stop distance of this step (after the corridor): known_stop_distance(), and the stages' own
// corridor when it closes (obstacles closing it together that the groups of
// ObstacleInterval::closes_road do not catch, e.g. staggered in s): the last node before the first
// closed stage, remembered in arc length while the closure lasts, so that the stop point does not
// move with the stage grid.
template <typename Scalar>
Scalar MpcController<Scalar>::stop_distance(Scalar ds) {
  const Scalar s0 = result_.predicted_start.s;
  const Scalar d = stop_ahead_;
  if (first_closed_ < 0) {
    closure_s_ = infinity<Scalar>();
    return d;
  }
  Scalar latched = latched_distance(closure_s_, s0);
  const Scalar now = Scalar(first_closed_) * ds;
  // The grid's estimate lies within two stages before the closure: a later one means the
  // closure moved away.
  if (!(latched <= now) || now - latched > Scalar(2) * ds) {
    latched = now;
    closure_s_ = s0 + now;
  }
  return std::min(d, latched);
}

// The order of preference of docs/formulation.md §17, "Safe stop": a plan that passes with the
// body clear, else one that stops before the obstacle, else emergency braking. When this step's
// plan overlaps an obstacle (a body row violated by more than the safety margin, before any stop
// point), the stop point lies where the body's front meets the nearest obstacle with a side at
// that stage (at the stage's start when only the road bounds it). A stop there that braking at
// max_decel can make is latched (set_obstacles() forgets it) and true asks for a second solve.
// Else no stop exists: plan_overlap_ keeps this plan, whose corridor slack keeps the overlap
// least, for emergency(); a pass may still open as the horizon moves on (a short horizon sees
// only the start of a swerve), which clears it.
template <typename Scalar>
bool MpcController<Scalar>::latch_stop_before_overlap(const QpResult<Scalar>& qr, Scalar ds) {
  plan_overlap_ = false;
  if (!qr.x.allFinite() || std::isfinite(overlap_stop_s_)) return false;
  condenser_.predict(qr.x, plan_states_);  // apply() predicts again from the final solution
  const Index n = settings_.horizon, rows = stage_.body_bound.rows();
  const Scalar s0 = result_.predicted_start.s, limit = settings_.safety_margin + kOverlapTolerance;
  const Scalar front = front_reach_;
  for (Index k = 0; k < n && stop_ahead_ - Scalar(k) * ds >= ds; ++k) {
    Scalar worst = 0;
    for (Index p = 0; p < rows; ++p)
      worst = std::max(worst, stage_.body_violation(p, k, plan_states_(0, k), plan_states_(1, k)));
    if (!(worst > limit)) continue;
    const Scalar node = s0 + Scalar(k + 1) * ds;
    const Scalar to_obstacle =
        planner_.distance_to_bounding(s0, node - vehicle_.rear_overhang - ds, node + front + ds);
    const Scalar d =
        std::isfinite(to_obstacle) ? to_obstacle - front - Scalar(kStopTolerance) : Scalar(k) * ds;
    if (!stop_possible(d)) {
      // No stop: emergency braking. Braking in lane meets the obstacle at v^2 - 2 a d_contact;
      // where that is faster than braking over the vehicle's width would stop from, the plan's
      // swerve steers (a pass may yet open: a short horizon sees only the start of it); else the
      // stop plan's, in lane: yawing towards a box that cannot be cleared brings the body's front
      // corner nearer and the impact faster.
      plan_overlap_ = true;
      const Scalar contact = d + Scalar(kStopTolerance) + settings_.safety_margin;
      const Scalar a = vehicle_.max_decel;
      if (speed_ * speed_ - Scalar(2) * a * std::max(contact, Scalar(0)) >
          Scalar(2) * a * vehicle_.width)
        return false;
    }
    overlap_stop_s_ = s0 + d;
    return true;
  }
  return false;
}

// The lateral-acceleration rows (docs/formulation.md §17, "Lateral acceleration"). The limit
// 2 E t / l <= a_max (t = tan delta >= 0) is the region below the hyperbola E t = a_max l / 2,
// and the tangent of the hyperbola at any of its points (E_i, t_i) lies inside that region:
// (2 t_i / l) E + (2 E_i / l) t <= 2 a_max is a conservative linear row that still trades speed
// for steering (its mirror bounds -a_max). E_i is the energy the plan is expected to have at the
// stage, the previous plan's (moving) or the profile as reached from the measured speed within
// the acceleration limits (fixed), floored where t_i would exceed tan(max_steer); t is linearised
// about the plan's wheel angle (moving) or the path's steady-state steering (fixed).
template <typename Scalar>
void MpcController<Scalar>::linearise_lateral_accel(Scalar ds) {
  const Index n = settings_.horizon;
  const Scalar a = vehicle_.max_lat_accel, l = vehicle_.wheelbase;
  if (!std::isfinite(a)) return;  // no limit: the rows stay 0 with infinite bounds
  const bool about_plan = settings_.linearisation == Linearisation::moving && have_plan_;
  const Index energy = condenser_.steering_index() - 1;
  const Index wheel = model_.models_actuator() ? 2 : condenser_.steering_index();
  const Scalar on_limit = a * l / 2;  // E t on the hyperbola
  const Scalar e_floor = on_limit / std::tan(vehicle_.max_steer);
  const Scalar e0 = Scalar(0.5) * speed_ * speed_;
  for (Index k = 0; k < n; ++k) {
    const Scalar reach = Scalar(k + 1) * ds;
    const Scalar expected =
        about_plan ? planned(energy, k)
                   : std::max(std::min(profile_(k + 1), e0 + vehicle_.max_accel * reach),
                              e0 - vehicle_.max_decel * reach);
    const Scalar d = about_plan ? planned(wheel, k) : model_.steady_state_steering(kappa_(k));
    const Scalar e_i = std::max(expected, e_floor), t_i = on_limit / e_i;
    const Scalar t = std::tan(d), slope = Scalar(1) + t * t;  // tan(delta) ~ t + slope (delta - d)
    const Scalar base = Scalar(2) * e_i * (t - slope * d) / l;
    stage_.lat_gain_wheel(k) = Scalar(2) * e_i * slope / l;
    stage_.lat_upper_gain_energy(k) = Scalar(2) * t_i / l;
    stage_.lat_upper_constant(k) = base - a;
    stage_.lat_lower_gain_energy(k) = -Scalar(2) * t_i / l;
    stage_.lat_lower_constant(k) = base + a;
  }
}

// The corridor (docs/formulation.md §12), the steering reference, the condensed QP (§10, §13)
// and, with warm_shift, the warm start (§14; a second solve in the same step starts from the
// first one's working set instead). Returns the QpUpdate mask of what changed since the last QP.
template <typename Scalar>
std::uint32_t MpcController<Scalar>::build_qp(Scalar ds, bool warm_shift) {
  const Index n = settings_.horizon;
  const FrenetState<Scalar>& start = result_.predicted_start;
  if (longitudinal_) {
    front_reach_ = front_reach();
    stop_ahead_ = known_stop_distance(ds);
  }
  constrain_body(ds);
  for (Index k = 0; k < n; ++k) {
    // An atan per stage unless the curvature repeats (a straight or circular stretch).
    const bool repeats = k > 0 && kappa_(k) == kappa_(k - 1);
    stage_.steer_reference(k) = !settings_.steer_reference_from_curvature ? Scalar(0)
                                : repeats ? stage_.steer_reference(k - 1)
                                          : model_.steady_state_steering(kappa_(k));
  }
  // xa0 = (e_y, e_psi, [wheel angle,] [E,] u_prev[, a_prev]); u_prev is within +/- max_steer.
  typename Condenser<Scalar>::AugmentedVector xa0(condenser_.augmented_size());
  xa0(0) = start.e_y;
  xa0(1) = start.e_psi;
  if (model_.models_actuator()) xa0(2) = start_wheel_;
  const Index steer = condenser_.steering_index();
  xa0(steer) = last_command_;
  if (longitudinal_) {
    speed_profile(ds);
    linearise_lateral_accel(ds);
    xa0(steer - 1) = Scalar(0.5) * speed_ * speed_;
    xa0(steer + 1) = last_accel_;
  }
  const std::uint32_t mask = condenser_.condense(longitudinal_ ? full_sequence_ : sequence_, xa0,
                                                 stage_, settings_.weights, qp_);
  if (have_plan_ && warm_shift) shift_working_set();
  return mask;
}

// The status table of docs/formulation.md §15, step 6: this QP's solution when it is usable,
// else the fallback ladder (the previous plan shifted, then hold).
template <typename Scalar>
const StepResult<Scalar>& MpcController<Scalar>::use_solution(const QpResult<Scalar>& qr,
                                                              Clock::time_point t0) {
  const Index n = settings_.horizon;
  const bool finite = qr.x.allFinite();
  ControllerStatus status;
  if (qr.status == QpStatus::optimal && finite) {
    status = ControllerStatus::optimal;
  } else if ((qr.status == QpStatus::iteration_limit || qr.status == QpStatus::time_limit ||
              qr.status == QpStatus::cycling) &&
             finite && qr.primal_residual <= settings_.relaxed_threshold) {
    // A stopped solve's last iterate (cycling is reported apart since issue 12, but is the same
    // kind of iterate): used when it is feasible to within relaxed_threshold.
    status = ControllerStatus::suboptimal;
  } else if (have_plan_ && plan_age_ + 1 < n) {
    // Fallback 2: the previous plan, shifted; re-predicted with this step's model. The solver
    // keeps the working set it reached, so the next step continues from there.
    const OcpLayout& layout = condenser_.layout();
    for (Index i = 0; i < layout.inputs_per_stage(); ++i) {
      for (Index k = 0; k + 1 < n; ++k)
        plan_z_(layout.increment(k, i)) = plan_z_(layout.increment(k + 1, i));
      plan_z_(layout.increment(n - 1, i)) = Scalar(0);
    }
    ++plan_age_;
    return apply(plan_z_, ControllerStatus::fallback_shifted, t0, false);
  } else {
    // Fallback 3: centre the steering on the path's steady state, within the rate limit, so that
    // a solver that keeps failing does not leave the wheels locked at a large angle.
    return command(stage_.steer_reference(0) - last_command_, -vehicle_.max_decel,
                   ControllerStatus::fallback_hold, t0);
  }
  plan_z_ = qr.x;
  plan_age_ = 0;
  return apply(plan_z_, status, t0, true);
}

// Warm start: the working set of the last solve moved one stage earlier in every group
// (docs/formulation.md §15, step 5; §14, "Warm start").
template <typename Scalar>
void MpcController<Scalar>::shift_working_set() {
  condenser_.layout().shift_working_set(solver_.working_set(), shifted_ws_);
  solver_.set_working_set(shifted_ws_);
}

// Applies the first increment of z (clamped to the hard limits) and fills the prediction.
template <typename Scalar>
const StepResult<Scalar>& MpcController<Scalar>::apply(const VectorX<Scalar>& z,
                                                       ControllerStatus status,
                                                       Clock::time_point t0, bool fresh) {
  StepResult<Scalar>& r = result_;
  const OcpLayout& layout = condenser_.layout();
  condenser_.predict(z, plan_states_);
  r.max_slack = z.tail(layout.num_slacks()).maxCoeff();
  for (Index k = 0; k < settings_.horizon; ++k) {
    const Scalar v = condenser_.stage_violation(plan_states_, stage_, k);
    r.stage_violation(k) = v;
    if (v > settings_.relaxed_threshold) {
      ++r.relaxed_stages;
      if (r.first_relaxed_stage < 0) r.first_relaxed_stage = k;
    }
  }
  if (fresh && status == ControllerStatus::optimal && r.max_slack > settings_.relaxed_threshold)
    status = ControllerStatus::relaxed;
  have_plan_ = true;
  plan_s0_ = r.predicted_start.s;
  fill_prediction();
  if (!longitudinal_) return command(z(layout.increment(0)), Scalar(0), status, t0);
  // Stopped: at standstill with the stop point at most a stage ahead (a vehicle at rest far
  // before a closed road is about to drive up to it).
  const bool stop = stop_planned_;
  const Scalar standstill = settings_.longitudinal.standstill_speed;
  const bool standing = speed_ <= standstill && stop_near_;
  r.motion =
      !stop ? MotionStatus::driving : (standing ? MotionStatus::stopped : MotionStatus::stopping);
  // Stopped, the vehicle holds its brake: the stop row of a stage that begins at the stop point
  // no longer reaches the acceleration, and a plan at rest would creep on.
  const Scalar accel = standing ? -vehicle_.max_decel : last_accel_ + z(layout.increment(0, 1));
  if (!emergency()) return command(z(layout.increment(0)), accel, status, t0);
  // The plan's steering (the swerve, or the stop plan's in lane: latch_stop_before_overlap())
  // with the acceleration at -max_decel; the prediction's speed is that braking's.
  r.motion = speed_ <= standstill ? MotionStatus::stopped : MotionStatus::stopping;
  for (Index k = 0; k < settings_.horizon; ++k)
    r.predicted_speed(k) = std::sqrt(std::max(
        speed_ * speed_ - Scalar(2) * vehicle_.max_decel * Scalar(k + 1) * r.ds, Scalar(0)));
  return command(z(layout.increment(0)), -vehicle_.max_decel, ControllerStatus::emergency_braking,
                 t0);
}

// Emergency braking (docs/formulation.md §17, "Safe stop"): the stop point is nearer than the
// braking distance at max_decel (stop_possible()), or the plan meets an obstacle that no stop
// avoids (plan_overlap_): no plan stops before it. Braking at max_decel keeps E_0 - max_decel
// d_stop as it is, so this holds until standstill unless a pass opens; at standstill past the
// stop point (the body at or in the obstacle) it holds the brake.
template <typename Scalar>
bool MpcController<Scalar>::emergency() const {
  return plan_overlap_ || (std::isfinite(d_stop_) && !stop_possible(d_stop_));
}

// True when braking at max_decel stops the rear axle within `d` [m] plus kStopTolerance and
// kStopIntoMargin of the safety margin: the body's front then stops before the real obstacle
// with half the margin to spare (the stop row is soft, so a stop into the margin brakes at
// max_decel and is `relaxed`, not an emergency).
template <typename Scalar>
bool MpcController<Scalar>::stop_possible(Scalar d) const {
  const Scalar e0 = Scalar(0.5) * speed_ * speed_;
  return e0 <= vehicle_.max_decel *
                   (d + Scalar(kStopTolerance) + kStopIntoMargin * settings_.safety_margin);
}

// The plan in path and world coordinates, and its corridor, for the caller.
template <typename Scalar>
void MpcController<Scalar>::fill_prediction() {
  StepResult<Scalar>& r = result_;
  const Scalar s0 = r.predicted_start.s;
  const Index steer = condenser_.steering_index();
  const Index wheel = model_.models_actuator() ? 2 : steer;
  for (Index k = 0; k < settings_.horizon; ++k) {
    const Scalar s = s0 + Scalar(k + 1) * r.ds;
    r.predicted_s(k) = s;
    r.predicted_frenet.col(k) << plan_states_(0, k), plan_states_(1, k), plan_states_(steer, k);
    r.predicted_wheel_angle(k) = plan_states_(wheel, k);
    const Pose2<Scalar> p =
        frenet_to_pose(path_, FrenetState<Scalar>{s, plan_states_(0, k), plan_states_(1, k)});
    r.predicted_world.col(k) << p.x, p.y, p.yaw;
    if (longitudinal_) {
      const Scalar e = plan_states_(steer - 1, k);
      r.predicted_speed(k) = std::sqrt(Scalar(2) * std::max(e, Scalar(0)));
      r.speed_limit(k) = std::sqrt(Scalar(2) * profile_(k + 1));
    } else {
      r.predicted_speed(k) = speed_;
    }
  }
  r.body_bound = stage_.body_bound;
  const Index p = settings_.body_points_per_side;
  r.corridor_lower = stage_.body_bound.topRows(p).colwise().maxCoeff().transpose();
  r.corridor_upper = stage_.body_bound.bottomRows(p).colwise().minCoeff().transpose();
}

// Saturates u_prev + du to the rate and steering limits; never lets a NaN through
// (docs/formulation.md §15, step 7).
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
  acting_command_ = u;  // what the actuator acts on until the next step
  if (delay_buffer_.size() > 0) {
    acting_command_ = delay_buffer_(0);
    for (Index j = 0; j + 1 < delay_buffer_.size(); ++j) delay_buffer_(j) = delay_buffer_(j + 1);
    delay_buffer_(delay_buffer_.size() - 1) = u;
  }
  wheel_moved_ = true;
  r.time_total_us = micros(Clock::now() - t0);
  return r;
}

}  // namespace pathmpc

#ifdef PATHMPC_EXTERN_TEMPLATES
// Compiled once, in the file that expands PATHMPC_INSTANTIATE (instantiate.hpp).
extern template class pathmpc::MpcController<double>;
extern template class pathmpc::MpcController<float>;
#endif
