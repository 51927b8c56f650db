// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file controller_settings.hpp
/// What the controller is configured with besides the vehicle and the path: ControllerSettings
/// and the LongitudinalSettings and DisturbanceSettings it nests (docs/formulation.md §1 lists
/// where each setting acts).

#include <pathmpc/condense.hpp>
#include <pathmpc/detail/validate.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/disturbance.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/limits.hpp>
#include <pathmpc/obstacles.hpp>
#include <pathmpc/qp/settings.hpp>
#include <pathmpc/settings_table.hpp>
#include <pathmpc/single_track_model.hpp>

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
  /// The stop before a road closure reads the closure's face (ObstacleInterval::near_face) in
  /// the lane of the body's front edge (at s_0 and on the path there) widened by this share of
  /// the vehicle's width on each side (CorridorPlanner::gap_to_blockage()), for the body's small
  /// sideways motion while it stops in lane (a few millimetres in the Monte Carlo classes): on a
  /// curve a straight face's far ends lie nearer in arc length than its part ahead (up to 7 cm
  /// on the Monte Carlo roads), and a stop from them would come short; a closure's box beside
  /// the lane but within the widening stops the body as if it were ahead.
  static constexpr double stop_band_widening = 0.05;
  /// A closure of the stages' corridor latched in arc length stays latched while the grid's
  /// estimate of it lies at most this many stages before the latched point (the grid rounds it
  /// down by up to a stage); a later estimate means the closure moved away.
  static constexpr int closure_latch_stages = 2;
  /// Working-set changes per step of the controller's QP solves by default: about 20x what a
  /// warm-started step needs at Np = 25, and room for a cold start at Np = 100 to finish (a
  /// starved solve keeps its working set, so the next step continues where it stopped).
  static constexpr int qp_max_iterations = 500;
  /// The disturbance estimator rejects a measurement whose normalised innovation squared exceeds
  /// this (a 5-sigma jump of the pose: a chi-square with 2 degrees of freedom exceeds it with
  /// probability 4e-6), e.g. a relocalisation, which no constant disturbance explains
  /// (docs/formulation.md §20).
  static constexpr double disturbance_gate = 25;
  /// [s] the disturbance estimate stays frozen this long after the steering command last changed
  /// faster than DisturbanceSettings::steady_steer_rate: the transients of an undeclared lag or
  /// delay (up to about 0.1 s each in the Monte Carlo classes) have then died out.
  static constexpr double disturbance_calm_time = 0.5;
};

/// Longitudinal control: the acceleration as a second input of the same QP (docs/formulation.md
/// §17). Off by default: the speed is then the measured one, held constant over the horizon (the
/// thesis's controller). Each field's rule: settings_table().
template <typename Scalar>
struct LongitudinalSettings {
  bool enabled{false};  ///< decide the acceleration too
  /// v_c [m/s]: the desired (cruise) speed, and the speed weight's scale
  Scalar cruise_speed{Scalar(1)};
  /// ds [m]: the stages' fixed spacing; 0: cruise_speed x sample_time. The horizon is N ds long
  /// whatever the speed, so a stop ahead stays where it is on the stage grid.
  Scalar stage_length{Scalar(0)};
  /// [m/s^2]: the most the acceleration command changes per stage; 0: no limit of its own
  /// (max_accel + max_decel)
  Scalar max_accel_increment{Scalar(0)};
  /// [m/s]: at or below this speed, with a stop planned, the motion status is `stopped`
  Scalar standstill_speed{Scalar(0.02)};
  /// The share of max_lat_accel that the speed profile leaves free: it plans the corners at
  /// (1 - lateral_headroom) max_lat_accel, while the lateral rows bound max_lat_accel, so that
  /// steering remains to correct an error in a corner (docs/formulation.md §17-18)
  Scalar lateral_headroom{Scalar(0)};
  /// Plan the speed within the friction ellipse: the profile's lateral acceleration at most
  /// mu g (1 - friction_margin) (mu: VehicleParameters::friction) and its braking into each node
  /// at most what the grip leaves beside the lateral acceleration there (docs/formulation.md §17,
  /// "Speed profile"); the acceleration's hard bounds stay max_accel and max_decel
  bool friction_limit{false};
  /// The share of the grip mu g the friction ellipse keeps in reserve
  Scalar friction_margin{Scalar(0.1)};

  /// The table of these fields: name, unit, rule, meaning (settings_table.hpp).
  static auto settings_table() {
    using L = LongitudinalSettings;
    return make_settings_table(
        "LongitudinalSettings", setting("enabled", &L::enabled, "decide the acceleration too"),
        setting("cruise_speed", &L::cruise_speed, Unit::metre_per_second, Rule::positive(),
                "v_c, the desired (cruise) speed, and the speed weight's scale"),
        setting("stage_length", &L::stage_length, Unit::metre,
                Rule::non_negative().note("0: cruise_speed x sample_time"),
                "ds, the stages' fixed spacing (the horizon is N ds long whatever the speed)"),
        setting("max_accel_increment", &L::max_accel_increment, Unit::metre_per_second2,
                Rule::non_negative().note("0: max_accel + max_decel"),
                "the most the acceleration command changes per stage"),
        setting("standstill_speed", &L::standstill_speed, Unit::metre_per_second,
                Rule::non_negative(),
                "at or below this speed, with a stop planned, the motion status is stopped"),
        setting("lateral_headroom", &L::lateral_headroom, Unit::none,
                Rule().finite().at_least(0).below(1),
                "the share of max_lat_accel the speed profile leaves free in the corners (the "
                "lateral rows still bound max_lat_accel)"),
        setting("friction_limit", &L::friction_limit,
                "plan the speed within the friction ellipse at mu g (1 - friction_margin): the "
                "corners' lateral acceleration and the braking into them"),
        setting("friction_margin", &L::friction_margin, Unit::none,
                Rule().finite().at_least(0).below(1),
                "the share of the grip mu g the friction ellipse keeps in reserve"));
  }

  /// Throws std::invalid_argument (SettingError) naming the first bad field and its value.
  void validate() const { validate_fields(*this, settings_table()); }
};

/// Offset-free tracking: the steering offset and the lateral drift (Disturbance) estimated by a
/// Kalman filter from the measured poses and predicted with (docs/formulation.md §20). Off by
/// default. The filter's tuning is the random walks it allows the disturbances and the noise of
/// the measured pose; each field's rule: settings_table().
template <typename Scalar>
struct DisturbanceSettings {
  bool enabled{false};  ///< estimate the disturbances and predict with them
  /// [rad/s] the standard deviation of the steering offset's change over one second (the random
  /// walk the filter allows it: larger follows a change sooner, with more noise)
  Scalar steer_offset_rate{Scalar(0.005)};
  /// [rad/s] as steer_offset_rate, for the lateral drift
  Scalar lateral_drift_rate{Scalar(0.005)};
  /// [m] the standard deviation of the measured lateral offset e_y (the pose's position noise)
  Scalar position_noise{Scalar(0.01)};
  /// [rad] the standard deviation of the measured heading error e_psi (the pose's yaw noise)
  Scalar heading_noise{Scalar(0.01)};
  /// [rad] the steering offset's bound: an estimate beyond it is clamped (and reported)
  Scalar max_steer_offset{Scalar(0.1)};
  /// [rad] the lateral drift's bound: an estimate beyond it is clamped (and reported)
  Scalar max_lateral_drift{Scalar(0.1)};
  /// [m/s] below this speed the estimate is frozen: the pose then hardly depends on the
  /// disturbances, and a standing vehicle's pose not at all
  Scalar min_speed{Scalar(0.2)};
  /// [rad/s] the estimate is frozen while the steering command changes faster than this, and for
  /// ControllerConstants::disturbance_calm_time after: a manoeuvre's errors of the model (an
  /// unmodelled lag or delay) are no constant disturbance, and learning them as one makes them
  /// worse (docs/formulation.md §20)
  Scalar steady_steer_rate{Scalar(0.25)};

  /// The table of these fields: name, unit, rule, meaning (settings_table.hpp).
  static auto settings_table() {
    using D = DisturbanceSettings;
    return make_settings_table(
        "DisturbanceSettings",
        setting("enabled", &D::enabled,
                "estimate the steering offset and the lateral drift and predict with them"),
        setting("steer_offset_rate", &D::steer_offset_rate, Unit::radian_per_second,
                Rule::positive(),
                "the standard deviation of the steering offset's change over one second"),
        setting("lateral_drift_rate", &D::lateral_drift_rate, Unit::radian_per_second,
                Rule::positive(),
                "the standard deviation of the lateral drift's change over one second"),
        setting("position_noise", &D::position_noise, Unit::metre, Rule::positive(),
                "the standard deviation of the measured lateral offset"),
        setting("heading_noise", &D::heading_noise, Unit::radian, Rule::positive(),
                "the standard deviation of the measured heading error"),
        setting("max_steer_offset", &D::max_steer_offset, Unit::radian,
                Rule::positive().at_most(0.5),
                "the steering offset's bound (an estimate beyond it is clamped)"),
        setting("max_lateral_drift", &D::max_lateral_drift, Unit::radian,
                Rule::positive().at_most(0.5),
                "the lateral drift's bound (an estimate beyond it is clamped)"),
        setting("min_speed", &D::min_speed, Unit::metre_per_second, Rule::positive(),
                "below this speed the estimate is frozen"),
        setting("steady_steer_rate", &D::steady_steer_rate, Unit::radian_per_second,
                Rule::positive(),
                "the estimate is frozen while the steering command changes faster than this (and "
                "for ControllerConstants::disturbance_calm_time after)"));
  }

  /// Throws std::invalid_argument (SettingError) naming the first bad field and its value.
  void validate() const { validate_fields(*this, settings_table()); }
};

/// Everything the controller needs besides the vehicle and the path. Defaults: the thesis's
/// reference scenario (Ts 0.05 s, Np 25, its weights, max_steer_increment pi/60, fixed point,
/// Euler). Each field's unit, rule (the bounds of limits.hpp) and meaning: settings_table().
template <typename Scalar>
struct ControllerSettings {
  Scalar sample_time{Scalar(0.05)};  ///< Ts [s]
  Index horizon{25};                 ///< Np, number of stages
  CostWeights<Scalar> weights{};     ///< Q1, Q2, Q4, R, terminal and slack weights
  /// du_max [rad] per step, hard. With the actuator lag modelled (vehicle
  /// steer_time_constant > 0) the controller uses min(du_max, max_steer_rate Ts): the predicted
  /// wheel then never turns faster than the actuator can (docs/formulation.md §9).
  Scalar max_steer_increment{pi<Scalar>() / Scalar(60)};
  /// Where each stage is linearised; moving uses fixed while there is no plan (the first step,
  /// after reset()).
  Linearisation linearisation{Linearisation::fixed};
  /// How each stage is discretised over ds; exact also takes a stage's curvature at its middle
  /// (s + ds/2) instead of its start.
  Discretisation discretisation{Discretisation::euler};
  /// The prediction model: the kinematic bicycle, or the dynamic single-track model with the
  /// vehicle's mass, inertia and cornering stiffnesses (docs/formulation.md §18)
  ModelKind model{ModelKind::kinematic};
  /// [m/s] the dynamic model is blended into the kinematic one below this speed (kinematic up to
  /// half of it, docs/formulation.md §18, "Low speed")
  Scalar dynamic_blend_speed{Scalar(2)};
  Scalar safety_margin{Scalar(0)};  ///< [m] the body's distance to keep from every obstacle
  /// [m] the body's distance to keep from the road edges: the corridor's edges move inwards by it
  /// (the body rows bound points of the body at the stage nodes only, so a corner may cross an
  /// edge by millimetres between them at speed: a margin keeps it on the road)
  Scalar road_margin{Scalar(0)};
  /// Points constrained along each long side of the body (2: the corners only). An obstacle
  /// bounds the points next to the part of the side beside it, so with spacing h = length / (P -
  /// 1) the corridor is conservative by up to h |sin e_psi| (docs/formulation.md §12, "Body
  /// constraints"); each point adds 2 N rows to the QP.
  Index body_points_per_side{3};
  /// input delay [samples] compensated by prediction
  Index delay_steps{0};
  /// [m/s]: without longitudinal control step() refuses speeds below this (ds = v Ts -> 0);
  /// with it, the smallest speed the actuator lag's time per stage is computed at (at rest the
  /// wheel reaches its command within a stage)
  Scalar min_speed{Scalar(0.05)};
  bool steer_reference_from_curvature{true};  ///< Q4 penalises u - atan(l kappa), not u
  Scalar relaxed_threshold{Scalar(1e-4)};     ///< [m or rad] a slack above this marks "relaxed"
  /// obstacles storable without reallocation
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
  /// Offset-free tracking: the disturbance estimator (off: the model as it is).
  DisturbanceSettings<Scalar> disturbance{};

  /// The stages' spacing [m] with longitudinal control: stage_length, or cruise_speed Ts.
  Scalar stage_length() const {
    return longitudinal.stage_length > 0 ? longitudinal.stage_length
                                         : longitudinal.cruise_speed * sample_time;
  }

  /// Bounded work per step: ControllerConstants::qp_max_iterations.
  ControllerSettings() { qp.max_iterations = ControllerConstants::qp_max_iterations; }

  /// The table of these fields: name, unit, rule, meaning (settings_table.hpp).
  static auto settings_table() {
    using S = ControllerSettings;
    return make_settings_table(
        "ControllerSettings",
        setting("sample_time", &S::sample_time, Unit::second,
                Rule().finite().at_least(limits::min_sample_time).from("limits::min_sample_time"),
                "Ts, the sample time"),
        setting("horizon", &S::horizon, Unit::stage,
                Rule::count(1, double(limits::max_horizon)).from("limits::max_horizon"),
                "Np, the number of stages"),
        setting("weights", &S::weights, "the cost's weights (CostWeights)"),
        setting("max_steer_increment", &S::max_steer_increment, Unit::radian, Rule::positive(),
                "du_max, the hard limit on the steering command's change per step (with the "
                "actuator's lag modelled: min(du_max, max_steer_rate Ts))"),
        setting("linearisation", &S::linearisation,
                "where each stage is linearised: fixed (the path's steady state) or moving (the "
                "previous prediction, shifted)"),
        setting("discretisation", &S::discretisation,
                "how each stage is discretised: euler (the thesis's) or exact (zero-order hold)"),
        setting("model", &S::model,
                "the prediction model: kinematic (no tyre slip) or dynamic (the single-track "
                "model with the vehicle's mass, inertia and cornering stiffnesses)"),
        setting("dynamic_blend_speed", &S::dynamic_blend_speed, Unit::metre_per_second,
                Rule::positive(),
                "below this speed the dynamic model blends into the kinematic one (kinematic up "
                "to half of it)"),
        setting("safety_margin", &S::safety_margin, Unit::metre, Rule::non_negative(),
                "the body's distance to keep from every obstacle"),
        setting("road_margin", &S::road_margin, Unit::metre, Rule::non_negative(),
                "the body's distance to keep from the road edges (the corridor's edges move "
                "inwards by it)"),
        setting("body_points_per_side", &S::body_points_per_side, Unit::none,
                Rule::count(2, double(limits::max_body_points_per_side))
                    .from("limits::max_body_points_per_side"),
                "points constrained along each long side of the body (2: the corners only; each "
                "adds 2 Np rows to the QP)"),
        setting("delay_steps", &S::delay_steps, Unit::sample,
                Rule::count(0, double(limits::max_delay_steps)).from("limits::max_delay_steps"),
                "the input delay compensated by prediction through the queued commands"),
        setting("min_speed", &S::min_speed, Unit::metre_per_second, Rule::positive(),
                "below this speed step() refuses (without longitudinal control); with it, the "
                "speed the actuator lag's time per stage is computed at, at least"),
        setting("steer_reference_from_curvature", &S::steer_reference_from_curvature,
                "Q4 penalises u - atan(l kappa) (the steady-state steering), not u"),
        setting("relaxed_threshold", &S::relaxed_threshold, Unit::metre_or_radian,
                Rule().at_least(0), "a slack above this marks the step relaxed"),
        setting("max_obstacles", &S::max_obstacles, Unit::none,
                Rule::count(0, double(limits::max_obstacles)).from("limits::max_obstacles"),
                "obstacles storable without reallocation"),
        setting("projection", &S::projection,
                "the projection of the measured pose onto the path (ProjectionSettings)"),
        setting("corridor", &S::corridor,
                "the corridor planner: road edges, side selection, obstacle relevance and "
                "matching, the preview (CorridorSettings)"),
        setting("qp", &S::qp,
                "the active-set QP solver (QpSettings; max_iterations 500 here, at most "
                "limits::max_controller_qp_iterations)"),
        setting("longitudinal", &S::longitudinal,
                "longitudinal control (LongitudinalSettings; off: constant speed)"),
        setting("disturbance", &S::disturbance,
                "offset-free tracking: the steering offset and lateral drift estimated and "
                "predicted with (DisturbanceSettings; off: the model as it is)"));
  }

  /// Throws std::invalid_argument (SettingError) naming the first bad field and its value.
  void validate() const {
    validate_fields(*this, settings_table());
    // In a controller the QP's work per step is bounded.
    detail::require(qp.max_iterations <= limits::max_controller_qp_iterations, "ControllerSettings",
                    "qp.max_iterations", double(qp.max_iterations),
                    ("<= " + detail::format_number(double(limits::max_controller_qp_iterations)) +
                     " (limits::max_controller_qp_iterations)")
                        .c_str());
  }
};

}  // namespace pathmpc
