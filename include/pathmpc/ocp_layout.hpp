// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file ocp_layout.hpp
/// Where each quantity of the condensed MPC problem sits in the QP: the decision vector, the
/// general rows and the active-set solver's working set (docs/formulation.md §13, "Layout"; §14,
/// "Warm start"). The one owner of these indices: the condenser writes the QP through it, the
/// controller reads the solution and shifts the warm start through it, so a change of the state
/// or input sizes (actuator, longitudinal) changes this file and the condenser only.
///
///     z = (du_0 .. du_{N-1}, eps_steer, eps_near, eps_corridor[, eps_speed, eps_lat])
///                                                        n = nu N + 3 (+ 2 with acceleration)
///     du_k = (du_k,0 .. du_k,nu-1): the increments of the model's nu inputs, the steering's first
///     rows, in groups of N, stage k at group * N + k:                 m = (2 + 2P) N
///         steer_upper      u_k - eps_steer <= u_max
///         steer_lower      u_k + eps_steer >= -u_max
///         body point p     right side (p < P):  e_p,k+1 + eps_c(k) >= lb_p,k
///                          left side (p >= P):  e_p,k+1 - eps_c(k) <= ub_p,k
///     eps_c(k) = eps_near for the first kNearStages stages, eps_corridor after them.
///     with the acceleration as the second input (nu = 2, docs/formulation.md §17), four more
///     groups of N rows, after the body points':                       m = (6 + 2P) N
///         accel            -a_brake <= a_k <= a_max                     (hard)
///         speed            0 <= E_k+1 - eps_speed <= E_max,k            (E = v^2 / 2)
///         lat_upper        a_lat,k+1 - eps_lat <= a_lat,max             (linearised)
///         lat_lower        a_lat,k+1 + eps_lat >= -a_lat,max
///     working set: n entries for the bounds of z, then m for the rows (ActiveSetSolver's order).
/// The body points are P per side along the body's sides, rear to front, the right side first
/// (body_side_points(), footprint.hpp; P = 2: the corners); e_p is a point's linearised path-frame
/// lateral offset (docs/formulation.md §12, "Body constraints").

#include <pathmpc/common.hpp>

#include <stdexcept>
#include <string>

namespace pathmpc {

/// The steering row groups: N general rows each, one per stage; the value is the group's
/// position. The body-point groups follow them (OcpLayout::body_row).
enum class RowGroup : Index {
  steer_upper = 0,  ///< u_k - eps_steer <= u_max (soft)
  steer_lower = 1,  ///< u_k + eps_steer >= -u_max (soft)
};

/// The longitudinal row groups (nu = 2 only), after the body points' groups; the value is the
/// position among them (OcpLayout::longitudinal_row).
enum class LongitudinalGroup : Index {
  accel = 0,      ///< -a_brake <= a_k <= a_max (hard)
  speed = 1,      ///< 0 <= E_k+1 - eps_speed <= E_max,k (soft above)
  lat_upper = 2,  ///< a_lat,k+1 - eps_lat <= a_lat,max (soft)
  lat_lower = 3,  ///< a_lat,k+1 + eps_lat >= -a_lat,max (soft)
};

/// Index arithmetic of the condensed QP for a horizon of N stages and P body points per side. A
/// plain value type: no storage, every function O(1) except shift_working_set (O(n + m)).
class OcpLayout {
 public:
  static constexpr Index kSlacks = 3;  ///< eps_steer, eps_near, eps_corridor (lateral only)
  static constexpr Index kLongitudinalGroups = 4;  ///< the LongitudinalGroup values
  /// Stages whose body rows have a slack of their own, eps_near. A violation there is mostly
  /// unavoidable (the start state, model error since the last step: the first increments barely
  /// move the body); sharing the later stages' slack would make the same violation free at every
  /// stage, and the plan would use it (docs/formulation.md §11).
  static constexpr Index kNearStages = 2;
  static constexpr Index kSteerGroups = 2;  ///< the RowGroup values

  OcpLayout() = default;
  /// The layout for N = horizon >= 1 stages, P = points_per_side >= 1 body points per side and
  /// nu = inputs_per_stage >= 1 inputs of the model (the steering command first; with nu = 2 the
  /// second is the acceleration and the longitudinal rows and slacks exist).
  /// @throws std::invalid_argument when horizon, points_per_side or inputs_per_stage < 1.
  explicit OcpLayout(Index horizon, Index points_per_side = 2, Index inputs_per_stage = 1)
      : n_(horizon), points_per_side_(points_per_side), inputs_(inputs_per_stage) {
    if (horizon < 1)
      throw std::invalid_argument("OcpLayout: horizon must be >= 1, got " +
                                  std::to_string(horizon));
    if (points_per_side < 1)
      throw std::invalid_argument("OcpLayout: points_per_side must be >= 1, got " +
                                  std::to_string(points_per_side));
    if (inputs_per_stage < 1)
      throw std::invalid_argument("OcpLayout: inputs_per_stage must be >= 1, got " +
                                  std::to_string(inputs_per_stage));
  }

  /// N, the number of stages (0 for a default-constructed layout).
  Index horizon() const { return n_; }
  /// P, the body points per side.
  Index points_per_side() const { return points_per_side_; }
  /// nu, the increments per stage (one per input of the model).
  Index inputs_per_stage() const { return inputs_; }
  /// 2P, the body points constrained at every stage.
  Index body_points() const { return 2 * points_per_side_; }
  /// True when the second input is the acceleration (nu = 2): the longitudinal rows exist.
  bool longitudinal() const { return inputs_ >= 2; }
  /// The row groups: the two steering groups, one per body point, then the longitudinal ones.
  Index row_groups() const {
    return kSteerGroups + body_points() + (longitudinal() ? kLongitudinalGroups : 0);
  }
  /// The slacks: kSlacks, plus eps_speed and eps_lat with the acceleration.
  Index num_slacks() const { return kSlacks + (longitudinal() ? 2 : 0); }
  /// True for the left side's points (p >= P), whose rows bound e_y from above; the right side's
  /// are bounded from below. For |e_psi| < pi/2 a left point is left of its right counterpart.
  bool body_point_is_left(Index p) const { return p >= points_per_side_; }
  /// n: the inputs of all stages, then the slacks.
  Index num_variables() const { return inputs_ * n_ + num_slacks(); }
  /// m: row_groups() groups of N rows.
  Index num_constraints() const { return row_groups() * n_; }
  /// n + m: bounds of z first, then the rows (the solver's WorkingSet size).
  Index working_set_size() const { return num_variables() + num_constraints(); }

  /// Index in z of the increment of input i (0: the steering) at stage k, 0 <= k < N.
  Index increment(Index k, Index i = 0) const { return k * inputs_ + i; }
  /// Index of eps_steer in z.
  Index steer_slack() const { return inputs_ * n_; }
  /// Index of eps_near in z: the slack of the body rows of stages k < kNearStages.
  Index near_corridor_slack() const { return inputs_ * n_ + 1; }
  /// Index of eps_corridor in z: the slack of the body rows of stages k >= kNearStages.
  Index corridor_slack() const { return inputs_ * n_ + 2; }
  /// Index of eps_speed in z (longitudinal() only).
  Index speed_slack() const { return inputs_ * n_ + 3; }
  /// Index of eps_lat in z (longitudinal() only).
  Index lat_slack() const { return inputs_ * n_ + 4; }
  /// Index of the slack of stage k's body rows.
  Index corridor_slack(Index k) const {
    return k < kNearStages ? near_corridor_slack() : corridor_slack();
  }
  /// Row of stage k (0 <= k < N) in steering group g.
  Index row(RowGroup g, Index k) const { return group_row(static_cast<Index>(g), k); }
  /// Row of stage k of body point p (0 <= p < body_points()).
  Index body_row(Index p, Index k) const { return group_row(kSteerGroups + p, k); }
  /// Row of stage k in longitudinal group g (longitudinal() only).
  Index longitudinal_row(LongitudinalGroup g, Index k) const {
    return group_row(kSteerGroups + body_points() + static_cast<Index>(g), k);
  }
  /// Row of stage k in group g (0 <= g < row_groups(): the steering groups, then the points').
  Index group_row(Index g, Index k) const { return g * n_ + k; }
  /// Working-set entry of row r (0 <= r < m).
  Index working_set_row(Index r) const { return num_variables() + r; }

  /// The warm start of the next step (docs/formulation.md §14, "Warm start"): every per-stage
  /// entry of `ws` (the bounds of du_k and each group's rows) moved one stage earlier; the last
  /// stage and the slacks keep their own entries. `ws` and `out` have working_set_size() entries
  /// and must not alias. Allocation-free when `out` has that size already.
  template <typename WorkingSet>
  void shift_working_set(const WorkingSet& ws, WorkingSet& out) const {
    eigen_assert(ws.size() == working_set_size() && &ws != &out);
    out = ws;
    // The increments (stage-major) and each group's rows are contiguous runs: block copies.
    const Index shifted = n_ - 1;
    out.segment(increment(0, 0), inputs_ * shifted) =
        ws.segment(increment(1, 0), inputs_ * shifted);
    for (Index g = 0; g < row_groups(); ++g)
      out.segment(working_set_row(group_row(g, 0)), shifted) =
          ws.segment(working_set_row(group_row(g, 1)), shifted);
  }

 private:
  Index n_{0};
  Index points_per_side_{2};
  Index inputs_{1};
};

}  // namespace pathmpc
