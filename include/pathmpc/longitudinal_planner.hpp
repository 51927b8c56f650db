// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file longitudinal_planner.hpp
/// Longitudinal control's planning (docs/formulation.md §17): where the vehicle must stop (a
/// closed road, an obstacle the plan would meet), the speed profile E_max over the horizon with
/// the energy rows that end it at the stop point, the lateral-acceleration rows, and whether a
/// stop is still possible (else ControllerStatus::emergency_braking). The controller's "speed
/// profile and lateral-acceleration rows" stage, and the stop latch of its "solve" stage.

#include <pathmpc/bicycle.hpp>
#include <pathmpc/controller_settings.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/footprint.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/obstacles.hpp>
#include <pathmpc/path.hpp>
#include <pathmpc/spatial_model.hpp>
#include <pathmpc/stage_data.hpp>
#include <pathmpc/step_result.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace pathmpc {

/// The stop points, the speed profile and the longitudinal rows of StageData for one controller.
/// Sized at construction; nothing allocates after it.
template <typename Scalar>
class LongitudinalPlanner {
 public:
  using Constants = ControllerConstants;  ///< the fixed values it uses

  /// @throws std::invalid_argument when max_accel_increment is in (0, max_decel) (E >= 0 is a
  ///   hard row: from a_prev >= -max_decel the next command must reach a >= 0, or a vehicle
  ///   braking at standstill makes the QP infeasible), or a stop from the cruise speed needs more
  ///   than 1e6 stages.
  LongitudinalPlanner(const VehicleParameters<Scalar>& vehicle,
                      const ControllerSettings<Scalar>& settings)
      : vehicle_(vehicle),
        horizon_(settings.horizon),
        cruise_speed_(settings.longitudinal.cruise_speed),
        standstill_speed_(settings.longitudinal.standstill_speed),
        safety_margin_(settings.safety_margin),
        profile_lat_accel_(vehicle.max_lat_accel *
                           (Scalar(1) - settings.longitudinal.lateral_headroom)),
        grip_(settings.longitudinal.friction_limit
                  ? vehicle.friction * SingleTrackDynamics<Scalar>::gravity() *
                        (Scalar(1) - settings.longitudinal.friction_margin)
                  : infinity<Scalar>()),
        accel_increment_(settings.longitudinal.max_accel_increment > 0
                             ? settings.longitudinal.max_accel_increment
                             : vehicle.max_accel + vehicle.max_decel) {
    const Scalar inc = settings.longitudinal.max_accel_increment;
    if (inc > 0 && inc < vehicle.max_decel)
      throw std::invalid_argument(
          "ControllerSettings.longitudinal.max_accel_increment: must be 0 or >= "
          "VehicleParameters.max_decel (" +
          detail::format_number(double(vehicle.max_decel)) + "), got " +
          detail::format_number(double(inc)));
    // The profile covers the horizon plus the distance a stop from the cruise speed needs.
    const Scalar braking = cruise_speed_ * cruise_speed_ / (Scalar(2) * vehicle.max_decel);
    const Scalar extra = std::ceil(braking / settings.stage_length()) + Scalar(2);
    if (!(extra < Scalar(1e6)))
      throw std::invalid_argument(
          "MpcController: the stop from cruise_speed needs more than 1e6 stages of "
          "stage_length");
    profile_.setZero(horizon_ + 1 + static_cast<Index>(extra));
    node_curvature_.setZero(profile_.size());
  }

  /// The limits of the longitudinal rows, written once into the controller's StageData.
  void set_limits(StageData<Scalar>& stage) const {
    stage.max_accel = vehicle_.max_accel;
    stage.max_decel = vehicle_.max_decel;
    stage.max_lat_accel = vehicle_.max_lat_accel;
    stage.max_accel_increment = accel_increment_;
    stage.speed_scale = cruise_speed_;
  }

  /// Forgets the stop points latched in arc length (docs/formulation.md §17, "Safe stop"): after
  /// set_obstacles(), set_obstacle_side(), reset() and set_path().
  void forget_stops() {
    closure_s_ = infinity<Scalar>();
    overlap_stop_s_ = infinity<Scalar>();
  }

  /// True while a stop before an obstacle that a plan would have met is latched.
  bool overlap_stop_latched() const { return std::isfinite(overlap_stop_s_); }

  /// At the start of every step: no plan meets an obstacle yet.
  void begin_step() { plan_overlap_ = false; }

  /// The actual acceleration [m/s^2] where this step's plan starts (with the acceleration
  /// actuator's lag: where braking at max_decel starts from; docs/formulation.md §17, "Safe
  /// stop"). Before plan_speed().
  void set_start_accel(Scalar accel) { start_accel_ = accel; }

  /// [m] the distance braking at max_decel takes to stop from `speed` [m/s] when the actual
  /// acceleration is `accel` [m/s^2] and follows the command through the first-order lag of
  /// VehicleParameters::accel_time_constant (docs/formulation.md §17, "Safe stop"): v^2 / (2
  /// max_decel) without the lag; with it about v tau_a more from a start at 0.
  Scalar braking_distance(Scalar speed, Scalar accel) const;
  /// [m/s] the speed after `distance` [m] of braking at max_decel from `speed` [m/s] with the
  /// actual acceleration `accel` [m/s^2] following the command through the lag (0 once stopped):
  /// sqrt(v^2 - 2 max_decel d) without the lag. What ControllerStatus::emergency_braking
  /// predicts.
  Scalar braking_speed(Scalar speed, Scalar accel, Scalar distance) const;

  /// With the acceleration actuator's lag the hard row E >= 0 (the speed rows' lower side) could
  /// contradict the start: a vehicle that brakes at a low speed goes on braking for a while
  /// whatever it commands. Lowers each stage's energy_min, where needed, to the row's value under
  /// the plan that commands max_accel from the first stage (within max_accel_increment per
  /// stage), by the stages' own longitudinal model `model` (E in row `energy`, alpha after it):
  /// that plan meets every hard row, so the QP stays feasible. e0 = v^2/2, alpha0 and a_prev at
  /// the plan's start. After plan_speed().
  void floor_energy_under_lag(const LinearModelSequence<Scalar>& model, Index energy, Scalar e0,
                              Scalar alpha0, Scalar a_prev, StageData<Scalar>& stage) const;

  /// Before the corridor: the body's front reach at `start` and the stop point known so far
  /// (known_stop_distance()).
  void locate_stop(const ReferencePath<Scalar>& path, const CorridorPlanner<Scalar>& planner,
                   const std::vector<BodyPoint<Scalar>>& points, const FrenetState<Scalar>& start,
                   Scalar ds) {
    measure_front(path, points, start);
    stop_ahead_ = known_stop_distance(path, planner, start.s, ds);
  }

  /// [m] from s_0 to the stop point known before the corridor; +inf when none.
  Scalar stop_ahead() const { return stop_ahead_; }
  /// [m] how far along the path the body's front reaches ahead of the rear axle at s_0.
  Scalar front_reach() const { return front_reach_; }

  /// After the corridor: the stop distance of this step (the closure of the stages' corridor
  /// latched in arc length, first_closed: the first closed stage, -1 for none), then the speed
  /// profile and the energy rows of every stage into `stage` (docs/formulation.md §17, "Speed
  /// profile" and "Safe stop"). `speed` is the measured speed.
  void plan_speed(const ReferencePath<Scalar>& path, const VectorX<Scalar>& kappa, Scalar s0,
                  Scalar ds, Index first_closed, Scalar speed, StageData<Scalar>& stage) {
    d_stop_ = latch_closure(path, first_closed, s0, ds);
    speed_profile(path, kappa, s0, ds);
    energy_rows(path, s0, ds, speed, stage);
  }

  /// The lateral-acceleration rows (docs/formulation.md §17, "Lateral acceleration"), about the
  /// previous plan at the new nodes with `about_plan` (its rows `energy` and `wheel` of
  /// plan_at_nodes), else about the speed profile and the path's steady-state steering.
  template <typename PlanAtNodes>
  void lateral_accel_rows(const SpatialBicycle<Scalar>& model, const VectorX<Scalar>& kappa,
                          Scalar ds, Scalar speed, bool about_plan,
                          const PlanAtNodes& plan_at_nodes, Index energy, Index wheel,
                          StageData<Scalar>& stage) const;

  /// The order of preference of docs/formulation.md §17, "Safe stop", after a solve whose
  /// predicted augmented states are `states`: true when the plan meets an obstacle before any
  /// stop point and a stop before it is possible (it is latched: solve once more).
  bool latch_stop_before_overlap(const MatrixX<Scalar>& states, const StageData<Scalar>& stage,
                                 const CorridorPlanner<Scalar>& planner, Scalar s0, Scalar ds,
                                 Scalar speed);

  /// Emergency braking: the stop point is nearer than the braking distance at max_decel, or the
  /// plan meets an obstacle that no stop avoids.
  bool emergency(Scalar speed) const {
    return plan_overlap_ || (std::isfinite(d_stop_) && !stop_possible(d_stop_, speed));
  }

  /// What the plan does at the measured `speed`: driving (no stop in the horizon), stopping, or
  /// stopped (at standstill with the stop point at most a stage ahead: a vehicle at rest far
  /// before a closed road is about to drive up to it).
  MotionStatus motion(Scalar speed) const {
    if (!stop_planned_) return MotionStatus::driving;
    return standing(speed) ? MotionStatus::stopped : MotionStatus::stopping;
  }
  /// Stopped before the stop point: the vehicle holds its brake (the stop row of a stage that
  /// begins at the stop point no longer reaches the acceleration, and a plan at rest would creep).
  bool standing(Scalar speed) const { return speed <= standstill_speed_ && stop_near_; }
  /// At or below the standstill speed.
  bool at_standstill(Scalar speed) const { return speed <= standstill_speed_; }

  /// [m/s] the speed profile's bound at node k + 1 (s_0 + (k + 1) ds).
  Scalar speed_limit(Index k) const { return std::sqrt(Scalar(2) * profile_(k + 1)); }

 private:
  void yaw_rate_rows(Index k, Scalar e_i, StageData<Scalar>& stage) const;
  Scalar braking_at(Index j) const;
  Scalar braking_time(Scalar speed, Scalar c) const;
  void measure_front(const ReferencePath<Scalar>& path,
                     const std::vector<BodyPoint<Scalar>>& points, const FrenetState<Scalar>& x);
  FrontEdge<Scalar> front_edge(const ReferencePath<Scalar>& path, const BodyPoint<Scalar>& right,
                               const BodyPoint<Scalar>& left, const FrenetState<Scalar>& x) const;
  Scalar known_stop_distance(const ReferencePath<Scalar>& path,
                             const CorridorPlanner<Scalar>& planner, Scalar s0, Scalar ds) const;
  Scalar latched_distance(const ReferencePath<Scalar>& path, Scalar s, Scalar s0) const;
  Scalar latch_closure(const ReferencePath<Scalar>& path, Index first_closed, Scalar s0, Scalar ds);
  void speed_profile(const ReferencePath<Scalar>& path, const VectorX<Scalar>& kappa, Scalar s0,
                     Scalar ds);
  void energy_rows(const ReferencePath<Scalar>& path, Scalar s0, Scalar ds, Scalar speed,
                   StageData<Scalar>& stage);
  Scalar limit_change(const ReferencePath<Scalar>& path, Scalar s, Scalar ds) const;
  bool stop_possible(Scalar d, Scalar speed) const;

  VehicleParameters<Scalar> vehicle_;
  Index horizon_;
  Scalar cruise_speed_, standstill_speed_, safety_margin_;
  Scalar profile_lat_accel_;  // [m/s^2] the profile's corners: max_lat_accel less the headroom
  Scalar grip_;  // [m/s^2] the friction ellipse's radius mu g (1 - margin); +inf: no ellipse
  Scalar accel_increment_;
  VectorX<Scalar> profile_;         // E_max at the nodes s_0 + j ds, j = 0 .. (beyond the horizon)
  VectorX<Scalar> node_curvature_;  // |kappa| at those nodes (the friction ellipse's)
  Scalar closure_s_{infinity<Scalar>()};  // where the stages' closure stops the vehicle [m]
  // Where the rear axle stops before an obstacle that this step's first plan would have met
  // (latch_stop_before_overlap()), in arc length [m]; +inf: none.
  Scalar overlap_stop_s_{infinity<Scalar>()};
  Scalar stop_ahead_{infinity<Scalar>()};  // [m] the stop point known before the corridor
  Scalar front_reach_{0};                  // [m] front_reach() of this step (measure_front())
  FrontEdge<Scalar> front_now_{}, front_on_path_{};  // measure_front()
  Scalar d_stop_{infinity<Scalar>()};                // [m] from s_0 to this step's stop point
  bool plan_overlap_{false};  // this step's plan meets an obstacle that no stop avoids
  bool stop_planned_{false};  // the stop point lies within the horizon
  bool stop_near_{false};     // ... and at most a stage ahead
  Scalar start_accel_{0};     // [m/s^2] the actual acceleration at s_0
};

// The stop under the lag (docs/formulation.md §17, "Safe stop"): with c = (alpha_0 + a_b) tau_a,
//     v(t) = v_0 - a_b t + c (1 - e^{-t / tau_a}),
//     s(t) = v_0 t - a_b t^2 / 2 + c (t - tau_a (1 - e^{-t / tau_a})),
// and the stop is at v(t*) = 0. v is concave, so Newton's method from t = (v_0 + c) / a_b, where
// v = -c e^{-t / tau_a} <= 0, falls monotonically onto t*; for t* >> tau_a the distance tends to
// (v_0 + c)^2 / (2 a_b) - c tau_a, about v_0 tau_a more than without the lag from alpha_0 = 0.
template <typename Scalar>
Scalar LongitudinalPlanner<Scalar>::braking_distance(Scalar speed, Scalar accel) const {
  const Scalar a = vehicle_.max_decel, tau = vehicle_.accel_time_constant;
  if (!(tau > Scalar(0))) return speed * speed / (Scalar(2) * a);
  if (!(speed > Scalar(0))) return Scalar(0);
  const Scalar c = (std::max(accel, -a) + a) * tau;
  const Scalar t = braking_time(speed, c);
  return speed * t - Scalar(0.5) * a * t * t + c * (t + tau * std::expm1(-t / tau));
}

// [s] when braking_distance()'s motion stops, v(t*) = 0 (speed > 0, tau > 0, c >= 0): Newton's
// method from (v_0 + c) / a, where v <= 0 (v is concave: it converges from above).
template <typename Scalar>
Scalar LongitudinalPlanner<Scalar>::braking_time(Scalar speed, Scalar c) const {
  const Scalar a = vehicle_.max_decel, tau = vehicle_.accel_time_constant;
  auto v_at = [&](Scalar t) { return speed - a * t - c * std::expm1(-t / tau); };
  Scalar t = (speed + c) / a;
  for (int i = 0; i < 50; ++i) {
    const Scalar slope = -a + c / tau * std::exp(-t / tau);  // alpha(t) < 0 beyond the stop
    const Scalar step = v_at(t) / slope;
    if (!(slope < Scalar(0)) || !(std::abs(step) > std::numeric_limits<Scalar>::epsilon() * t))
      break;
    t -= step;
  }
  return t;
}

// braking_distance()'s motion, v(t) = v_0 - a t + c (1 - e^{-t/tau}) and its integral s(t), at
// the time that s(t) = distance: Newton's method kept inside [0, t*] (s rises there), from t*'s
// side when the distance is past the stop.
template <typename Scalar>
Scalar LongitudinalPlanner<Scalar>::braking_speed(Scalar speed, Scalar accel,
                                                  Scalar distance) const {
  const Scalar a = vehicle_.max_decel, tau = vehicle_.accel_time_constant;
  if (!(tau > Scalar(0)))
    return std::sqrt(std::max(speed * speed - Scalar(2) * a * distance, Scalar(0)));
  if (!(speed > Scalar(0))) return Scalar(0);
  if (!(distance > Scalar(0))) return speed;
  const Scalar c = (std::max(accel, -a) + a) * tau;
  auto v_at = [&](Scalar t) { return speed - a * t - c * std::expm1(-t / tau); };
  auto s_at = [&](Scalar t) {
    return speed * t - Scalar(0.5) * a * t * t + c * (t + tau * std::expm1(-t / tau));
  };
  Scalar lo = 0, hi = braking_time(speed, c);
  if (!(distance < s_at(hi))) return Scalar(0);  // stopped before it
  Scalar t = std::min(distance / speed, Scalar(0.5) * hi);
  for (int i = 0; i < 60; ++i) {
    const Scalar miss = s_at(t) - distance;
    (miss > Scalar(0) ? hi : lo) = t;
    const Scalar v = v_at(t);
    Scalar next = v > Scalar(0) ? t - miss / v : Scalar(0.5) * (lo + hi);
    if (!(next > lo && next < hi)) next = Scalar(0.5) * (lo + hi);
    if (!(std::abs(next - t) > std::numeric_limits<Scalar>::epsilon() * (t + tau))) break;
    t = next;
  }
  return std::max(v_at(t), Scalar(0));
}

template <typename Scalar>
void LongitudinalPlanner<Scalar>::floor_energy_under_lag(const LinearModelSequence<Scalar>& model,
                                                         Index energy, Scalar e0, Scalar alpha0,
                                                         Scalar a_prev,
                                                         StageData<Scalar>& stage) const {
  const Index alpha_row = energy + 1;
  Scalar e = e0, alpha = alpha0, a = a_prev;
  for (Index k = 0; k < horizon_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    a = std::min(vehicle_.max_accel, a + accel_increment_);
    const Scalar e_next = model.A[i](energy, energy) * e + model.A[i](energy, alpha_row) * alpha +
                          model.B[i](energy, 1) * a;
    alpha = model.A[i](alpha_row, alpha_row) * alpha + model.B[i](alpha_row, 1) * a;
    e = e_next;
    const Scalar row = e - stage.energy_accel_gain(k) * alpha;
    // A little below that plan's value, which the QP's rounding must not make infeasible.
    if (row < Scalar(0))
      stage.energy_min(k) =
          std::min(stage.energy_min(k), row - Scalar(1e-3) * (std::abs(row) + vehicle_.max_decel));
  }
}

// How far [m] along the path the body's front corners reach ahead of the rear axle at the start
// of the plan (front_reach_; docs/formulation.md §12, "Body constraints": each corner's foot on
// the osculating circle): on a curve the inner corner reaches further than length -
// rear_overhang (2 cm on a 2 m radius for the 1:10 car), and a stop point from the centre line
// alone would let it touch. Also the front edge there (front_now_) and on the path at s_0
// (front_on_path_, e_y = e_psi = 0: where the plan returns to while it stops), for the stop
// before a closure.
template <typename Scalar>
void LongitudinalPlanner<Scalar>::measure_front(const ReferencePath<Scalar>& path,
                                                const std::vector<BodyPoint<Scalar>>& points,
                                                const FrenetState<Scalar>& x) {
  const std::size_t per_side = points.size() / 2;
  front_now_ = front_edge(path, points[per_side - 1], points[2 * per_side - 1], x);
  front_on_path_ = front_edge(path, points[per_side - 1], points[2 * per_side - 1],
                              FrenetState<Scalar>{x.s, Scalar(0), Scalar(0)});
  front_reach_ = std::max(
      {vehicle_.length - vehicle_.rear_overhang, front_now_.left_reach, front_now_.right_reach});
}

// The front edge of the body at `x` (right and left front corners), its lane widened by
// stop_band_widening of the width each side.
template <typename Scalar>
FrontEdge<Scalar> LongitudinalPlanner<Scalar>::front_edge(const ReferencePath<Scalar>& path,
                                                          const BodyPoint<Scalar>& right,
                                                          const BodyPoint<Scalar>& left,
                                                          const FrenetState<Scalar>& x) const {
  const BodyPointOffset<Scalar> r = body_point_offset(path, x, right);
  const BodyPointOffset<Scalar> l = body_point_offset(path, x, left);
  return {r.s - x.s, r.e_y, l.s - x.s, l.e_y,
          Scalar(Constants::stop_band_widening) * vehicle_.width};
}

// Distance [m] from s_0 to where the rear axle must stand still, as far as it is known before
// the corridor: the body's front stop_tolerance before the nearest obstacle (group) that closes
// the road (CorridorPlanner::gap_to_blockage(), exact in space: the closure's face in the lane
// of the front edge now and of that edge on the path, less the edge's reach there), or before
// the obstacle that an earlier plan of this step or of a step since the obstacles were set would
// have met (overlap_stop_s_). +inf when nothing stops the vehicle. docs/formulation.md §17,
// "Safe stop".
template <typename Scalar>
Scalar LongitudinalPlanner<Scalar>::known_stop_distance(const ReferencePath<Scalar>& path,
                                                        const CorridorPlanner<Scalar>& planner,
                                                        Scalar s0, Scalar ds) const {
  const Scalar reach = Scalar(profile_.size() - 1) * ds + front_reach_;
  Scalar d = std::min(planner.gap_to_blockage(s0, reach, front_now_),
                      planner.gap_to_blockage(s0, reach, front_on_path_)) -
             Scalar(Constants::stop_tolerance);
  if (std::isfinite(overlap_stop_s_)) d = std::min(d, latched_distance(path, overlap_stop_s_, s0));
  return d;
}

// Arc length [m] from s0 to a stop point latched at arc length s: on a closed path it is ahead
// by less than 3/4 lap or behind by less than 1/4.
template <typename Scalar>
Scalar LongitudinalPlanner<Scalar>::latched_distance(const ReferencePath<Scalar>& path, Scalar s,
                                                     Scalar s0) const {
  const Scalar d = s - s0;
  if (!path.closed()) return d;
  const Scalar quarter = path.length() / 4;
  return path.wrap_s(d + quarter) - quarter;
}

// The stop distance of this step (after the corridor): known_stop_distance(), and the stages' own
// corridor when it closes (obstacles closing it together that the groups of
// ObstacleInterval::closes_road do not catch, e.g. staggered in s): the last node before the first
// closed stage, latched in arc length while the closure lasts, so that the stop point does not
// move with the stage grid.
template <typename Scalar>
Scalar LongitudinalPlanner<Scalar>::latch_closure(const ReferencePath<Scalar>& path,
                                                  Index first_closed, Scalar s0, Scalar ds) {
  const Scalar d = stop_ahead_;
  if (first_closed < 0) {
    closure_s_ = infinity<Scalar>();
    return d;
  }
  Scalar latched = latched_distance(path, closure_s_, s0);
  const Scalar now = Scalar(first_closed) * ds;
  // The grid's estimate lies within closure_latch_stages before the closure: a later one means
  // the closure moved away.
  if (!(latched <= now) || now - latched > Scalar(Constants::closure_latch_stages) * ds) {
    latched = now;
    closure_s_ = s0 + now;
  }
  return std::min(d, latched);
}

// The speed profile E_max at the nodes s_0 + j ds (docs/formulation.md §17, "Speed profile" and
// "Safe stop"): the cruise speed (or the path's speed limit there, when lower) and the
// lateral-acceleration limit on the path's curvature, then a backward pass with max_decel, so
// that each bound can be met by braking from the one before; it bounds E_k+1 and is the speed
// weight's reference. The stop point (d_stop_) ends it: the nodes beyond it are 0, and the nodes
// before it keep within max_decel (d_stop - j ds) of 0.
template <typename Scalar>
void LongitudinalPlanner<Scalar>::speed_profile(const ReferencePath<Scalar>& path,
                                                const VectorX<Scalar>& kappa, Scalar s0,
                                                Scalar ds) {
  const Index n = horizon_, nodes = profile_.size();
  // The corners at the limit less the headroom, so that steering remains to correct an error
  // before the lateral rows bind (docs/formulation.md §17, "Speed profile"; §18).
  const Scalar vc = cruise_speed_, a_lat = std::min(profile_lat_accel_, grip_);
  const Scalar d_stop = d_stop_;
  const bool ellipse = std::isfinite(grip_);
  for (Index j = 0; j < nodes; ++j) {
    const Scalar s = s0 + Scalar(j) * ds;
    const Scalar v_max = std::min(vc, path.speed_limit(s));
    Scalar cap = Scalar(0.5) * v_max * v_max;
    if (std::isfinite(a_lat)) {
      const Scalar k_abs = std::abs(j < n ? kappa(j) : path.curvature(s));
      if (ellipse) node_curvature_(j) = k_abs;
      if (k_abs > Scalar(0)) cap = std::min(cap, a_lat / (Scalar(2) * k_abs));
    }
    const Scalar to_stop = d_stop - Scalar(j) * ds;
    profile_(j) = to_stop < 0 ? Scalar(0) : std::min(cap, vehicle_.max_decel * to_stop);
  }
  // A path limit that changes within stage j, d into it: the node before keeps within braking
  // (over d) of the node after (what lowers it where the limit drops).
  for (Index j = 0; j + 1 < nodes; ++j) {
    const Scalar d = limit_change(path, s0 + Scalar(j) * ds, ds);
    if (d >= 0) profile_(j) = std::min(profile_(j), profile_(j + 1) + vehicle_.max_decel * d);
  }
  for (Index j = nodes - 2; j >= 0; --j)
    profile_(j) = std::min(profile_(j), profile_(j + 1) + braking_at(j + 1) * ds);
  stop_planned_ = d_stop <= Scalar(n) * ds;
  stop_near_ = d_stop <= ds;
}

// The deceleration the profile brakes with into node j: max_decel, or with the friction ellipse
// (docs/formulation.md §17, "Speed profile") what the grip leaves beside the node's lateral
// acceleration 2 E_j |kappa_j|, sqrt(grip^2 - a_y^2), at most max_decel.
template <typename Scalar>
Scalar LongitudinalPlanner<Scalar>::braking_at(Index j) const {
  if (!std::isfinite(grip_)) return vehicle_.max_decel;
  const Scalar a_y = Scalar(2) * profile_(j) * node_curvature_(j);
  return std::min(vehicle_.max_decel, std::sqrt(std::max(grip_ * grip_ - a_y * a_y, Scalar(0))));
}

// The energy rows of every stage (docs/formulation.md §17, "Safe stop"): E_k+1 <= E_max and the
// speed weight's reference from the profile; the stage that contains the stop point bounds the
// energy at the point itself, E_k+1 - (1 - theta) ds a_k <= 0, and the stages beyond it have no
// lower bound.
template <typename Scalar>
void LongitudinalPlanner<Scalar>::energy_rows(const ReferencePath<Scalar>& path, Scalar s0,
                                              Scalar ds, Scalar speed, StageData<Scalar>& stage) {
  const Index n = horizon_;
  const Scalar d_stop = d_stop_;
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
    stage.energy_max(k) = profile_(k + 1);
    stage.energy_reference(k) = profile_(k + 1);
    if (beyond) {
      if (first_beyond) {  // the first stage at or past the stop point
        first_beyond = false;
        const Scalar e_start = k == 0 ? Scalar(0.5) * speed * speed : profile_(k);
        stopping_slope =
            ahead > 0 ? std::max(-vehicle_.max_decel, -e_start / ahead) : -vehicle_.max_decel;
        beyond_reference = e_start;
      }
      beyond_reference += ds * stopping_slope;
      stage.energy_reference(k) = beyond_reference;
    }
    stage.energy_min(k) = beyond ? -infinity<Scalar>() : Scalar(0);
    stage.energy_accel_gain(k) = beyond && ahead >= 0 ? ds - ahead : Scalar(0);
    // Else a path limit that changes at d into the stage bounds the energy there, E_k + d a_k,
    // by the lower of the two limits, as the stop point does: bounding the nodes alone, the
    // vehicle would approach a lower limit geometrically inside the limited stretch (the nodes
    // move with it) and pass a higher one's start too fast.
    const Scalar d = beyond ? Scalar(-1) : limit_change(path, s0 + Scalar(k) * ds, ds);
    if (d >= 0) {
      const Scalar before = std::min(cruise_speed_, path.speed_limit(s0 + Scalar(k) * ds));
      stage.energy_accel_gain(k) = ds - d;
      stage.energy_max(k) = std::min(profile_(k + 1), Scalar(0.5) * before * before);
    }
  }
}

// Where within the stage [s, s + ds) the path's speed limit changes (the waypoint whose limit
// starts there), as the distance from s; -1 when it does not.
template <typename Scalar>
Scalar LongitudinalPlanner<Scalar>::limit_change(const ReferencePath<Scalar>& path, Scalar s,
                                                 Scalar ds) const {
  if (!path.has_speed_limits() || path.speed_limit(s + ds) == path.speed_limit(s))
    return Scalar(-1);
  Scalar d = path.waypoint_s(path.segment_index(s + ds)) - path.wrap_s(s);
  if (path.closed() && d < 0) d += path.length();
  return d >= 0 && d < ds ? d : Scalar(-1);
}

// The limit 2 E t / l <= a_max (t = tan delta >= 0) is the region below the hyperbola
// E t = a_max l / 2, and the tangent of the hyperbola at any of its points (E_i, t_i) lies inside
// that region: (2 t_i / l) E + (2 E_i / l) t <= 2 a_max is a conservative linear row that still
// trades speed for steering (its mirror bounds -a_max). E_i is the energy the plan is expected to
// have at the stage, the previous plan's (moving) or the profile as reached from the measured
// speed within the acceleration limits (fixed), floored where t_i would exceed tan(max_steer); t
// is linearised about the plan's wheel angle (moving) or the path's steady-state steering
// (fixed).
template <typename Scalar>
template <typename PlanAtNodes>
void LongitudinalPlanner<Scalar>::lateral_accel_rows(const SpatialBicycle<Scalar>& model,
                                                     const VectorX<Scalar>& kappa, Scalar ds,
                                                     Scalar speed, bool about_plan,
                                                     const PlanAtNodes& plan_at_nodes, Index energy,
                                                     Index wheel, StageData<Scalar>& stage) const {
  const Scalar a = vehicle_.max_lat_accel, l = vehicle_.wheelbase;
  if (!std::isfinite(a)) return;      // no limit: the rows stay 0 with infinite bounds
  const Scalar on_limit = a * l / 2;  // E t on the hyperbola
  const Scalar e_floor = on_limit / std::tan(vehicle_.max_steer);
  const Scalar e0 = Scalar(0.5) * speed * speed;
  for (Index k = 0; k < horizon_; ++k) {
    const Scalar reach = Scalar(k + 1) * ds;
    const Scalar expected =
        about_plan ? plan_at_nodes(energy, k)
                   : std::max(std::min(profile_(k + 1), e0 + vehicle_.max_accel * reach),
                              e0 - vehicle_.max_decel * reach);
    if (model.dynamic()) {
      yaw_rate_rows(k, std::max(expected, e_floor), stage);
      continue;
    }
    const Scalar d = about_plan ? plan_at_nodes(wheel, k) : model.steady_state_steering(kappa(k));
    const Scalar e_i = std::max(expected, e_floor), t_i = on_limit / e_i;
    const Scalar t = std::tan(d), slope = Scalar(1) + t * t;  // tan(delta) ~ t + slope (delta - d)
    const Scalar base = Scalar(2) * e_i * (t - slope * d) / l;
    stage.lat_gain_wheel(k) = Scalar(2) * e_i * slope / l;
    stage.lat_upper_gain_energy(k) = Scalar(2) * t_i / l;
    stage.lat_upper_constant(k) = base - a;
    stage.lat_lower_gain_energy(k) = -Scalar(2) * t_i / l;
    stage.lat_lower_constant(k) = base + a;
  }
}

// The dynamic model's lateral acceleration is v r (docs/formulation.md §18, "Lateral
// acceleration"), the region below the hyperbola v r = a_max; its tangent at (v_i, r_i = a_max /
// v_i), r_i v + v_i r <= 2 a_max, with v by its tangent in E, v <= v_i + (E - E_i) / v_i (v =
// sqrt(2 E) is concave), is a conservative linear row in (E, r):
//     -a_max / 2 + (a_max / v_i^2) E + v_i r <= a_max,
// and its mirror bounds -a_max. E_i is the energy expected at the stage (floored as for the
// kinematic rows, where r_i would need more than the steering limit).
template <typename Scalar>
void LongitudinalPlanner<Scalar>::yaw_rate_rows(Index k, Scalar e_i,
                                                StageData<Scalar>& stage) const {
  const Scalar a = vehicle_.max_lat_accel;
  const Scalar v_i = std::sqrt(Scalar(2) * e_i);
  stage.lat_gain_wheel(k) = v_i;
  stage.lat_upper_gain_energy(k) = a / (v_i * v_i);
  stage.lat_upper_constant(k) = -a / 2;
  stage.lat_lower_gain_energy(k) = -a / (v_i * v_i);
  stage.lat_lower_constant(k) = a / 2;
}

// When this step's plan overlaps an obstacle (a body row violated by more than the safety margin
// plus overlap_tolerance, before any stop point), the stop point lies where the body's front
// meets the nearest obstacle with a side at that stage (at the stage's start when only the road
// bounds it). A stop there that braking at max_decel can make is latched (forget_stops() forgets
// it) and true asks for a second solve. Else no stop exists: plan_overlap_ keeps this plan, whose
// corridor slack keeps the overlap least, for emergency(); a pass may still open as the horizon
// moves on (a short horizon sees only the start of a swerve), which clears it.
template <typename Scalar>
bool LongitudinalPlanner<Scalar>::latch_stop_before_overlap(const MatrixX<Scalar>& states,
                                                            const StageData<Scalar>& stage,
                                                            const CorridorPlanner<Scalar>& planner,
                                                            Scalar s0, Scalar ds, Scalar speed) {
  plan_overlap_ = false;
  if (overlap_stop_latched()) return false;
  const Index rows = stage.body_bound.rows();
  const Scalar limit = safety_margin_ + Constants::overlap_tolerance;
  const Scalar front = front_reach_;
  for (Index k = 0; k < horizon_ && stop_ahead_ - Scalar(k) * ds >= ds; ++k) {
    Scalar worst = 0;
    for (Index p = 0; p < rows; ++p)
      worst = std::max(worst, stage.body_violation(p, k, states(0, k), states(1, k)));
    if (!(worst > limit)) continue;
    const Scalar node = s0 + Scalar(k + 1) * ds;
    const Scalar to_obstacle =
        planner.distance_to_bounding(s0, node - vehicle_.rear_overhang - ds, node + front + ds);
    const Scalar d = std::isfinite(to_obstacle)
                         ? to_obstacle - front - Scalar(Constants::stop_tolerance)
                         : Scalar(k) * ds;
    if (!stop_possible(d, speed)) {
      // No stop: emergency braking. Braking in lane meets the obstacle at v^2 - 2 a d_contact;
      // where that is faster than braking over the vehicle's width would stop from, the plan's
      // swerve steers (a pass may yet open: a short horizon sees only the start of it); else the
      // stop plan's, in lane: yawing towards a box that cannot be cleared brings the body's front
      // corner nearer and the impact faster.
      plan_overlap_ = true;
      const Scalar contact = d + Scalar(Constants::stop_tolerance) + safety_margin_;
      const Scalar a = vehicle_.max_decel;
      if (speed * speed - Scalar(2) * a * std::max(contact, Scalar(0)) >
          Scalar(2) * a * vehicle_.width)
        return false;
    }
    overlap_stop_s_ = s0 + d;
    return true;
  }
  return false;
}

// True when braking at max_decel stops the rear axle within `d` [m] plus stop_tolerance and
// stop_into_margin of the safety margin: the body's front then stops before the real obstacle
// with half the margin to spare (the stop row is soft, so a stop into the margin brakes at
// max_decel and is `relaxed`, not an emergency).
// With the acceleration's lag, braking_distance() from the actual acceleration at s_0 takes the
// place of v^2 / (2 max_decel).
template <typename Scalar>
bool LongitudinalPlanner<Scalar>::stop_possible(Scalar d, Scalar speed) const {
  if (vehicle_.accel_time_constant > Scalar(0))
    return braking_distance(speed, start_accel_) <=
           d + Scalar(Constants::stop_tolerance) + Constants::stop_into_margin * safety_margin_;
  const Scalar e0 = Scalar(0.5) * speed * speed;
  return e0 <= vehicle_.max_decel * (d + Scalar(Constants::stop_tolerance) +
                                     Constants::stop_into_margin * safety_margin_);
}

}  // namespace pathmpc

#ifdef PATHMPC_EXTERN_TEMPLATES
// Compiled once, in the file that expands PATHMPC_INSTANTIATE (instantiate.hpp).
extern template class pathmpc::LongitudinalPlanner<double>;
extern template class pathmpc::LongitudinalPlanner<float>;
#endif
