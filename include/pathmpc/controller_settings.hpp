// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file controller_settings.hpp
/// What the controller is configured with besides the vehicle and the path: ControllerSettings
/// and the LongitudinalSettings it nests (docs/formulation.md §1 lists where each setting acts).

#include <pathmpc/condense.hpp>
#include <pathmpc/detail/validate.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/limits.hpp>
#include <pathmpc/obstacles.hpp>
#include <pathmpc/qp/settings.hpp>

namespace pathmpc {
/// Fixed values of the controller's step that are not settings, each with the reason for its
/// value (as QpScaleFreeDefaults for the QP solver).
struct ControllerConstants {
  /// Substeps of the actuator model per sample time when the wheel angle is estimated from the
  /// commands (docs/formulation.md §9): the simulator's plant integrates on as many.
  static constexpr int wheel_estimate_substeps = 10;
  /// [m] the body's front stops this far before an obstacle's inflated start (the safety
  /// margin): the stop row is exact within a stage (docs/formulation.md §17, "Safe stop"), so the
  /// tolerance only covers the plant's rounding of the last centimetres, whatever the stage
  /// length; a stop that would pass it at max_decel is impossible (emergency_braking).
  static constexpr double stop_tolerance = 0.005;
  /// [m] a predicted body row violated by more than the safety margin plus this overlaps the
  /// real obstacle: the plan drives into it (LongitudinalPlanner::latch_stop_before_overlap()).
  static constexpr double overlap_tolerance = 0.001;
  /// A stop may use this share of the safety margin: braking at max_decel is judged against the
  /// obstacle's start inflated by the rest of it.
  static constexpr double stop_into_margin = 0.5;
  /// A closure of the stages' corridor latched in arc length stays latched while the grid's
  /// estimate of it lies at most this many stages before the latched point (the grid rounds it
  /// down by up to a stage); a later estimate means the closure moved away.
  static constexpr int closure_latch_stages = 2;
  /// Working-set changes per step of the controller's QP solves by default: about 20x what a
  /// warm-started step needs at Np = 25, and room for a cold start at Np = 100 to finish (a
  /// starved solve keeps its working set, so the next step continues where it stopped).
  static constexpr int qp_max_iterations = 500;
};

/// Longitudinal control: the acceleration as a second input of the same QP (docs/formulation.md
/// §17). Off by default: the speed is then the measured one, held constant over the horizon (the
/// thesis's controller).
template <typename Scalar>
struct LongitudinalSettings {
  bool enabled{false};  ///< decide the acceleration too
  /// v_c [m/s] > 0: the desired (cruise) speed, and the speed weight's scale
  Scalar cruise_speed{Scalar(1)};
  /// ds [m] >= 0: the stages' fixed spacing; 0: cruise_speed x sample_time. The horizon is N ds
  /// long whatever the speed, so a stop ahead stays where it is on the stage grid.
  Scalar stage_length{Scalar(0)};
  /// [m/s^2] >= 0: the most the acceleration command changes per stage; 0: no limit of its own
  /// (max_accel + max_decel)
  Scalar max_accel_increment{Scalar(0)};
  /// [m/s] >= 0: at or below this speed, with a stop planned, the motion status is `stopped`
  Scalar standstill_speed{Scalar(0.02)};

  /// Throws std::invalid_argument naming the first bad field and its value.
  void validate() const {
    const char* owner = "LongitudinalSettings";
    detail::require_positive(owner, "cruise_speed", double(cruise_speed));
    detail::require_non_negative(owner, "stage_length", double(stage_length));
    detail::require_non_negative(owner, "max_accel_increment", double(max_accel_increment));
    detail::require_non_negative(owner, "standstill_speed", double(standstill_speed));
  }
};

/// Everything the controller needs besides the vehicle and the path. Defaults: the thesis's
/// reference scenario (Ts 0.05 s, Np 25, its weights, du_max = pi/60, fixed point, Euler).
template <typename Scalar>
struct ControllerSettings {
  Scalar sample_time{Scalar(0.05)};  ///< Ts [s], finite and >= limits::min_sample_time (1 ms)
  Index horizon{25};                 ///< Np, number of stages, 1..limits::max_horizon (100)
  CostWeights<Scalar> weights{};     ///< Q1, Q2, Q4, R, terminal and slack weights
  /// du_max [rad] per step, hard, > 0. With the actuator lag modelled (vehicle
  /// steer_time_constant > 0) the controller uses min(du_max, max_steer_rate Ts): the predicted
  /// wheel then never turns faster than the actuator can (docs/formulation.md §9).
  Scalar max_steer_increment{pi<Scalar>() / Scalar(60)};
  /// Where each stage is linearised; moving uses fixed while there is no plan (the first step,
  /// after reset()).
  Linearisation linearisation{Linearisation::fixed};
  /// How each stage is discretised over ds; exact also takes a stage's curvature at its middle
  /// (s + ds/2) instead of its start.
  Discretisation discretisation{Discretisation::euler};
  Scalar safety_margin{Scalar(0)};  ///< [m] the body's distance to keep from every obstacle
  /// Points constrained along each long side of the body (>= 2; 2: the corners only). An obstacle
  /// bounds the points next to the part of the side beside it, so with spacing h = length / (P -
  /// 1) the corridor is conservative by up to h |sin e_psi| (docs/formulation.md §12, "Body
  /// constraints"); each point adds 2 N rows to the QP. At most limits::max_body_points_per_side
  /// (10).
  Index body_points_per_side{3};
  /// input delay [samples] compensated by prediction, 0..limits::max_delay_steps (100)
  Index delay_steps{0};
  /// [m/s] > 0: without longitudinal control step() refuses speeds below this (ds = v Ts -> 0);
  /// with it, the smallest speed the actuator lag's time per stage is computed at (at rest the
  /// wheel reaches its command within a stage)
  Scalar min_speed{Scalar(0.05)};
  bool steer_reference_from_curvature{true};  ///< Q4 penalises u - atan(l kappa), not u
  Scalar relaxed_threshold{Scalar(1e-4)};     ///< [m or rad] a slack above this marks "relaxed"
  /// obstacles storable without reallocation, 0..limits::max_obstacles (1000)
  Index max_obstacles{64};
  /// Projection of the measured pose; farther than projection.max_distance from the path,
  /// step() returns projection_failed.
  ProjectionSettings<Scalar> projection{};
  /// The corridor planner's settings: road edges (road_left/right, the path's widths), the
  /// side-selection cost, obstacle relevance and matching (docs/formulation.md §12).
  CorridorSettings<Scalar> corridor{};
  /// Settings of the active-set QP solver (max_iterations: 500, set by the constructor; in a
  /// controller at most limits::max_controller_qp_iterations, 1000, per step).
  QpSettings<Scalar> qp{};
  /// Longitudinal control (off: constant speed, the thesis's controller).
  LongitudinalSettings<Scalar> longitudinal{};

  /// The stages' spacing [m] with longitudinal control: stage_length, or cruise_speed Ts.
  Scalar stage_length() const {
    return longitudinal.stage_length > 0 ? longitudinal.stage_length
                                         : longitudinal.cruise_speed * sample_time;
  }

  /// Bounded work per step: ControllerConstants::qp_max_iterations.
  ControllerSettings() { qp.max_iterations = ControllerConstants::qp_max_iterations; }

  /// Throws std::invalid_argument naming the first bad field and its value.
  void validate() const {
    using detail::require;
    const char* owner = "ControllerSettings";
    detail::require_positive(owner, "sample_time", double(sample_time));
    require(double(sample_time) >= limits::min_sample_time, owner, "sample_time",
            double(sample_time), ">= 0.001 (limits::min_sample_time)");
    require(horizon >= 1, owner, "horizon", double(horizon), ">= 1");
    detail::require_at_most(owner, "horizon", double(horizon), double(limits::max_horizon));
    detail::require_positive(owner, "max_steer_increment", double(max_steer_increment));
    detail::require_non_negative(owner, "safety_margin", double(safety_margin));
    require(delay_steps >= 0, owner, "delay_steps", double(delay_steps), ">= 0");
    detail::require_at_most(owner, "delay_steps", double(delay_steps),
                            double(limits::max_delay_steps));
    require(body_points_per_side >= 2, owner, "body_points_per_side", double(body_points_per_side),
            ">= 2");
    detail::require_at_most(owner, "body_points_per_side", double(body_points_per_side),
                            double(limits::max_body_points_per_side));
    detail::require_positive(owner, "min_speed", double(min_speed));
    require(relaxed_threshold >= 0, owner, "relaxed_threshold", double(relaxed_threshold), ">= 0");
    require(max_obstacles >= 0, owner, "max_obstacles", double(max_obstacles), ">= 0");
    detail::require_at_most(owner, "max_obstacles", double(max_obstacles),
                            double(limits::max_obstacles));
    weights.validate();
    corridor.validate();
    projection.validate();
    qp.validate();
    detail::require_at_most("ControllerSettings.qp", "max_iterations", double(qp.max_iterations),
                            double(limits::max_controller_qp_iterations));
    longitudinal.validate();
  }
};

}  // namespace pathmpc
